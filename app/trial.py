"""Headless trials: close the hand on an object, let go of the weld, perturb, report."""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from controllers import CONTROLLERS, make_controller
from controllers.interface import N_DOA, THUMB_AA, Observation
from controllers.slip import SlipDetector, SlipParams
from controllers.spec import ParamError, replace_params
from sim.metrics import MetricsRecorder, TrialMetrics
from sim.objects import GRASPS, OBJECTS
from sim.perturb import DIRECTIONS, Perturbation, ProbePush, WristShake
from sim.scene import SceneConfig, SceneError
from sim.world import DivergenceError, World

CLOSE_RAMP_S = 0.3  # x_ds ramps from open to the planned touch positions
RELEASE_S = 1.0  # the weld lets go once the forces are steady
GRAVITY = 9.81
# Ring and little carry no sensor: in a power grasp their slider goes this far past touch.
RING_SQUEEZE_M = 0.001


@dataclass(frozen=True)
class TrialSpec:
    """One trial, as the command line and the API describe it (SI units)."""

    object: str = "cup"
    grasp: str = "tri"
    controller: str = "parallel"
    slip: bool = True
    speed_mps: float = 0.04
    distance_m: float = 0.01
    pushes: int = 1
    seed: int = 0
    direction: str = "down"
    push_onset_s: float = 2.0
    push_interval_s: float = 1.5
    duration_s: float | None = None
    force_ref_n: tuple[float, float, float] | None = None
    safety_factor: float = 1.6
    shake: bool = False
    variability: bool = True
    controller_params: Mapping[str, float] = field(default_factory=dict)
    slip_params: Mapping[str, float] = field(default_factory=dict)

    def validate(self) -> None:
        """Raise ParamError naming the first bad field and what it allows."""

        def rng(name: str, v: float, lo: float, hi: float, unit: str) -> None:
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ParamError(
                    f"{name}: {v!r} is not a finite number; allowed [{lo:g}, {hi:g}] {unit}"
                )
            if not lo <= v <= hi:
                raise ParamError(f"{name}: {v:g} is out of range; allowed [{lo:g}, {hi:g}] {unit}")

        for name, value, allowed in (
            ("object", self.object, tuple(OBJECTS)),
            ("grasp", self.grasp, GRASPS),
            ("controller", self.controller, tuple(CONTROLLERS)),
            ("direction", self.direction, tuple(DIRECTIONS)),
        ):
            if value not in allowed:
                raise ParamError(f"{name}: unknown {value!r}; allowed: {', '.join(allowed)}")
        rng("speed", self.speed_mps, 0.001, 0.2, "m/s")
        rng("distance", self.distance_m, 0.0, 0.05, "m")
        rng("pushes", self.pushes, 0, 10, "")
        rng("push-onset", self.push_onset_s, RELEASE_S + 0.2, 30.0, "s")
        rng("push-interval", self.push_interval_s, 0.2, 10.0, "s")
        rng("safety-factor", self.safety_factor, 0.5, 20.0, "")
        if self.duration_s is not None:
            rng("duration", self.duration_s, RELEASE_S + 0.1, 120.0, "s")
        if self.force_ref_n is not None:
            for name, f in zip(
                ("force-ref thumb", "force-ref index", "force-ref middle"),
                self.force_ref_n,
                strict=True,
            ):
                rng(name, f, 0.0, 20.0, "N")

    def pushes_list(self, rng: np.random.Generator) -> list[ProbePush]:
        """The probe pushes; with variability, onset and landing point vary by seed (the
        paper's arm was triggered by hand once the forces were steady)."""
        out = []
        for i in range(self.pushes):
            jitter = float(rng.uniform(0.0, 0.3)) if self.variability else 0.0
            off = tuple(rng.uniform(-0.003, 0.003, 2)) if self.variability else (0.0, 0.0)
            onset = self.push_onset_s + i * self.push_interval_s + jitter
            out.append(
                ProbePush(
                    onset,
                    self.distance_m,
                    self.speed_mps,
                    self.direction,
                    (float(off[0]), float(off[1])),
                )
            )
        return out


@dataclass
class TrialResult:
    spec: TrialSpec
    metrics: TrialMetrics
    force_ref_n: tuple[float, ...]
    series: dict[str, np.ndarray] | None = None

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self.metrics)
        d["force_ref_n"] = list(self.force_ref_n)
        s = dataclasses.asdict(self.spec)
        s["controller_params"] = dict(self.spec.controller_params)
        s["slip_params"] = dict(self.spec.slip_params)
        d["spec"] = s
        return d


def default_force_refs(object_name: str, grasp: str, safety: float) -> tuple[float, float, float]:
    """Low, "precarious" references (seed 000 Fig. 10): total normal force = safety * m g / mu,
    half on the thumb, the other half shared by the opposing sensed fingers, and never under
    the FSR's 0.3 N working floor."""
    o = OBJECTS[object_name]
    total = safety * o.mass_kg * GRAVITY / o.friction
    others = 1 if grasp == "bi" else 2
    thumb = max(0.5 * total, 0.3)
    finger = max(0.5 * total / others, 0.3)
    middle = finger if grasp != "bi" else 0.0
    return (thumb, finger, middle)


