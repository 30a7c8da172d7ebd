"""Stable-pose demonstrations labelled by the sim, and the pose GMM fitted on them (seed 001).

Seed 001 sec. III: a human marked 60 stable grasps (10 objects, 6 start poses each) and the
GMM was fitted on their features. Here a wrist shake (sec. III-C: 5 deg, 0.5 s period, 1 s)
stands in for the human: a grasp of the hierarchical controller is a demonstration of a
stable pose if the object stays held and moves little in the hand while shaken. The start
poses vary by seed (placement, friction) and by the alpha_o reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from grasplab.app.batch.protocol import Trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.controllers.hierarchical import pose_features
from grasplab.controllers.posegmm import TRI_CONTROLLABLE, TRI_OBJECT, fit_pose_model
from grasplab.sim.perturb import WristShake
from grasplab.sim.world import DivergenceError

# Training objects; seed 001's own (tennis ball, bottle) and the egg and orange are left for
# the experiments, as the paper tests on objects it did not train on.
TRAIN_OBJECTS = ("cup", "cylinder80", "cylinder34", "cylinder20", "highlighter")
# alpha_o reference offsets from where the grasp forms, rad (start poses).
ALPHA_SHIFTS = (-0.10, -0.05, 0.0, 0.05, 0.10)
SHAKE_ONSET_S = 2.0  # 1 s after the hand-over: alpha_o has settled on its reference
SETTLE_AFTER_S = 0.5  # the trial runs on this long after the shake
MAX_SHAKE_SLIP_M = 0.005  # object motion in the hand during the shake that still counts
# Seed 001: "for each object we carried out 6 different grasps, each starting from a different
# hand pose", exploring "as much as possible the space L of the distances between the points
# of contact". Demonstrations from random start grasps draw them from their seed plus this,
# so that no demonstration starts where a test trial of the same seed does.
DEMO_SEED_OFFSET = 1000


@dataclass(frozen=True)
class Demonstration:
    """One labelled grasp.

    Attributes:
        object: object name.
        seed: trial seed.
        alpha_shift_rad: the alpha_o reference offset it ran with.
        outcome: the trial's outcome (held, dropped, unstable, crushed, diverged).
        shake_slip_m: largest object displacement in the palm frame from shake onset on, m.
        features: G at shake onset, by name (None if the grasp never formed).
    """

    object: str
    seed: int
    alpha_shift_rad: float
    outcome: str
    shake_slip_m: float
    features: dict[str, float] | None

    @property
    def stable(self) -> bool:
        return (
            self.outcome == "held"
            and self.shake_slip_m <= MAX_SHAKE_SLIP_M
            and self.features is not None
        )


def demo_spec(
    obj: str, seed: int, alpha_shift_rad: float, safety_factor: float, start_grasp: str
) -> TrialSpec:
    """The shaken grasp of one demonstration (a random start from its own seeds)."""
    return TrialSpec(
        object=obj,
        grasp="tri",
        controller="hierarchical",
        slip=False,
        pushes=0,
        seed=seed + (DEMO_SEED_OFFSET if start_grasp == "random" else 0),
        start_grasp=start_grasp,
        push_onset_s=SHAKE_ONSET_S,
        shake=True,
        safety_factor=safety_factor,
        duration_s=SHAKE_ONSET_S + WristShake(SHAKE_ONSET_S).duration_s + SETTLE_AFTER_S,
        controller_params={"alpha_shift_rad": alpha_shift_rad},
    )


def demonstrate(
    obj: str,
    seed: int,
    alpha_shift_rad: float,
    safety_factor: float = 1.6,
    start_grasp: str = "planned",
) -> Demonstration:
    """Run one shaken grasp and label it.

    The trial is the spec's (app.batch.protocol.Trial), as any trial's: same seeded
    variation, the shake's time and the trial's end shifted with the release. Its ticks are
    read here rather than through run_trial because the features need the hand's kinematic
    readings (tip positions) at shake onset, which a TrialResult does not carry.
    """
    spec = demo_spec(obj, seed, alpha_shift_rad, safety_factor, start_grasp)
    trial = Trial.from_spec(spec)
    rig, world = trial.rig, trial.world
    features: dict[str, float] | None = None
    onset_pos: tuple[float, float, float] | None = None
    slip = 0.0
    try:
        for _ in trial.ticks():
            shake_at = SHAKE_ONSET_S + rig.release_delay_s
            if onset_pos is None and rig.release_s is not None and world.time_s >= shake_at:
                onset_pos = rig.truth.object_pos_palm_m
                if rig.recorder.m.outcome == "held" and all(rig.obs.force_n > 0.0):
                    obs = rig.obs
                    tips = obs.tip_pos_palm_m.tolist()
                    features = pose_features(obs.drive_pos.tolist(), tips, obs.hand)
            elif onset_pos is not None:
                slip = max(slip, math.dist(rig.truth.object_pos_palm_m, onset_pos))
        outcome = rig.recorder.finish().outcome
    except DivergenceError:
        outcome = "diverged"
    return Demonstration(obj, seed, alpha_shift_rad, outcome, slip, features)


def _demonstrate(args: tuple[str, int, float, float, str]) -> Demonstration:
    return demonstrate(*args)


def collect(
    seeds: Sequence[int],
    objects: Sequence[str] = TRAIN_OBJECTS,
    shifts: Sequence[float] = ALPHA_SHIFTS,
    safety_factor: float = 1.6,
    workers: int = 2,
    start_grasp: str = "planned",
) -> list[Demonstration]:
    """Every object x seed x alpha_o shift, shaken and labelled, in worker processes."""
    jobs = [(o, s, a, safety_factor, start_grasp) for o in objects for s in seeds for a in shifts]
    if workers <= 1:
        return [_demonstrate(j) for j in jobs]
    # One chunk per object: each worker plans (sim.planner.plan_grasp, cached per process,
    # seconds per object) only the objects it runs.
    per_object = max(len(seeds) * len(shifts), 1)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(_demonstrate, jobs, chunksize=per_object))


def feature_matrix(demos: Sequence[Demonstration]) -> np.ndarray:
    """Rows of G = <R, Q> (posegmm.TRI_CONTROLLABLE then TRI_OBJECT) of the stable demos."""
    names = TRI_CONTROLLABLE + TRI_OBJECT
    rows = [[d.features[n] for n in names] for d in demos if d.stable and d.features]
    return np.array(rows, dtype=float).reshape(-1, len(names))


def train(
    out_path: str | Path,
    seeds: Sequence[int] = (0, 1),
    objects: Sequence[str] = TRAIN_OBJECTS,
    shifts: Sequence[float] = ALPHA_SHIFTS,
    safety_factor: float = 1.6,
    workers: int = 2,
    max_components: int = 4,
    start_grasp: str = "planned",
) -> dict[str, object]:
    """Collect demonstrations, fit the pose GMM (m by BIC), save it (.npz or .json).

    Default: 5 objects x 2 seeds x 5 alpha_o shifts = 50 shaken grasps of 3.5 s (about 40 s
    on two cores). The default safety factor is the lab's precarious grip, so that some
    poses fail the shake and the selection matters.

    Returns:
        a summary: path, demonstrations, stable ones per object, m, the BIC of each m tried.

    Raises:
        ValueError: fewer than two stable demonstrations.
    """
    demos = collect(seeds, objects, shifts, safety_factor, workers, start_grasp)
    x = feature_matrix(demos)
    model, bic = fit_pose_model(x, TRI_CONTROLLABLE, TRI_OBJECT, max_components=max_components)
    model.save(out_path)
    per_object = {o: sum(d.stable for d in demos if d.object == o) for o in objects}
    outcomes: dict[str, int] = {}
    for d in demos:
        key = d.outcome if d.outcome != "held" or d.stable else "held, moved in the shake"
        outcomes[key] = outcomes.get(key, 0) + 1
    return {
        "path": str(out_path),
        "demonstrations": len(demos),
        "stable": int(x.shape[0]),
        "stable_per_object": per_object,
        "outcomes": outcomes,
        "n_components": model.n_components,
        "bic": bic,
        "features": list(model.names),
    }
