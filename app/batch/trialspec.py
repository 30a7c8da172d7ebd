"""A trial as the command line and the API describe it (TrialSpec): every plain input
declared once, with its range or choices, unit and meaning."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grasplab.app.rig import (
    DEFAULT_SAFETY,
    FORCE_PROFILES,
    REFERENCE_PROFILES,
    RELEASE_S,
    References,
    references_from,
)
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.cpg import load_cpg
from grasplab.controllers.presets import get_preset
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import (
    ParamError,
    ParamValue,
    check_value,
    choice,
    integer,
    param,
    param_infos,
    replace_params,
    switch,
    vector,
)
from grasplab.core.register import Uses, assumed, declare
from grasplab.sim.hand import HandParams
from grasplab.sim.objects import CUP_CRUSH_DEFLECTION, CUP_WALL_STIFFNESS, GRASPS, OBJECTS
from grasplab.sim.perturb import (
    ProbeArm,
    ProbePush,
    push_direction,
    push_distance,
    push_interval,
    push_speed,
)
from grasplab.sim.scene import SOFT_MODELS, STARTS
from grasplab.sim.sensors import (
    FORCE_SENSORS,
    FSR_READS,
    LOAD_SPREAD_RADIUS_M,
    READINGS,
    BaseFtParams,
)
from grasplab.sim.variability import (
    LEVELS,
    START_ACROSS_MM,
    START_ALONG_MM,
    START_GRASPS,
    START_THUMB_AA_DEG,
    StartDraw,
    push_draw,
    start_draw,
    variability,
)

DEFAULT_CONTROLLER = "parallel"
SLIP_PREFIX = "slip."


@dataclass(frozen=True)
class TrialSpec:
    """One trial, as the command line and the API describe it (SI units). Each field that
    takes a plain value is declared here once, with its range or choices, unit and meaning
    (core.params): the checks, the HTTP schema and the command line's options come from it.

    Protocol times (push onsets, duration) assume the scene lets go of the object at
    app.rig.RELEASE_S; they shift with the actual release (once the forces are steady).
    """

    object: str = choice("cup", tuple(OBJECTS), doc="the object in the hand")
    grasp: str = choice("tri", GRASPS, doc="the grasp type (seed 000 Fig. 8)")
    controller: str | None = None  # the preset's law, else parallel
    preset: str | None = None  # a named configuration (controllers/presets.toml)
    slip: bool = switch(True, doc="slip prevention on (seed 000 eq. 10's e_s)")
    speed_mps: float = push_speed()
    distance_m: float = push_distance()
    pushes: int = integer(1, lo=0, hi=10, unit="", doc="probe pushes after the release")
    seed: int = integer(
        0, lo=0, hi=2**32 - 1, unit="", doc="seeds the trial's variation and sensor noise"
    )
    direction: str = push_direction()
    push_onset_s: float = param(
        declare(
            "trial.push_onset",
            2.0,
            "s",
            assumed("seed 000: 'as soon as the forces reached a steady state'; 1 s after release"),
            uses=Uses(field="push_onset_s", when=("push",)),
        ),
        lo=RELEASE_S + 0.2,
        hi=30.0,
        unit="s",
        doc="the first push, from the start (shifted with the release)",
    )
    push_interval_s: float = push_interval()
    duration_s: float | None = param(
        None,
        lo=RELEASE_S + 0.1,
        hi=120.0,
        unit="s",
        doc="the trial's length; none: 2 s past the last perturbation, at least 5 s",
        optional=True,
    )
    force_ref_n: tuple[float, float, float] | None = vector(
        None,
        lo=0.0,
        hi=20.0,
        unit="N",
        length=3,
        doc="desired fingertip forces thumb, index, middle; none: the object's default",
    )
    safety_factor: float = param(
        DEFAULT_SAFETY,
        lo=0.5,
        hi=20.0,
        unit="",
        doc="the default grip, as a multiple of the least normal force friction allows",
    )
    # The object's friction as a multiple of the catalogue's, for a scan of the friction no
    # paper gives: the grip's references keep the catalogue's (the law does not know it).
    friction_scale: float = param(
        declare(
            "trial.friction_scale",
            1.0,
            "x catalogue",
            assumed("no paper gives a friction; the catalogue's as they are"),
            uses=Uses(field="friction_scale"),
            scan=(0.7, 1.0, 1.4),  # silicone on plastic or shell: dry and clean to dusty or damp
        ),
        lo=0.2,
        hi=5.0,
        unit="",
        doc="the object's friction, as a multiple of the catalogue's",
    )
    # The arm that carries the probe (sim.perturb.ProbeArm, where the defaults are declared).
    probe_stiffness_n_per_m: float = param(
        ProbeArm.stiffness_n_per_m,
        lo=50.0,
        hi=50_000.0,
        unit="N/m",
        doc="the stiffness of the arm that carries the probe",
    )
    probe_force_limit_n: float = param(
        ProbeArm.force_limit_n, lo=0.5, hi=100.0, unit="N", doc="the probe arm's force limit"
    )
    # The silicone caps (sim.hand.HandParams.cap_normal_n_per_m) and how far they spread a
    # contact's load over the FSR (sim.sensors.LOAD_SPREAD_RADIUS_M), where they are declared.
    cap_stiffness_n_per_m: float = param(
        HandParams.cap_normal_n_per_m,
        lo=1000.0,
        hi=100_000.0,
        unit="N/m",
        doc="the silicone caps' normal stiffness",
    )
    fsr_load_spread_m: float = param(
        LOAD_SPREAD_RADIUS_M,
        lo=0.0015,
        hi=0.02,
        unit="m",
        doc="how far a cap spreads a contact's load over the FSR",
    )
    fsr_reads: str = choice(
        FSR_READS, READINGS, doc="the load the FSRs read: normal to the contact, or to the sensor"
    )
    # What the laws read the fingertip forces from (sim.sensors.FORCE_SENSORS).
    force_sensor: str = choice(
        "fsr",
        FORCE_SENSORS,
        doc="what the laws read the fingertip forces from: the FSRs, a force sensor at each "
        "finger's base (seed 003), or each finger's tactile sum over all its links (seed 002)",
    )
    # How a soft object gives (sim.scene.SOFT_MODELS); rigid objects ignore it.
    soft_model: str = choice(
        "contact",
        SOFT_MODELS,
        doc="how a soft object gives: compliant contacts, or a skin of sprung tiles whose "
        "contact patch grows with the force",
    )
    ft_noise_n: float = param(
        BaseFtParams.noise_n, lo=0.0, hi=1.0, unit="N", doc="the base force sensors' noise"
    )
    ft_bandwidth_hz: float = param(
        BaseFtParams.bandwidth_hz,
        lo=1.0,
        hi=1000.0,
        unit="Hz",
        doc="the base force sensors' bandwidth",
    )
    ft_threshold_n: float = param(
        BaseFtParams.threshold_n,
        lo=0.0,
        hi=2.0,
        unit="N",
        doc="the base force reading over which a finger counts as touching",
    )
    # The cup's giving wall (sim.objects.Wall, declared there); rigid walls ignore them.
    wall_stiffness_n_per_m: float = param(
        CUP_WALL_STIFFNESS,
        lo=50.0,
        hi=20_000.0,
        unit="N/m",
        doc="the cup's giving wall: its stiffness",
    )
    crush_deflection_m: float = param(
        CUP_CRUSH_DEFLECTION,
        lo=0.001,
        hi=0.03,
        unit="m",
        doc="the cup's wall deflection past which it creases (crushed)",
    )
    shake: bool = switch(False, doc="add seed 001's wrist shake")
    variability: str = choice(
        "default", LEVELS, doc="seeded trial-to-trial variation from its physical sources"
    )
    start: str = choice(
        "weld",
        STARTS,
        doc="weld: the scene holds the object until the grasp forms; support: it rests on a "
        "support that drops away; free: the object out of reach (free space); fixed: the "
        "object held where it is placed, as a load cell",
    )
    offset_m: tuple[float, float, float] = vector(
        (0.0, 0.0, 0.0),
        lo=-0.06,
        hi=0.06,
        unit="m",
        doc="where the object sits from where the planner expects it (world axes)",
    )
    # Seed 001's random start grasps (sim.variability.start_draw): the same for a seed under
    # every law; the magnitudes apply only to a "random" start.
    start_grasp: str = choice(
        "planned",
        START_GRASPS,
        doc="the planner's grasp, or the seed's random start grasp (seed 001)",
    )
    start_thumb_aa_deg: float = param(
        START_THUMB_AA_DEG, lo=0.0, hi=70.0, unit="deg", doc="a random start: the thumb A/A turn"
    )
    start_along_mm: float = param(
        START_ALONG_MM, lo=0.0, hi=20.0, unit="mm", doc="a random start: along the fingers"
    )
    start_across_mm: float = param(
        START_ACROSS_MM, lo=0.0, hi=12.0, unit="mm", doc="a random start: across the pads"
    )
    controller_params: Mapping[str, ParamValue] = field(default_factory=dict)
    slip_params: Mapping[str, ParamValue] = field(default_factory=dict)
    pose_model: str | None = None  # seed 001's stable-pose GMM file, for hierarchical
    cpg: str | None = None  # x_ds from seed 000's CPG: a preset (Table 5) or a learned file
    references_from: str | None = None  # x_ds: another object's planned slider positions
    # The desired forces over time (seed 003 Figs. 6-7, app.rig.ForceProfile).
    force_profile: str = choice(
        "constant",
        FORCE_PROFILES,
        doc="the desired forces over time: constant, a step, or a sine about them",
    )
    # x_ds over time: the planner's ramp to the touch positions, or seed 003 Fig. 5's fold
    # line through shares of them (app.rig.FOLD_LINE; start "free" for free space).
    reference_profile: str = choice(
        "ramp", REFERENCE_PROFILES, doc="x_ds over time: the planner's ramp, or Fig. 5's fold"
    )
    force_profile_at_s: float = param(
        3.0, lo=RELEASE_S, hi=60.0, unit="s", doc="when the force profile starts"
    )
    force_step_scale: float = param(
        2.0, lo=0.0, hi=5.0, unit="", doc="a step profile: the forces times this"
    )
    force_sine_amplitude: float = param(
        0.5, lo=0.0, hi=1.0, unit="", doc="a sine profile: its amplitude, a share of the forces"
    )
    force_sine_period_s: float = param(
        2.0, lo=0.1, hi=30.0, unit="s", doc="a sine profile: its period"
    )
    # A step added to the index slider's reference (app.rig.DriveStep): seed 001's plant
    # identification (app.batch.identify).
    drive_step_m: float = param(
        0.0, lo=-0.005, hi=0.005, unit="m", doc="a step added to the index slider's reference"
    )
    drive_step_at_s: float = param(
        3.0, lo=RELEASE_S, hi=60.0, unit="s", doc="when the index slider's step comes"
    )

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
        for info in param_infos(TrialSpec):
            value = getattr(self, info.name)
            if value is None and info.optional:
                continue
            check_value(info, value)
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


# The numeric fields' ranges: (low, high, unit, integer), read from the declarations above
# (for the experiment files' checks; vectors are checked element by element).
TRIAL_RANGES: dict[str, tuple[float, float, str, bool]] = {
    i.name: (i.min, i.max, i.unit, i.kind == "integer")
    for i in param_infos(TrialSpec)
    if i.kind in ("number", "integer", "vector")
}
