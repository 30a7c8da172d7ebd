"""Seed 000's high-level experiments: Tables 2, 3 and 4, from CPG learning runs in the sim.

Learning runs are files in one folder (`<object>-<grasp>-<init>.json`, `grasplab learn cpg`'s
format), made when missing and resumed when short, so the three tables share them: Table 3's
learned CPGs are Table 2's runs from zero.

- Table 2: learning from zero against learning from the plastic cup's parameters (the cup's
  own run from zero) for the 8, 3.4 and 2 cm cylinders and the cup: the mean cost of the last
  five periods, and the periods needed: the first period whose five-period mean comes within
  10 % of the run's cost drop of its final level.
- Table 3: PD with the cup's predetermined slider positions (preset seed000-pd, references
  from the cup) against the learned CPG (the seed000 law on its references) on cylinder80,
  cup, cylinder34 and cylinder20: success over 10 seeded trials (the object rests on its
  support, which drops away once the grasp has formed; success: held at the end) and the
  slider positions achieved, mean and SD.
- Table 4: the mean cost of the first and of the last five periods for cup tri, egg bi, egg
  tri, highlighter bi.
Costs are in finger-seconds (sim.metrics.ContactCounters over a 3 s rollout); the paper's are
in its own counter units, so compare their trends, not their values.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplab.app.batch.learning import LearningRun, learn
from grasplab.app.batch.trial import TrialSpec, run_trial
from grasplab.controllers.interface import INDEX, MIDDLE, THUMB_FE

TABLE2_OBJECTS = ("cylinder80", "cup", "cylinder34", "cylinder20")
TABLE3_OBJECTS = ("cylinder80", "cup", "cylinder34", "cylinder20")
TABLE4_GRASPS = (("cup", "tri"), ("egg", "bi"), ("egg", "tri"), ("highlighter", "bi"))
TABLE3_TRIALS = 10
TABLE3_DURATION_S = 6.0
# Seed 000 Table 2: (mean cost, number of trials) from zero, and from the plastic cup.
PAPER_TABLE2: dict[str, tuple[tuple[float, int], tuple[float, int] | None]] = {
    "cylinder80": ((1.7, 40), None),
    "cup": ((4.0, 52), None),
    "cylinder34": ((4.1, 55), (0.1, 18)),
    "cylinder20": ((5.7, 60), (0.3, 30)),
}
# Seed 000 Table 3: success rate (%) of the PD with predetermined positions and of the CPG,
# and the achieved (index, middle, thumb) slider positions, mm.
PAPER_TABLE3: dict[str, dict[str, tuple[float, tuple[float, float, float]]]] = {
    "cylinder80": {"pd": (100, (15.4, 16.1, 9.1)), "cpg": (100, (15.5, 16.1, 8.6))},
    "cup": {"pd": (100, (16.7, 16.7, 9.4)), "cpg": (100, (16.5, 16.4, 9.0))},
    "cylinder34": {"pd": (0, (17.0, 16.7, 9.3)), "cpg": (100, (18.4, 18.4, 14.8))},
    "cylinder20": {"pd": (0, (17.0, 16.8, 9.6)), "cpg": (100, (20.2, 20.0, 17.7))},
}
# Seed 000 Table 4: mean cost at the start and at the end of learning.
PAPER_TABLE4: dict[tuple[str, str], tuple[float, float]] = {
    ("cup", "tri"): (16.1, 4.0),
    ("egg", "bi"): (5.1, 1.53),
    ("egg", "tri"): (3.3, 1.61),
    ("highlighter", "bi"): (12.9, 8.0),
}


@dataclass
class Runs:
    """The folder of learning runs the tables share."""

    folder: Path
    periods: int = 50
    rollouts: int = 8
    workers: int = 2
    seed: int = 0
    progress: Callable[[str], None] = lambda _: None

    def get(self, object_name: str, grasp: str, init: str = "zero") -> LearningRun:
        """The run, learned (or finished) if the folder lacks it."""
        self.folder.mkdir(parents=True, exist_ok=True)
        tag = "zero" if init == "zero" else Path(init).stem
        path = self.folder / f"{object_name}-{grasp}-{tag}.json"
        if path.exists():
            run = LearningRun.from_dict(json.loads(path.read_text()))
            if len(run.costs) >= self.periods and run.mean_cost is not None:
                return run
        self.progress(f"learning {object_name} {grasp} from {tag}")
        return learn(
            object_name,
            grasp,
            init=init,
            periods=self.periods,
            rollouts=self.rollouts,
            seed=self.seed,
            workers=self.workers,
            out=path,
            resume=True,
        )

    def path(self, object_name: str, grasp: str, init: str = "zero") -> Path:
        tag = "zero" if init == "zero" else Path(init).stem
        return self.folder / f"{object_name}-{grasp}-{tag}.json"


def mean_sd(xs: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for fewer than two values)."""
    if not xs:
        return (math.nan, math.nan)
    return (float(np.mean(xs)), float(np.std(xs, ddof=1)) if len(xs) > 1 else 0.0)


def ends(costs: list[float], n: int = 5) -> tuple[float, float]:
    """Mean cost of the first and of the last n periods (seed 000 Table 4)."""
    return float(np.mean(costs[:n])), float(np.mean(costs[-n:]))


def periods_needed(costs: list[float], n: int = 5, within: float = 0.1) -> int:
    """The first period whose n-period mean is within `within` of the run's drop (start
    mean minus end mean) of the end mean."""
    start, end = ends(costs, n)
    band = within * abs(start - end)
    for k in range(len(costs)):
        window = costs[max(0, k - n + 1) : k + 1]
        if abs(float(np.mean(window)) - end) <= band:
            return k + 1
    return len(costs)


