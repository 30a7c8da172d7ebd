"""Headless trials: close the hand on an object, let go of it, perturb, report."""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grasplab.app.rig import (
    DEFAULT_SAFETY,
    FORCE_PROFILES,
    REFERENCE_PROFILES,
    RELEASE_S,
    SERIES_COLUMNS,
    DriveStep,
    ForceProfile,
    References,
    Rig,
    references_from,
)
from grasplab.controllers import CONTROLLERS, Controller, make_controller
from grasplab.controllers.cpg import load_cpg
from grasplab.controllers.interface import numeric_state
from grasplab.controllers.presets import get_preset
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import (
    ParamError,
    ParamInfo,
    ParamValue,
    check_range,
    param_infos,
    parse_value,
    replace_params,
)
from grasplab.core.register import Uses, assumed, declare
from grasplab.sim.hand import HandParams
from grasplab.sim.metrics import TrialMetrics
from grasplab.sim.objects import CUP_CRUSH_DEFLECTION, CUP_WALL_STIFFNESS, GRASPS, OBJECTS, Wall
from grasplab.sim.perturb import DIRECTIONS, Perturbation, ProbeArm, ProbePush, WristShake
from grasplab.sim.quality import grasp_quality
from grasplab.sim.scene import SOFT_MODELS, STARTS, SceneConfig, SceneError
from grasplab.sim.sensors import (
    FORCE_SENSORS,
    FSR_READS,
    LOAD_SPREAD_RADIUS_M,
    READINGS,
    BaseFtParams,
    FsrParams,
)
from grasplab.sim.variability import (
    LEVELS,
    START_ACROSS_MM,
    START_ALONG_MM,
    START_GRASPS,
    START_THUMB_AA_DEG,
    Draw,
    StartDraw,
    draw,
    push_draw,
    start_draw,
    variability,
)
from grasplab.sim.world import DivergenceError, World

DEFAULT_CONTROLLER = "parallel"
SLIP_PREFIX = "slip."
# The numeric fields of a trial: (low, high, unit, integer), one declaration for the checks,
# the HTTP schema and its errors. Tuples are checked element by element.
TRIAL_RANGES: dict[str, tuple[float, float, str, bool]] = {
    "speed_mps": (0.001, 0.2, "m/s", False),
    "distance_m": (0.0, 0.05, "m", False),
    "pushes": (0, 10, "", True),
    "seed": (0, 2**32 - 1, "", True),
    "push_onset_s": (RELEASE_S + 0.2, 30.0, "s", False),
    "push_interval_s": (0.2, 10.0, "s", False),
    "duration_s": (RELEASE_S + 0.1, 120.0, "s", False),
    "force_ref_n": (0.0, 20.0, "N", False),
    "safety_factor": (0.5, 20.0, "", False),
    "friction_scale": (0.2, 5.0, "", False),
    "probe_stiffness_n_per_m": (50.0, 50_000.0, "N/m", False),
    "probe_force_limit_n": (0.5, 100.0, "N", False),
    "cap_stiffness_n_per_m": (1000.0, 100_000.0, "N/m", False),
    "fsr_load_spread_m": (0.0015, 0.02, "m", False),
    "wall_stiffness_n_per_m": (50.0, 20_000.0, "N/m", False),
    "crush_deflection_m": (0.001, 0.03, "m", False),
    "offset_m": (-0.06, 0.06, "m", False),
    "start_thumb_aa_deg": (0.0, 70.0, "deg", False),
    "start_along_mm": (0.0, 20.0, "mm", False),
    "start_across_mm": (0.0, 12.0, "mm", False),
    "force_profile_at_s": (RELEASE_S, 60.0, "s", False),
    "force_step_scale": (0.0, 5.0, "", False),
    "force_sine_amplitude": (0.0, 1.0, "", False),
    "force_sine_period_s": (0.1, 30.0, "s", False),
    "drive_step_m": (-0.005, 0.005, "m", False),
    "drive_step_at_s": (RELEASE_S, 60.0, "s", False),
    "ft_noise_n": (0.0, 1.0, "N", False),
    "ft_bandwidth_hz": (1.0, 1000.0, "Hz", False),
    "ft_threshold_n": (0.0, 2.0, "N", False),
}


