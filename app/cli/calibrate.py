"""grasplab calibrate: fit again the values the lab calibrates to paper numbers, print the
residuals, and say whether the shipped values are the fitted ones."""

from __future__ import annotations

import argparse
import json
from typing import Any

# How close the shipped value must be to the fit: it is shipped rounded to the ohm.
R_W_ROUNDING_OHM = 0.5


def add_commands(sub: Any) -> None:
    p = sub.add_parser(
        "calibrate",
        help="fit the calibrated values again and print their residuals",
        description="Fit again each value the lab calibrates by a formula to a paper "
        "quantity (grasplab assumptions lists them as calibrated), print the fit, the "
        "residuals against the paper's numbers and whether the shipped value is the fit "
        "(exit code 1 if not). Values calibrated by running trials name the experiment "
        "that chooses them (grasplab experiment run NAME).",
    )
    p.set_defaults(run=run_calibrate)
    p.add_argument("--json", action="store_true", help="one JSON object")


def fsr_bridge() -> dict[str, Any]:
    """Seed 000 Table 1: the bridge resistance R_w from the sensitivities S_m."""
    from grasplab.sim.sensors import (
        BRIDGE_RESISTANCE_OHM,
        TABLE1_SENSITIVITY_V_PER_N,
        fit_bridge_resistance,
    )

    r_w, sens = fit_bridge_resistance()
    fingers = ("thumb", "index", "middle")
    return {
        "name": "fsr.bridge_resistance",
        "target": "seed 000 Table 1, S_m = (V(0) - V(8 N)) / 8 N",
        "fitted": r_w,
        "shipped": BRIDGE_RESISTANCE_OHM,
        "unit": "ohm",
        "same": abs(r_w - BRIDGE_RESISTANCE_OHM) <= R_W_ROUNDING_OHM,
        "residuals": [
            {"what": f"S_m {f} (V/N)", "sim": s, "paper": t, "residual": s - t}
            for f, s, t in zip(fingers, sens, TABLE1_SENSITIVITY_V_PER_N, strict=True)
        ],
    }


# Seed 000 Table 3: where the fingers touched each object (index, thumb), mm: the cup's
# predetermined positions as the PD reached them, the 8 cm cylinder's index as the PD on the
# cup's positions reached it (the larger cylinder stops it), and the learned CPG's positions
# on the smaller cylinders (the learning reaches for contact).
TABLE3_TOUCH_MM = {
    "cup": (16.7, 9.4),
    "cylinder80": (15.4, 9.1),
    "cylinder34": (18.4, 14.7),
    "cylinder20": (20.2, 17.6),
}


def kinematics() -> dict[str, Any]:
    """The planner's touch positions (tri-digital) beside Table 3's. Not yet a fit: the
    hand's unstated geometry (pulley radii, open posture, the thumb's base) and where the
    object sits are what a fit would choose (issue 21); here the residuals are reported."""
    from grasplab.sim.hand import HandParams
    from grasplab.sim.plans import plan_grasp
    from grasplab.sim.scene import slider_refs_m

    hand = HandParams()
    rows = []
    for name, (index_mm, thumb_mm) in TABLE3_TOUCH_MM.items():
        index, _, thumb, _ = slider_refs_m(plan_grasp(name, "tri", hand), hand)
        for what, sim, paper in (("index", index, index_mm), ("thumb", thumb, thumb_mm)):
            sim_mm = 1000.0 * sim
            rows.append(
                {
                    "what": f"{name} {what} touch (mm)",
                    "sim": sim_mm,
                    "paper": paper,
                    "residual": sim_mm - paper,
                }
            )
    return {
        "name": "hand kinematics (hand.pulley_r1, hand.pulley_r2, the thumb, the placement)",
        "target": "seed 000 Table 3's touch positions",
        "fitted": None,
        "residuals": rows,
    }


def by_experiment() -> list[dict[str, str]]:
    """The calibrated register entries that an experiment's trials choose."""
    from grasplab.app.experiments.spec import catalogue, load

    return [{"name": n, "experiment": name} for name in catalogue() for n in load(name).calibrates]


def run_calibrate(args: argparse.Namespace) -> int:
    fits = [fsr_bridge()]
    chosen = by_experiment()
    pending = [kinematics()]
    if args.json:
        print(json.dumps({"fits": fits, "by_experiment": chosen, "not_fitted": pending}))
    else:
        for f in fits:
            state = "shipped as fitted" if f["same"] else f"SHIPPED {f['shipped']:g} DIFFERS"
            print(f"{f['name']}: {f['fitted']:.6g} {f['unit']} ({state}); target {f['target']}")
            _print_residuals(f["residuals"], 22, ".4f")
        for c in chosen:
            print(f"{c['name']}: chosen by trials, grasplab experiment run {c['experiment']}")
        for f in pending:
            print(f"{f['name']}: not fitted yet; residuals against {f['target']}")
            _print_residuals(f["residuals"], 26, "6.1f")
    return 0 if all(f["same"] for f in fits) else 1


def _print_residuals(rows: list[dict[str, Any]], width: int, fmt: str) -> None:
    for r in rows:
        print(
            f"  {r['what']:{width}s} sim {r['sim']:{fmt}}  paper {r['paper']:{fmt}}  "
            f"residual {r['residual']:+{fmt}}"
        )