def table2(runs: Runs) -> list[dict[str, Any]]:
    cup = runs.get("cup", "tri")
    cup_file = str(runs.path("cup", "tri"))
    rows = []
    for obj in TABLE2_OBJECTS:
        zero = cup if obj == "cup" else runs.get(obj, "tri")
        row: dict[str, Any] = {
            "object": obj,
            "from_zero": {
                "cost": ends(zero.costs)[1],
                "periods": periods_needed(zero.costs),
            },
            "paper_from_zero": PAPER_TABLE2[obj][0],
        }
        if PAPER_TABLE2[obj][1] is not None:
            cupped = runs.get(obj, "tri", init=cup_file)
            row["from_cup"] = {
                "cost": ends(cupped.costs)[1],
                "periods": periods_needed(cupped.costs),
            }
            row["paper_from_cup"] = PAPER_TABLE2[obj][1]
        rows.append(row)
    return rows


def table4(runs: Runs) -> list[dict[str, Any]]:
    rows = []
    for obj, grasp in TABLE4_GRASPS:
        start, end = ends(runs.get(obj, grasp).costs)
        rows.append(
            {
                "object": obj,
                "grasp": grasp,
                "start": start,
                "end": end,
                "paper": PAPER_TABLE4[obj, grasp],
            }
        )
    return rows


def _trial(spec: TrialSpec) -> dict[str, Any]:
    return run_trial(spec).to_dict()


def table3(runs: Runs, trials: int = TABLE3_TRIALS) -> dict[str, Any]:
    specs: list[tuple[str, str, TrialSpec]] = []
    for obj in TABLE3_OBJECTS:
        cpg = str(runs.path(obj, "tri"))
        runs.get(obj, "tri")
        for seed in range(trials):
            for method in ("pd", "cpg"):
                spec = TrialSpec(
                    object=obj,
                    grasp="tri",
                    preset="seed000-pd" if method == "pd" else "seed000",
                    references_from="cup" if method == "pd" else None,
                    cpg=cpg if method == "cpg" else None,
                    # The CPG's x_ds as it gives it, as in learning (app.batch.learning).
                    controller_params=(
                        {} if method == "pd" else {"closure_offset_m": 0.0, "grip_squeeze": 0.0}
                    ),
                    pushes=0,
                    duration_s=TABLE3_DURATION_S,
                    start="support",
                    seed=seed,
                )
                specs.append((obj, method, spec))
    with ProcessPoolExecutor(runs.workers) as pool:
        results = list(pool.map(_trial, [s for _, _, s in specs]))
    rows = []
    for obj in TABLE3_OBJECTS:
        for method in ("pd", "cpg"):
            mine = [
                r for (o, m, _), r in zip(specs, results, strict=True) if (o, m) == (obj, method)
            ]
            held = [r["outcome"] == "held" for r in mine]
            pos = {
                name: mean_sd([r["drive_pos_m"][d] for r in mine])
                for name, d in (("index", INDEX), ("middle", MIDDLE), ("thumb", THUMB_FE))
            }
            paper_rate, paper_pos = PAPER_TABLE3[obj][method]
            rows.append(
                {
                    "object": obj,
                    "method": method,
                    "success_rate": sum(held) / len(held),
                    "positions_m": {k: {"mean": v[0], "sd": v[1]} for k, v in pos.items()},
                    "failures": sorted({r["failure_reason"] for r in mine if r["failure_reason"]}),
                    "paper_success_rate": paper_rate / 100.0,
                    "paper_positions_mm": dict(
                        zip(("index", "middle", "thumb"), paper_pos, strict=True)
                    ),
                }
            )
    return {"rows": rows}


def format_table2(rows: list[dict[str, Any]]) -> str:
    out = [
        f"{'object':12s} {'from zero: cost, periods':>26s} {'paper':>12s}"
        f"   {'from cup':>16s} {'paper':>10s}"
    ]
    for r in rows:
        z, pz = r["from_zero"], r["paper_from_zero"]
        line = f"{r['object']:12s} {z['cost']:14.2f} {z['periods']:8d}   {pz[0]:5.1f} {pz[1]:4d}"
        if "from_cup" in r:
            c, pc = r["from_cup"], r["paper_from_cup"]
            line += f"   {c['cost']:8.2f} {c['periods']:6d}   {pc[0]:5.1f} {pc[1]:3d}"
        out.append(line)
    return "\n".join(out)


def format_table3(d: dict[str, Any]) -> str:
    out = [
        f"{'object':12s} {'method':6s} {'success':>8s} {'paper':>6s}"
        "   index / middle / thumb (mm, sim; paper)"
    ]
    for r in d["rows"]:
        p = r["positions_m"]
        sim = " / ".join(
            f"{p[k]['mean'] * 1e3:5.1f}±{p[k]['sd'] * 1e3:.1f}"
            for k in ("index", "middle", "thumb")
        )
        paper = " / ".join(f"{v:.1f}" for v in r["paper_positions_mm"].values())
        out.append(
            f"{r['object']:12s} {r['method']:6s} {100 * r['success_rate']:7.0f}% "
            f"{100 * r['paper_success_rate']:5.0f}%   {sim};  {paper}"
        )
    return "\n".join(out)


def format_table4(rows: list[dict[str, Any]]) -> str:
    out = [f"{'object':12s} {'grasp':5s} {'start':>7s} {'end':>7s}   paper start, end"]
    for r in rows:
        out.append(
            f"{r['object']:12s} {r['grasp']:5s} {r['start']:7.2f} {r['end']:7.2f}   "
            f"{r['paper'][0]:5.1f}, {r['paper'][1]:5.2f}"
        )
    return "\n".join(out)
