"""Headless trials: close the hand on an object, let go of the weld, perturb, report."""

from __future__ import annotations

import csv
import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.rig import RELEASE_S, SERIES_COLUMNS, Rig
from controllers import CONTROLLERS, make_controller
from controllers.slip import SlipParams
from controllers.spec import ParamError, check_range, replace_params
from sim.metrics import TrialMetrics
from sim.objects import GRASPS, OBJECTS
from sim.perturb import DIRECTIONS, Perturbation, ProbePush, WristShake
from sim.quality import grasp_quality
from sim.scene import SceneConfig, SceneError
from sim.world import DivergenceError, World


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
    pose_model: str | None = None  # seed 001's stable-pose GMM file, for hierarchical

    def validate(self) -> None:
        """Raise ParamError naming the first bad field and what it allows."""
        for name, value, allowed in (
            ("object", self.object, tuple(OBJECTS)),
            ("grasp", self.grasp, GRASPS),
            ("controller", self.controller, tuple(CONTROLLERS)),
            ("direction", self.direction, tuple(DIRECTIONS)),
        ):
            if value not in allowed:
                raise ParamError(f"{name}: unknown {value!r}; allowed: {', '.join(allowed)}")
        check_range("speed", self.speed_mps, 0.001, 0.2, "m/s")
        check_range("distance", self.distance_m, 0.0, 0.05, "m")
        check_range("pushes", self.pushes, 0, 10, "")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise ParamError(f"seed: {self.seed!r} is not an integer; allowed [0, 4294967295]")
        if not 0 <= self.seed <= 2**32 - 1:
            raise ParamError(f"seed: {self.seed} is out of range; allowed [0, 4294967295]")
        replace_params(
            CONTROLLERS[self.controller].params_type(), self.controller_params, prefix="controller."
        )
        replace_params(SlipParams(), self.slip_params, prefix="slip.")
        check_range("push-onset", self.push_onset_s, RELEASE_S + 0.2, 30.0, "s")
        check_range("push-interval", self.push_interval_s, 0.2, 10.0, "s")
        check_range("safety-factor", self.safety_factor, 0.5, 20.0, "")
        if self.duration_s is not None:
            check_range("duration", self.duration_s, RELEASE_S + 0.1, 120.0, "s")
        if self.force_ref_n is not None:
            for name, f in zip(
                ("force-ref thumb", "force-ref index", "force-ref middle"),
                self.force_ref_n,
                strict=True,
            ):
                check_range(name, f, 0.0, 20.0, "N")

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
    # The law's internal state at the end (seed 001's eta_B/eta_C, seed 002's state machine,
    # seed 003's estimates, ...).
    law_state: dict[str, object] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self.metrics)
        d["force_ref_n"] = list(self.force_ref_n)
        d["law_state"] = self.law_state
        s = dataclasses.asdict(self.spec)
        s["controller_params"] = dict(self.spec.controller_params)
        s["slip_params"] = dict(self.spec.slip_params)
        d["spec"] = s
        return d


def attach_pose_model(controller: object, path: str) -> None:
    """Give a law that uses seed 001's stable-pose model (hierarchical) the model in path.

    Raises:
        ParamError: the law takes no pose model, or the file does not load.
    """
    from controllers.posegmm import PoseModel

    setter = getattr(controller, "set_pose_model", None)
    if setter is None:
        raise ParamError(f"pose-model: {getattr(controller, 'name', '?')} uses no pose model")
    try:
        setter(PoseModel.load(path))
    except (OSError, ValueError, KeyError) as e:
        raise ParamError(f"pose-model: cannot load {path!r}: {e}") from None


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
    if spec.pose_model is not None:
        attach_pose_model(controller, spec.pose_model)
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
    rig = Rig(world, controller, slip_params, spec.force_ref_n, spec.safety_factor)
    pert: list[Perturbation] = list(spec.pushes_list(rng))
    if spec.shake:
        pert.append(WristShake(spec.push_onset_s))
    for p in pert:
        world.add_perturbation(p)
    last_end = max((p.end_s for p in pert), default=RELEASE_S)
    duration = spec.duration_s or max(5.0, last_end + 2.0)
    n_steps = round(duration / world.dt)
    series = np.zeros((n_steps, len(SERIES_COLUMNS))) if record else None
    try:
        for i in range(n_steps):
            rig.tick()
            if series is not None:
                rig.write_row(series[i])
    except DivergenceError as e:
        metrics = rig.recorder.m
        metrics.outcome = "diverged"
        metrics.failure_reason = str(e)
        return TrialResult(spec, metrics, rig.force_ref_n)
    metrics = rig.recorder.finish()
    q = grasp_quality(world.model, world.data, world.object_body_id)
    metrics.force_closure, metrics.epsilon = q.force_closure, q.epsilon
    data = None
    if series is not None:
        data = {c: series[:, j] for j, c in enumerate(SERIES_COLUMNS)}
    return TrialResult(spec, metrics, rig.force_ref_n, data, rig.controller.state())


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
