"""Experiments: many seeded trials fanned out over worker processes.

`table6` is seed 000's slip experiment (its Table 6): the cup in a tri-digital and the
highlighter in a bi-digital grasp with low, "precarious" force references; without slip
prevention two 1 cm pushes at 4 cm/s, with slip prevention one 1 cm push at 2 or 4 cm/s.
Six repetitions per cell in the paper; a failure is a drop or a lost thumb/index contact.
"""

from __future__ import annotations

from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

from app.trial import TrialSpec, run_trial

# (label, slip prevention, pushes, speed m/s): the paper's three columns.
TABLE6_CONDITIONS: tuple[tuple[str, bool, int, float], ...] = (
    ("no slip control, 2 pushes at 4 cm/s", False, 2, 0.04),
    ("slip control, 1 push at 2 cm/s", True, 1, 0.02),
    ("slip control, 1 push at 4 cm/s", True, 1, 0.04),
)
TABLE6_GRASPS: tuple[tuple[str, str], ...] = (("cup", "tri"), ("highlighter", "bi"))
FAILURES = ("dropped", "unstable", "crushed", "diverged")
# Seed 000's law as published: each fingertip's force integral on its own error.
TABLE6_LAW = {"integral_common": 0.0}


@dataclass(frozen=True)
class CellResult:
    """One object and condition over its seeds."""

    object: str
    grasp: str
    condition: str
    outcomes: tuple[str, ...]

    @property
    def failure_pct(self) -> float:
        bad = sum(o in FAILURES for o in self.outcomes)
        return 100.0 * bad / max(len(self.outcomes), 1)


def _outcome(spec: TrialSpec) -> str:
    return run_trial(spec).metrics.outcome


def table6(seeds: int = 6, workers: int = 2) -> list[CellResult]:
    """Run the seed 000 Table 6 protocol; trials run in worker processes, never threads."""
    specs: list[tuple[tuple[str, str, str], TrialSpec]] = []
    for obj, grasp in TABLE6_GRASPS:
        for label, slip, pushes, speed in TABLE6_CONDITIONS:
            for seed in range(seeds):
                spec = TrialSpec(
                    object=obj,
                    grasp=grasp,
                    slip=slip,
                    pushes=pushes,
                    speed_mps=speed,
                    seed=seed,
                    controller_params=TABLE6_LAW,
                )
                specs.append(((obj, grasp, label), spec))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        outcomes = list(pool.map(_outcome, [s for _, s in specs]))
    cells: dict[tuple[str, str, str], list[str]] = {}
    for (key, _), out in zip(specs, outcomes, strict=True):
        cells.setdefault(key, []).append(out)
    return [CellResult(o, g, c, tuple(v)) for (o, g, c), v in cells.items()]


def format_table6(cells: Sequence[CellResult]) -> str:
    """The table as the paper lays it out: one row per object, failure % per condition."""
    labels = [c[0] for c in TABLE6_CONDITIONS]
    lines = ["object (grasp) | trials | " + " | ".join(f"failure % {lab}" for lab in labels)]
    for obj, grasp in TABLE6_GRASPS:
        row = [c for c in cells if c.object == obj and c.grasp == grasp]
        by = {c.condition: c for c in row}
        n = len(row[0].outcomes) if row else 0
        pct = " | ".join(f"{by[lab].failure_pct:.0f}" for lab in labels if lab in by)
        lines.append(f"{obj} ({grasp}) | {n} | {pct}")
    return "\n".join(lines)