@dataclass(frozen=True)
class TrialSpec:
    """One trial, as the command line and the API describe it (SI units).

    Protocol times (push onsets, duration) assume the scene lets go of the object at
    app.rig.RELEASE_S; they shift with the actual release (once the forces are steady).
    """

    object: str = "cup"
    grasp: str = "tri"
    controller: str | None = None  # the preset's law, else parallel
    preset: str | None = None  # a named configuration (controllers/presets.toml)
    slip: bool = True
    speed_mps: float = 0.04
    distance_m: float = 0.01
    pushes: int = 1
    seed: int = 0
    direction: str = declare(
        "trial.direction",
        "down",
        "",
        assumed("seed 000 does not say which way the probe pushed; down, against the grip"),
        uses=Uses(field="direction", when=("push",)),
        scan=("down", "up", "forward"),  # along the grip's friction, against it, across
    )
    push_onset_s: float = declare(
        "trial.push_onset",
        2.0,
        "s",
        assumed("seed 000: 'as soon as the forces reached a steady state'; 1 s after release"),
        uses=Uses(field="push_onset_s", when=("push",)),
    )
    push_interval_s: float = declare(
        "trial.push_interval",
        1.5,
        "s",
        assumed("seed 000 gives two pushes, not the time between them; the grip settles in 1 s"),
        uses=Uses(field="push_interval_s", when=("push",)),
    )
    duration_s: float | None = None
    force_ref_n: tuple[float, float, float] | None = None
    safety_factor: float = DEFAULT_SAFETY
    # The object's friction as a multiple of the catalogue's, for a scan of the friction no
    # paper gives: the grip's references keep the catalogue's (the law does not know it).
    friction_scale: float = declare(
        "trial.friction_scale",
        1.0,
        "x catalogue",
        assumed("no paper gives a friction; the catalogue's as they are"),
        uses=Uses(field="friction_scale"),
        scan=(0.7, 1.0, 1.4),  # silicone on plastic or shell: dry and clean to dusty or damp
    )
    # The arm that carries the probe (sim.perturb.ProbeArm, where the defaults are declared).
    probe_stiffness_n_per_m: float = ProbeArm.stiffness_n_per_m
    probe_force_limit_n: float = ProbeArm.force_limit_n
    # The silicone caps (sim.hand.HandParams.cap_normal_n_per_m) and how far they spread a
    # contact's load over the FSR (sim.sensors.LOAD_SPREAD_RADIUS_M), where they are declared.
    cap_stiffness_n_per_m: float = HandParams.cap_normal_n_per_m
    fsr_load_spread_m: float = LOAD_SPREAD_RADIUS_M
    fsr_reads: str = FSR_READS  # the cap's load normal to the contact, or to the sensor
    # What the laws read the fingertip forces from (sim.sensors.FORCE_SENSORS): the FSRs,
    # seed 003's force sensors at the fingers' bases (with their noise, bandwidth and
    # threshold), or seed 002's tactile sums over every link of each finger.
    force_sensor: str = "fsr"
    # How a soft object gives (sim.scene.SOFT_MODELS): compliant contacts, or a skin of
    # sprung tiles whose contact patch grows with the force; rigid objects ignore it.
    soft_model: str = "contact"
    ft_noise_n: float = BaseFtParams.noise_n
    ft_bandwidth_hz: float = BaseFtParams.bandwidth_hz
    ft_threshold_n: float = BaseFtParams.threshold_n
    # The cup's giving wall (sim.objects.Wall, declared there); objects with a rigid wall
    # ignore them.
    wall_stiffness_n_per_m: float = CUP_WALL_STIFFNESS
    crush_deflection_m: float = CUP_CRUSH_DEFLECTION
    shake: bool = False
    variability: str = "default"
    start: str = "weld"
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    # Seed 001's random start grasps (sim.variability.start_draw): the same for a seed under
    # every law; the magnitudes apply only to a "random" start.
    start_grasp: str = "planned"
    start_thumb_aa_deg: float = START_THUMB_AA_DEG
    start_along_mm: float = START_ALONG_MM
    start_across_mm: float = START_ACROSS_MM
    controller_params: Mapping[str, ParamValue] = field(default_factory=dict)
    slip_params: Mapping[str, ParamValue] = field(default_factory=dict)
    pose_model: str | None = None  # seed 001's stable-pose GMM file, for hierarchical
    cpg: str | None = None  # x_ds from seed 000's CPG: a preset (Table 5) or a learned file
    references_from: str | None = None  # x_ds: another object's planned slider positions
    # The desired forces over time (seed 003 Figs. 6-7, app.rig.ForceProfile): constant, a
    # step to force_step_scale times them, or a sine about them, from force_profile_at_s on.
    force_profile: str = "constant"
    # x_ds over time: the planner's ramp to the touch positions, or seed 003 Fig. 5's fold
    # line through shares of them (app.rig.FOLD_LINE; start "free" for free space).
    reference_profile: str = "ramp"
    force_profile_at_s: float = 3.0
    force_step_scale: float = 2.0
    force_sine_amplitude: float = 0.5
    force_sine_period_s: float = 2.0
    # A step added to the index slider's reference at drive_step_at_s (app.rig.DriveStep):
    # seed 001's plant identification (app.batch.identify).
    drive_step_m: float = 0.0
    drive_step_at_s: float = 3.0

    @property
    def law(self) -> str:
        """The law that runs: the named one, else the preset's, else parallel."""
        if self.controller is not None:
            return self.controller
        if self.preset is not None:
            return get_preset(self.preset).law
        return DEFAULT_CONTROLLER

    def start_pose(self) -> StartDraw:
        """The trial's start grasp: the planned one, or its seed's random one."""
        if self.start_grasp == "planned":
            return StartDraw()
        return start_draw(
            self.seed, self.start_thumb_aa_deg, self.start_along_mm, self.start_across_mm
        )

    def validate(self) -> None:
        """Raise ParamError naming the first bad field and what it allows."""
        for name, value, allowed in (
            ("object", self.object, tuple(OBJECTS)),
            ("grasp", self.grasp, GRASPS),
            ("direction", self.direction, tuple(DIRECTIONS)),
            ("variability", self.variability, LEVELS),
            ("start", self.start, STARTS),
            ("start_grasp", self.start_grasp, START_GRASPS),
            ("force_profile", self.force_profile, FORCE_PROFILES),
            ("reference_profile", self.reference_profile, REFERENCE_PROFILES),
            ("fsr_reads", self.fsr_reads, READINGS),
            ("force_sensor", self.force_sensor, FORCE_SENSORS),
            ("soft_model", self.soft_model, SOFT_MODELS),
        ):
            if value not in allowed:
                raise ParamError(f"{name}: unknown {value!r}; allowed: {', '.join(allowed)}")
        if self.controller is not None and self.controller not in CONTROLLERS:
            names = ", ".join(CONTROLLERS)
            raise ParamError(f"controller: unknown {self.controller!r}; allowed: {names}")
        if self.preset is not None:
            law = get_preset(self.preset).law
            if self.controller is not None and self.controller != law:
                raise ParamError(
                    f"controller: {self.controller!r}, but preset {self.preset!r} configures "
                    f"{law!r}; give one of them, or the same law"
                )
        for name, (lo, hi, unit, integer) in TRIAL_RANGES.items():
            value = getattr(self, name)
            if value is None:
                continue
            values = value if isinstance(value, tuple) else (value,)
            for i, v in enumerate(values):
                label = f"{name}[{i}]" if isinstance(value, tuple) else name
                check_range(label, v, lo, hi, unit, integer)
        self.law_params()
        self.detector_params()
        self._check_references()

    def _check_references(self) -> None:
        """The references' names (cheap: the other object's grasp is planned by the worker
        that runs the trial, not by whoever submits it)."""
        if self.cpg is not None and self.references_from is not None:
            raise ParamError("cpg: give either cpg or references_from, not both")
        if self.cpg is not None:
            load_cpg(self.cpg)
        if self.references_from is not None and self.references_from not in OBJECTS:
            allowed = ", ".join(OBJECTS)
            raise ParamError(
                f"references_from: unknown {self.references_from!r}; allowed: {allowed}"
            )

    def references(self) -> References | None:
        """Where x_ds comes from (None: the planner); raises ParamError for a bad source."""
        self._check_references()
        if self.cpg is not None:
            return References(cpg=load_cpg(self.cpg), source=f"cpg:{self.cpg}")
        if self.references_from is not None:
            return references_from(self.references_from, self.grasp, HandParams())
        return None

    def law_params(self) -> Any:
        """The law's parameters: defaults, the preset's, then controller_params."""
        cls = CONTROLLERS[self.law].params_type
        base = get_preset(self.preset).law_params(cls) if self.preset else cls()
        return replace_params(base, self.controller_params, prefix="controller.")

    def detector_params(self) -> SlipParams:
        """Slip prevention's parameters: defaults, the preset's, then slip_params."""
        base = get_preset(self.preset).slip_params() if self.preset else SlipParams()
        return replace_params(base, self.slip_params, prefix=SLIP_PREFIX)

    def pushes_list(self, rng: np.random.Generator) -> list[ProbePush]:
        """The probe pushes; onset, landing point and direction vary by seed (sim.variability)."""
        v = variability(self.variability)
        out = []
        for i in range(self.pushes):
            delay, off, tilt = push_draw(v, rng)
            onset = self.push_onset_s + i * self.push_interval_s + delay
            out.append(ProbePush(onset, self.distance_m, self.speed_mps, self.direction, off, tilt))
        return out


