"""Experiments: many seeded trials fanned out over worker processes.

`table6` is seed 000's slip experiment, its Tables 6 and 7: the cup and the egg in a
tri-digital grasp, the highlighter and the egg in a bi-digital one, with low, "precarious"
force references; without slip prevention two 1 cm pushes at 4 cm/s, with slip prevention one
1 cm push at 2 or 4 cm/s. Six repetitions per cell in the paper (72 trials); a failure is a
drop or a lost thumb/index contact. The law is the `seed000` preset (the published one).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

from grasplab.app.batch.trial import TrialSpec, run_trial

# (label, slip prevention, pushes, speed m/s): the paper's three columns.
TABLE6_CONDITIONS: tuple[tuple[str, bool, int, float], ...] = (
    ("no slip control, 2 pushes at 4 cm/s", False, 2, 0.04),
    ("slip control, 1 push at 2 cm/s", True, 1, 0.02),
    ("slip control, 1 push at 4 cm/s", True, 1, 0.04),
)
# The paper's rows (Table 6), in its order.
TABLE6_GRASPS: tuple[tuple[str, str], ...] = (
    ("cup", "tri"),
    ("highlighter", "bi"),
    ("egg", "tri"),
    ("egg", "bi"),
)
FAILURES = ("dropped", "unstable", "crushed", "diverged")
TABLE6_PRESET = "seed000"

# Seed 000 Table 6: failure percentage per row and column.
PAPER_TABLE6: dict[tuple[str, str], tuple[float, float, float]] = {
    ("cup", "tri"): (83.0, 0.0, 16.0),
    ("highlighter", "bi"): (16.0, 0.0, 0.0),
    ("egg", "tri"): (33.0, 0.0, 0.0),
    ("egg", "bi"): (50.0, 0.0, 0.0),
}
# Seed 000 Table 7: mean force error (N) and mean position error (m), mean and SD.
PAPER_TABLE7_FORCE: dict[tuple[str, str], tuple[tuple[float, float], ...]] = {
    ("cup", "tri"): ((0.15, 0.03), (0.28, 0.02), (0.30, 0.02)),
    ("highlighter", "bi"): ((0.12, 0.01), (0.22, 0.01), (0.28, 0.03)),
    ("egg", "tri"): ((0.21, 0.03), (0.40, 0.03), (0.41, 0.01)),
    ("egg", "bi"): ((0.21, 0.02), (0.41, 0.03), (0.36, 0.03)),
}
PAPER_TABLE7_POSITION: dict[tuple[str, str], tuple[tuple[float, float], ...]] = {
    ("cup", "tri"): ((0.0027, 0.0001), (0.0026, 0.0001), (0.0026, 0.0001)),
    ("highlighter", "bi"): ((0.0014, 0.0001), (0.0001, 0.0001), (0.0018, 0.0001)),
    ("egg", "tri"): ((0.0013, 0.0001), (0.0013, 0.0001), (0.0015, 0.0001)),
    ("egg", "bi"): ((0.0011, 0.0001), (0.0015, 0.0001), (0.0011, 0.0001)),
}


def mean_sd(xs: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for fewer than two values)."""
    n = len(xs)
    if n == 0:
        return (math.nan, math.nan)
    m = sum(xs) / n
    if n < 2:
        return (m, 0.0)
    return (m, math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1)))


@dataclass(frozen=True)
class TrialRow:
    """What one trial of the experiment gives a cell."""

    seed: int
    outcome: str
    failure_reason: str
    force_error_n: float
    position_error_m: float
    thumb_aa_error_rad: float
    max_slip_m: float
    e_s_m: float


@dataclass(frozen=True)
class CellResult:
    """One object and condition over its seeds."""

    object: str
    grasp: str
    condition: str
    trials: tuple[TrialRow, ...]

    @property
    def outcomes(self) -> tuple[str, ...]:
        return tuple(t.outcome for t in self.trials)

    @property
    def failure_pct(self) -> float:
        bad = sum(o in FAILURES for o in self.outcomes)
        return 100.0 * bad / max(len(self.outcomes), 1)

    @property
    def force_error_n(self) -> tuple[float, float]:
        return mean_sd([t.force_error_n for t in self.trials])

    @property
    def position_error_m(self) -> tuple[float, float]:
        return mean_sd([t.position_error_m for t in self.trials])

    @property
    def thumb_aa_error_rad(self) -> tuple[float, float]:
        return mean_sd([t.thumb_aa_error_rad for t in self.trials])

    def to_dict(self) -> dict[str, Any]:
        key = (self.object, self.grasp)
        col = [c[0] for c in TABLE6_CONDITIONS].index(self.condition)
        return {
            "object": self.object,
            "grasp": self.grasp,
            "condition": self.condition,
            "outcomes": list(self.outcomes),
            "failure_pct": self.failure_pct,
            "paper_failure_pct": PAPER_TABLE6[key][col],
            "force_error_n": list(self.force_error_n),
            "paper_force_error_n": list(PAPER_TABLE7_FORCE[key][col]),
            "position_error_m": list(self.position_error_m),
            "paper_position_error_m": list(PAPER_TABLE7_POSITION[key][col]),
            "thumb_aa_error_rad": list(self.thumb_aa_error_rad),
            "trials": [t.__dict__ for t in self.trials],
        }


