"""Seed 001 sec. III-B: grip-strength tracking, hierarchical controller against the baseline.

The paper asks for grip strengths 40 and 80 (tactile units) on four objects, 5 trials each
from different start poses, and compares the achieved grip strength with a baseline that
closes at constant speed and stops at force thresholds x (thumb) and x/2 (index, middle).
Here the targets are in newtons, the start poses vary by seed (object placement and
friction) and, for the hierarchical controller, by the alpha_o reference, and the achieved
grip is eq. 4 averaged over a window after the hand-over: on the FSR readings, as the paper
measured it with the tactile sensors, and on the true normal forces.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from grasplab.app.batch.trial import TrialSpec, run_trial
from grasplab.app.rig import RELEASE_S

GRIP_OBJECTS = ("egg", "tennis-ball", "orange", "bottle")
GRIP_TARGETS_N = (3.0, 6.0)  # the paper's 40 and 80: one target twice the other
CONTROLLERS = ("hierarchical", "threshold")
# alpha_o reference offsets of the hierarchical controller's start poses, cycled, rad. Kept
# within +-0.05 rad (about 5 mm along the closing path): shifts of +-0.1 rad right at the
# hand-over lost the bottle, the orange and the egg in some poses, a stability test rather
# than the grip-strength one asked for here.
POSE_SHIFTS = (0.0, 0.025, -0.025, 0.05, -0.05)
# Where the grip is measured, after the scene let go (fingers alone): for a release at
# RELEASE_S; the trial's times shift with the actual release.
WINDOW_S = (RELEASE_S + 0.5, RELEASE_S + 2.0)
DURATION_S = WINDOW_S[1]


@dataclass(frozen=True)
class GripRow:
    """One controller, object and target over its start poses.

    Attributes:
        controller: hierarchical or threshold.
        object: object name.
        target_n: requested grip strength g*, N.
        sensed_n: eq. 4 on the FSR readings, window mean of each trial, N.
        true_n: eq. 4 on the true normal forces, window mean of each trial, N.
        outcomes: each trial's outcome.
    """

    controller: str
    object: str
    target_n: float
    sensed_n: tuple[float, ...]
    true_n: tuple[float, ...]
    outcomes: tuple[str, ...]

    @property
    def sensed_mean_n(self) -> float:
        return float(np.mean(self.sensed_n))

    @property
    def sensed_std_n(self) -> float:
        return float(np.std(self.sensed_n, ddof=1)) if len(self.sensed_n) > 1 else 0.0

    @property
    def true_mean_n(self) -> float:
        return float(np.mean(self.true_n))

    @property
    def true_std_n(self) -> float:
        return float(np.std(self.true_n, ddof=1)) if len(self.true_n) > 1 else 0.0

    @property
    def held(self) -> int:
        return sum(o == "held" for o in self.outcomes)


def _eq4(series: dict[str, np.ndarray], prefix: str) -> np.ndarray:
    """Eq. 4 on a tri-digital grasp's columns: 2/3 f_th + 1/3 (f_ind + f_mid)."""
    th, ind, mid = (series[f"{prefix}_{f}_n"] for f in ("thumb", "index", "middle"))
    return (2.0 * th + ind + mid) / 3.0


def grip_trial(spec: TrialSpec) -> tuple[float, float, str]:
    """(sensed grip, true grip, outcome) of one trial: eq. 4 averaged over WINDOW_S."""
    r = run_trial(spec, record=True)
    if r.series is None:  # a diverged run keeps no series
        return (math.nan, math.nan, r.metrics.outcome)
    t = r.series["time_s"]
    shift = (r.release_s or RELEASE_S) - RELEASE_S
    w = (t >= WINDOW_S[0] + shift) & (t <= WINDOW_S[1] + shift)
    sensed = float(np.mean(_eq4(r.series, "force")[w]))
    true = float(np.mean(_eq4(r.series, "true_normal")[w]))
    return (sensed, true, r.metrics.outcome)


def grip_specs(
    targets: Sequence[float], poses: int, objects: Sequence[str]
) -> list[tuple[tuple[str, str, float], TrialSpec]]:
    """The protocol's trials, keyed by (controller, object, target)."""
    out = []
    for ctrl in CONTROLLERS:
        for obj in objects:
            for g in targets:
                for i in range(poses):
                    params: dict[str, float | str] = {"grip_n": g}
                    if ctrl == "hierarchical":
                        params["alpha_shift_rad"] = POSE_SHIFTS[i % len(POSE_SHIFTS)]
                    spec = TrialSpec(
                        object=obj,
                        grasp="tri",
                        controller=ctrl,
                        slip=False,
                        pushes=0,
                        seed=i,
                        duration_s=DURATION_S,
                        controller_params=params,
                    )
                    out.append(((ctrl, obj, g), spec))
    return out


def grip_experiment(
    targets: Sequence[float] = GRIP_TARGETS_N,
    poses: int = 5,
    workers: int = 2,
    objects: Sequence[str] = GRIP_OBJECTS,
) -> list[GripRow]:
    """Run the sec. III-B protocol; trials run in worker processes, never threads."""
    specs = grip_specs(targets, poses, objects)
    if workers <= 1:
        results = [grip_trial(s) for _, s in specs]
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            results = list(pool.map(grip_trial, [s for _, s in specs], chunksize=poses))
    cells: dict[tuple[str, str, float], list[tuple[float, float, str]]] = {}
    for (key, _), res in zip(specs, results, strict=True):
        cells.setdefault(key, []).append(res)
    return [
        GripRow(
            controller=c,
            object=o,
            target_n=g,
            sensed_n=tuple(r[0] for r in rs),
            true_n=tuple(r[1] for r in rs),
            outcomes=tuple(r[2] for r in rs),
        )
        for (c, o, g), rs in cells.items()
    ]


def format_grip(rows: Sequence[GripRow]) -> str:
    """One line per controller, object and target: achieved grip mean +- sample std."""
    lines = [
        f"grip strength, eq. 4 averaged over {WINDOW_S[0]:g}-{WINDOW_S[1]:g} s "
        "(mean +- std over start poses)",
        "controller   | object      | target N | sensed N      | true N        | held",
    ]
    for r in rows:
        lines.append(
            f"{r.controller:12s} | {r.object:11s} | {r.target_n:8.2f} | "
            f"{r.sensed_mean_n:5.2f} +- {r.sensed_std_n:4.2f} | "
            f"{r.true_mean_n:5.2f} +- {r.true_std_n:4.2f} | {r.held}/{len(r.outcomes)}"
        )
    return "\n".join(lines)