def param_catalogue(law: str) -> dict[str, ParamInfo]:
    """Every name `--param` takes for a law: its parameters, and slip prevention's as
    slip.NAME."""
    out = {i.name: i for i in param_infos(CONTROLLERS[law].params_type)}
    out |= {SLIP_PREFIX + i.name: i for i in param_infos(SlipParams)}
    return out


def parse_params(law: str, items: list[str]) -> tuple[dict[str, ParamValue], dict[str, ParamValue]]:
    """NAME=VALUE items (the command line's --param) as (law overrides, slip overrides).

    Raises:
        ParamError: one line naming the item and what it allows.
    """
    known = param_catalogue(law)
    law_over: dict[str, ParamValue] = {}
    slip_over: dict[str, ParamValue] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            raise ParamError(f"param: {item!r} is not NAME=VALUE")
        if name not in known:
            raise ParamError(f"param: unknown {name!r} for {law}; known: {', '.join(known)}")
        if name.startswith(SLIP_PREFIX):
            slip_over[name.removeprefix(SLIP_PREFIX)] = parse_value(
                known[name], text.strip(), prefix=SLIP_PREFIX
            )
        else:
            law_over[name] = parse_value(known[name], text.strip(), prefix="param ")
    return law_over, slip_over


@dataclass
class TrialResult:
    spec: TrialSpec
    metrics: TrialMetrics
    force_ref_n: tuple[float, ...]
    series: dict[str, np.ndarray] | None = None
    # The law's internal state at the end (seed 001's eta_B/eta_C, seed 002's state machine,
    # seed 003's estimates, ...) and slip prevention's e_s.
    law_state: dict[str, object] = field(default_factory=dict)
    variation: dict[str, object] = field(default_factory=dict)
    release_s: float | None = None
    # Encoder readings at the end, the drives' order (index, middle, thumb F/E, thumb A/A,
    # ring/little): seed 000 Table 3's "slider positions actually achieved".
    drive_pos_m: tuple[float, ...] = ()
    references: str = "planner"

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self.metrics)
        d["drive_pos_m"] = list(self.drive_pos_m)
        d["references"] = self.references
        d["force_ref_n"] = list(self.force_ref_n)
        d["law_state"] = self.law_state
        d["variation"] = self.variation
        d["release_s"] = self.release_s
        s = dataclasses.asdict(self.spec)
        s["controller"] = self.spec.law
        s["controller_params"] = dict(self.spec.controller_params)
        s["slip_params"] = dict(self.spec.slip_params)
        d["spec"] = s
        return d