def _row(spec: TrialSpec) -> TrialRow:
    r = run_trial(spec)
    m = r.metrics
    e_s = r.law_state.get("e_s_m", 0.0)
    return TrialRow(
        seed=spec.seed,
        outcome=m.outcome,
        failure_reason=m.failure_reason,
        force_error_n=m.mean_force_error_n,
        position_error_m=m.mean_position_error_m,
        thumb_aa_error_rad=m.mean_thumb_aa_error_rad,
        max_slip_m=m.max_slip_distance_m,
        e_s_m=float(e_s) if isinstance(e_s, int | float) else 0.0,
    )


def table6_specs(
    seeds: int = 6, preset: str = TABLE6_PRESET, grasps: Sequence[tuple[str, str]] = TABLE6_GRASPS
) -> list[tuple[tuple[str, str, str], TrialSpec]]:
    """Every trial of the protocol, keyed by (object, grasp, condition)."""
    specs: list[tuple[tuple[str, str, str], TrialSpec]] = []
    for obj, grasp in grasps:
        for label, slip, pushes, speed in TABLE6_CONDITIONS:
            for seed in range(seeds):
                spec = TrialSpec(
                    object=obj,
                    grasp=grasp,
                    preset=preset,
                    slip=slip,
                    pushes=pushes,
                    speed_mps=speed,
                    seed=seed,
                )
                specs.append(((obj, grasp, label), spec))
    return specs


def table6(
    seeds: int = 6,
    workers: int = 2,
    preset: str = TABLE6_PRESET,
    grasps: Sequence[tuple[str, str]] = TABLE6_GRASPS,
) -> list[CellResult]:
    """Run the seed 000 Table 6/7 protocol; trials run in worker processes, never threads."""
    specs = table6_specs(seeds, preset, grasps)
    with ProcessPoolExecutor(max_workers=workers) as pool:
        rows = list(pool.map(_row, [s for _, s in specs]))
    cells: dict[tuple[str, str, str], list[TrialRow]] = {}
    for (key, _), row in zip(specs, rows, strict=True):
        cells.setdefault(key, []).append(row)
    return [CellResult(o, g, c, tuple(v)) for (o, g, c), v in cells.items()]


def _pm(mean_sd_pair: Sequence[float], scale: float = 1.0, digits: int = 2) -> str:
    m, sd = mean_sd_pair
    return f"{m * scale:.{digits}f} +- {sd * scale:.{digits}f}"


def format_table6(cells: Sequence[CellResult]) -> str:
    """Tables 6 and 7 as the paper lays them out, the sim's value beside the paper's."""
    labels = [c[0] for c in TABLE6_CONDITIONS]
    rows = [(c.object, c.grasp) for c in cells]
    order = [g for g in TABLE6_GRASPS if g in rows] or sorted(set(rows))
    by = {(c.object, c.grasp, c.condition): c for c in cells}
    out = ["Table 6: failure % (sim / paper)", "object (grasp) | trials | " + " | ".join(labels)]
    for obj, grasp in order:
        row = [by[(obj, grasp, lab)] for lab in labels if (obj, grasp, lab) in by]
        n = len(row[0].trials) if row else 0
        paper = PAPER_TABLE6.get((obj, grasp))
        cols = [
            f"{c.failure_pct:.0f} / {paper[i]:.0f}" if paper else f"{c.failure_pct:.0f}"
            for i, c in enumerate(row)
        ]
        out.append(f"{obj} ({grasp}) | {n} | " + " | ".join(cols))
    tables: tuple[
        tuple[str, dict[tuple[str, str], tuple[tuple[float, float], ...]], str, float], ...
    ] = (
        ("mean force error, N (sim mean +- SD / paper)", PAPER_TABLE7_FORCE, "force", 1.0),
        (
            "mean slider position error |x_ds - x_s|, mm (sim / paper)",
            PAPER_TABLE7_POSITION,
            "position",
            1e3,
        ),
    )
    for title, paper_table, metric, scale in tables:
        out += ["", f"Table 7: {title}", "object (grasp) | " + " | ".join(labels)]
        for obj, grasp in order:
            ref_row = paper_table.get((obj, grasp))
            cols = []
            for i, lab in enumerate(labels):
                c = by.get((obj, grasp, lab))
                if c is None:
                    continue
                value = c.force_error_n if metric == "force" else c.position_error_m
                ref = f" / {_pm(ref_row[i], scale)}" if ref_row else ""
                cols.append(_pm(value, scale) + ref)
            out.append(f"{obj} ({grasp}) | " + " | ".join(cols))
    out += ["", "thumb A/A error, mrad (sim; the paper reports none)"]
    for obj, grasp in order:
        cols = [
            _pm(by[(obj, grasp, lab)].thumb_aa_error_rad, 1e3, 1)
            for lab in labels
            if (obj, grasp, lab) in by
        ]
        out.append(f"{obj} ({grasp}) | " + " | ".join(cols))
    return "\n".join(out)