def _grasp_inputs(world: World, spec: TrialSpec, obs: Observation) -> np.ndarray:
    """Fill the plan part of obs: active drives and fingertips, force references. Returns
    the final drive references x_ds."""
    plan = world.plan
    hand = world.cfg.hand
    ratio = hand.slider_per_mcp_m
    fingers = plan.fingers
    ref = np.zeros(N_DOA)
    ref[0] = plan.finger_curl_rad * ratio if "index" in fingers else 0.0
    ref[1] = plan.finger_curl_rad * ratio if "middle" in fingers else 0.0
    ref[2] = plan.thumb_curl_rad * ratio
    ref[4] = plan.ring_curl_rad * ratio + RING_SQUEEZE_M if "ring" in fingers else 0.0
    np.minimum(ref, hand.slider_travel_m, out=ref)
    ref[THUMB_AA] = plan.thumb_aa_rad
    obs.drive_active[:] = [f in fingers for f in ("index", "middle", "thumb", "thumb", "ring")]
    obs.sensed_active[:] = [f in fingers for f in ("thumb", "index", "middle")]
    refs = spec.force_ref_n or default_force_refs(spec.object, spec.grasp, spec.safety_factor)
    obs.force_ref_n[:] = np.array(refs) * obs.sensed_active
    return ref


SERIES_COLUMNS = (
    ["time_s"]
    + [f"force_ref_{f}_n" for f in ("thumb", "index", "middle")]
    + [f"force_{f}_n" for f in ("thumb", "index", "middle")]
    + [f"pos_ref_{d}" for d in ("index", "middle", "thumb_fe", "thumb_aa", "ring_little")]
    + [f"pos_{d}" for d in ("index", "middle", "thumb_fe", "thumb_aa", "ring_little")]
    + ["slip_signal", "slip_integral_m", "probe_travel_m", "object_slip_m"]
    + [f"true_normal_{f}_n" for f in ("thumb", "index", "middle")]
)


def run_trial(spec: TrialSpec, record: bool = False) -> TrialResult:
    """Run one trial as fast as the machine allows. Same spec and seed, same result.

    Raises:
        ParamError: a bad field of the spec (nothing has run).
    """
    spec.validate()
    controller = make_controller(spec.controller, slip=spec.slip)
    controller.params = replace_params(
        controller.params, spec.controller_params, prefix="controller."
    )
    slip_params = replace_params(SlipParams(), spec.slip_params, prefix="slip.")
    rng = np.random.default_rng(spec.seed)
    if spec.variability:
        scale = float(rng.uniform(0.9, 1.1))
        offset = tuple(float(v) for v in rng.uniform(-0.001, 0.001, 3))
    else:
        scale, offset = 1.0, (0.0, 0.0, 0.0)
    try:
        cfg = SceneConfig(spec.object, spec.grasp, friction_scale=scale, offset_m=offset)  # type: ignore[arg-type]
        world = World(cfg, seed=spec.seed)
    except SceneError as e:
        raise ParamError(str(e)) from None
    pert: list[Perturbation] = list(spec.pushes_list(rng))
    if spec.shake:
        pert.append(WristShake(spec.push_onset_s))
    for p in pert:
        world.add_perturbation(p)
    last_end = max((p.end_s for p in pert), default=RELEASE_S)
    duration = spec.duration_s or max(5.0, last_end + 2.0)
    obs = Observation()
    x_ds = _grasp_inputs(world, spec, obs)
    detector = SlipDetector(slip_params, world.dt)
    grasp_fingers = world.plan.fingers
    rec = MetricsRecorder(grasp_fingers, cfg.obj.crush_force_n, world.dt)
    n_steps = round(duration / world.dt)
    series = np.zeros((n_steps, len(SERIES_COLUMNS))) if record else None
    aa = x_ds[THUMB_AA]
    try:
        for i in range(n_steps):
            t = world.time_s
            ramp = min(t / CLOSE_RAMP_S, 1.0)
            np.multiply(x_ds, ramp, out=obs.drive_ref)
            obs.drive_ref[THUMB_AA] = aa * min(t / (0.5 * CLOSE_RAMP_S), 1.0)
            if not world.released and t >= RELEASE_S:
                world.release()
                detector.rearm()
            world.sense(obs)
            obs.slip[:] = detector.update(obs.force_n, obs.sensed_active)
            cmd = controller.step(obs, world.dt)
            world.actuate(cmd)
            world.step()
            truth = world.truth()
            rec.update(world.time_s, truth, obs, cmd, world.released)
            if series is not None:
                series[i] = [
                    world.time_s,
                    *obs.force_ref_n,
                    *obs.force_n,
                    *cmd.drive_target,
                    *obs.drive_pos,
                    float(obs.slip.any()),
                    cmd.slip_integral_m,
                    world.probe_travel_m,
                    rec.m.slip_distance_m,
                    *truth.normal_n,
                ]
    except DivergenceError as e:
        metrics = rec.m
        metrics.outcome = "diverged"
        metrics.failure_reason = str(e)
        return TrialResult(spec, metrics, tuple(obs.force_ref_n))
    metrics = rec.finish()
    data = None
    if series is not None:
        data = {c: series[:, j] for j, c in enumerate(SERIES_COLUMNS)}
    return TrialResult(spec, metrics, tuple(float(f) for f in obs.force_ref_n), data)


def write_csv(result: TrialResult, path: str) -> None:
    if result.series is None:
        raise ValueError("the trial was run without recording")
    cols = list(result.series)
    rows = np.column_stack([result.series[c] for c in cols])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{v:.6g}" for v in r])