def attach_pose_model(controller: Controller, path: str) -> None:
    """Give a law that uses seed 001's stable-pose model (hierarchical) the model in path.

    Raises:
        ParamError: the law takes no pose model, or the file does not load.
    """
    from grasplab.controllers.posegmm import PoseModel

    if not controller.uses_pose_model:
        raise ParamError(f"pose-model: {controller.name} uses no pose model")
    try:
        controller.set_pose_model(PoseModel.load(path))
    except (OSError, ValueError, KeyError) as e:
        raise ParamError(f"pose-model: cannot load {path!r}: {e}") from None


def build_rig(spec: TrialSpec) -> tuple[Rig, Draw, list[Perturbation]]:
    """The trial's rig (scene with this seed's variation, law, slip prevention) and its
    protocol perturbations (not yet scheduled: see Rig.after_release).

    Raises:
        ParamError: a bad field of the spec.
    """
    spec.validate()
    controller = make_controller(spec.law, spec.law_params())
    if spec.pose_model is not None:
        attach_pose_model(controller, spec.pose_model)
    rng = np.random.default_rng(spec.seed)
    world, var = trial_world(spec, rng)
    try:
        references = spec.references()
    except SceneError as e:
        raise ParamError(str(e)) from None
    turn = spec.start_pose().thumb_aa_rad
    if turn:
        references = dataclasses.replace(references or References(), thumb_aa_offset_rad=turn)
    rig = Rig(
        world,
        controller,
        spec.detector_params(),
        spec.force_ref_n,
        spec.safety_factor,
        references=references,
    )
    rig.slip_enabled = spec.slip
    rig.reference_profile = spec.reference_profile
    rig.force_profile = ForceProfile(
        spec.force_profile,
        spec.force_profile_at_s,
        spec.force_step_scale,
        spec.force_sine_amplitude,
        spec.force_sine_period_s,
    )
    rig.drive_step = DriveStep(spec.drive_step_m, spec.drive_step_at_s)
    pert: list[Perturbation] = list(spec.pushes_list(rng))
    if spec.shake:
        pert.append(WristShake(spec.push_onset_s))
    return rig, var, pert


def trial_world(spec: TrialSpec, rng: np.random.Generator) -> tuple[World, Draw]:
    """The trial's scene with the variation drawn from rng (its first draws: the seed's
    generator, as build_rig passes it), and the draw.

    Raises:
        ParamError: a scene that cannot be built.
    """
    var = draw(variability(spec.variability), rng)
    start = spec.start_pose().offset_m
    offset = tuple(a + b + c for a, b, c in zip(var.offset_m, spec.offset_m, start, strict=True))
    try:
        cfg = SceneConfig(
            spec.object,
            spec.grasp,
            friction_scale=var.friction_scale * spec.friction_scale,
            offset_m=offset,  # type: ignore[arg-type]
            yaw_deg=var.yaw_deg,
            tilt_deg=var.tilt_deg,
            mass_scale=var.mass_scale,
            start=spec.start,
            probe=ProbeArm(
                stiffness_n_per_m=spec.probe_stiffness_n_per_m,
                force_limit_n=spec.probe_force_limit_n,
            ),
            hand=HandParams(cap_normal_n_per_m=spec.cap_stiffness_n_per_m),
            wall=Wall(spec.wall_stiffness_n_per_m, spec.crush_deflection_m),
            force_sensor=spec.force_sensor,
            soft_model=spec.soft_model,
        )
        fsr = FsrParams(
            offset_v=var.fsr_offset_v,
            drift_v_per_s=var.fsr_drift_v_per_s,
            load_spread_radius_m=spec.fsr_load_spread_m,
            reads=spec.fsr_reads,
        )
        ft = BaseFtParams(spec.ft_noise_n, spec.ft_bandwidth_hz, spec.ft_threshold_n)
        return World.build(cfg, fsr, seed=spec.seed, ft=ft), var
    except SceneError as e:
        raise ParamError(str(e)) from None


def variation(spec: TrialSpec, var: Draw) -> dict[str, object]:
    """What varied in the trial: the drawn sources, and a random start grasp's values."""
    out = var.to_dict()
    if spec.start_grasp != "planned":
        out["start"] = dataclasses.asdict(spec.start_pose())
    return out


def trial_duration_s(spec: TrialSpec, pert: list[Perturbation]) -> float:
    """The trial's length for a release at RELEASE_S: the spec's, else 2 s past the last
    perturbation's end and at least 5 s."""
    last_end = max((p.end_s for p in pert), default=RELEASE_S)
    return spec.duration_s or max(5.0, last_end + 2.0)


def run_trial(spec: TrialSpec, record: bool = False) -> TrialResult:
    """Run one trial as fast as the machine allows. Same spec and seed, same result.

    Raises:
        ParamError: a bad field of the spec (nothing has run).
    """
    rig, var, pert = build_rig(spec)
    world = rig.world
    start = world.truth()  # the reset scene: the open hand, the object where it starts
    rig.recorder.m.start_contact = any(start.finger_contact) or start.palm_contact
    rig.after_release(pert)
    duration = trial_duration_s(spec, pert)
    n_max = round((duration + rig.release_delay_s) / world.dt)
    series = np.zeros((n_max, len(SERIES_COLUMNS))) if record else None
    law_rows: list[tuple[float, dict[str, object]]] = []
    n = 0
    try:
        # Until the protocol's end, shifted by how much later than RELEASE_S the scene let go.
        while n < n_max and world.time_s < duration + rig.release_delay_s:
            rig.tick()
            if series is not None:
                rig.write_row(series[n])
                if n % LAW_TRACE_EVERY == 0:  # the law's state is pure: reading it is free
                    law_rows.append((world.time_s, numeric_state(rig.controller.state())))
            n += 1
    except DivergenceError as e:
        metrics = rig.recorder.m
        metrics.outcome = "diverged"
        metrics.failure_reason = str(e)
        metrics.failed_s = world.time_s
        return TrialResult(spec, metrics, rig.force_ref_n, variation=variation(spec, var))
    metrics = rig.recorder.finish()
    q = grasp_quality(world.model, world.data, world.object_body_id)
    metrics.force_closure, metrics.epsilon = q.force_closure, q.epsilon
    metrics.probe_travel_m = world.probe_travel_max_m
    metrics.probe_peak_force_n = world.probe_force_max_n
    data = None
    if series is not None:
        data = {c: series[:n, j] for j, c in enumerate(SERIES_COLUMNS)} | law_trace(law_rows)
    return TrialResult(
        spec,
        metrics,
        rig.force_ref_n,
        data,
        rig.law_state(),
        variation(spec, var),
        rig.release_s,
        tuple(rig.obs.drive_pos.tolist()),
        rig.references.source,
    )


LAW_TRACE_EVERY = 20  # ticks between two samples of the law's state in a recorded trial (10 ms)
LAW_PREFIX = "law."  # the law-state columns of a recorded series (law.time_s their clock)


def law_trace(rows: list[tuple[float, dict[str, object]]]) -> dict[str, np.ndarray]:
    """The law's numeric state over time (seed 001 Fig. 11's eta_B and eta_C, the impedance
    estimates, ...): `law.time_s` and a column per entry (`law.KEY[i]` for lists), NaN where
    an entry was not yet defined."""
    if not rows:
        return {}
    cols: dict[str, np.ndarray] = {f"{LAW_PREFIX}time_s": np.array([t for t, _ in rows])}
    for i, (_, st) in enumerate(rows):
        for k, v in st.items():
            values: list[float] = v if isinstance(v, list) else [float(v)]  # type: ignore[arg-type]
            for j, x in enumerate(values):
                name = f"{LAW_PREFIX}{k}" if not isinstance(v, list) else f"{LAW_PREFIX}{k}[{j}]"
                if name not in cols:
                    cols[name] = np.full(len(rows), np.nan)
                cols[name][i] = float(x)
    return cols


def write_csv(result: TrialResult, path: str) -> None:
    if result.series is None:
        raise ValueError("the trial was run without recording")
    cols = [c for c in result.series if not c.startswith(LAW_PREFIX)]  # one row a tick
    rows = np.column_stack([result.series[c] for c in cols])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{v:.6g}" for v in r])
