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


# The hold that measures delta, how far past the touch the stopped drives sit: seed 000's PD
# on the cup's positions (Table 3's first method), no push, no variability.
DELTA_HOLD = {"object": "cup", "grasp": "tri", "preset": "seed000-pd", "pushes": 0}


def stop_past_touch() -> float:
    """delta: the PD's hold of the cup, where its index, middle and thumb end past their
    planned touch (mean of the three), m."""
    from grasplab.app.batch.trial import run_trial
    from grasplab.app.batch.trialspec import TrialSpec
    from grasplab.app.rig import planned_x_ds
    from grasplab.sim.hand import HandParams
    from grasplab.sim.plans import plan_grasp

    hand = HandParams()
    result = run_trial(TrialSpec(**DELTA_HOLD, variability="none"))  # type: ignore[arg-type]
    touch = planned_x_ds(plan_grasp("cup", "tri", hand), hand)
    ends = result.drive_pos_m
    return sum(ends[i] - touch[i] for i in (0, 1, 2)) / 3.0


# How close a shipped kinematic value must be to its fit: r1 is shipped to 0.01 mm, the thumb's
# scale to 0.01, theta_full to 0.01; the slack within half an encoder count (25 mm / 255), the
# resolution of the drives' end positions that delta is read from.
R1_TOLERANCE_M = 0.5e-5
SCALE_TOLERANCE = 0.005
THETA_TOLERANCE = 0.015
SLACK_TOLERANCE_COUNTS = 0.5


def kinematics() -> list[dict[str, Any]]:
    """sim.kinematics' fit of Table 3's stops (r1, the thumb's pulley scale, the slack) and
    the theta map fitted with the slack, each against its shipped value."""
    from grasplab.controllers.cpg import THETA_FULL, fit_theta_full
    from grasplab.controllers.pd import ENCODER_COUNTS
    from grasplab.sim.hand import HandParams
    from grasplab.sim.kinematics import fit_table3

    hand = HandParams()
    fit = fit_table3(hand)
    delta = stop_past_touch()
    slack = fit.slack_m(delta)
    theta_full, theta_rows = fit_theta_full(hand.tendon_slack_m, hand.slider_travel_m)
    slack_tol = SLACK_TOLERANCE_COUNTS * hand.slider_travel_m / ENCODER_COUNTS
    stops = "seed 000 Table 3's slider positions where the fingers stop (index and thumb)"
    values = [
        ("hand.pulley_r1", fit.pulley_r1_m(hand), hand.pulley_mcp_m, R1_TOLERANCE_M, "m", stops),
        (
            "hand.thumb_pulley_scale",
            fit.thumb_pulley_scale,
            hand.thumb_pulley_scale,
            SCALE_TOLERANCE,
            "",
            stops,
        ),
        (
            "hand.tendon_slack",
            slack,
            hand.tendon_slack_m,
            slack_tol,
            "m",
            f"{stops}, less the PD's stop past the touch ({1000 * delta:.2f} mm)",
        ),
        (
            "cpg.theta_full_range",
            theta_full,
            THETA_FULL,
            THETA_TOLERANCE,
            "theta",
            "seed 000 Table 3's desired positions for the CPG on the cup from Table 5's set",
        ),
    ]
    out: list[dict[str, object]] = [
        {
            "name": name,
            "target": target,
            "fitted": fitted,
            "shipped": shipped,
            "unit": unit,
            "same": abs(fitted - shipped) <= tol,
            "residuals": [],
        }
        for name, fitted, shipped, tol, unit, target in values
    ]
    out[0]["residuals"] = [  # one fit for the three: its residuals once
        {"what": f"{o} {f} stop (mm)", "sim": sim, "paper": mm, "residual": sim - mm}
        for o, f, sim, mm in fit.rows
    ]
    out[3]["residuals"] = [
        {"what": f"cup CPG {f} desired (mm)", "sim": sim, "paper": mm, "residual": sim - mm}
        for f, sim, mm in theta_rows
    ]
    return out


# Seed 000 on its Table 6 and 7 trials: "the fingers closed quickly, taking around 0.5 s to
# reach a steady position". The check: the published law's closing on the cup (no push, no
# variability), each flexion drive's 2 % settling time to where it stands at the release;
# "around" read as within half of it either way.
SETTLING_HOLD = {"object": "cup", "grasp": "tri", "preset": "seed000", "pushes": 0}
SETTLING_PAPER_S = 0.5
SETTLING_BAND = 0.02
SETTLING_AROUND = 0.5


def settling() -> dict[str, Any]:
    """The drives' settling time on the cup against seed 000's "around 0.5 s"."""
    import numpy as np

    from grasplab.app.batch.trial import run_trial
    from grasplab.app.batch.trialspec import TrialSpec

    spec = TrialSpec(**SETTLING_HOLD, variability="none")  # type: ignore[arg-type]
    result = run_trial(spec, record=True)
    series = result.series
    assert series is not None and result.release_s is not None
    t = series["time_s"]
    closing = t < result.release_s
    rows: list[dict[str, Any]] = []
    times: list[float] = []
    for drive in ("index", "middle", "thumb_fe"):
        x = series[f"pos_{drive}"][closing]
        end = x[-1]
        out = np.nonzero(np.abs(x - end) > SETTLING_BAND * end)[0]
        settled = float(t[closing][out[-1] + 1]) if len(out) else 0.0
        times.append(settled)
        rows.append(
            {
                "what": f"{drive} 2 % settling (s)",
                "sim": settled,
                "paper": SETTLING_PAPER_S,
                "residual": settled - SETTLING_PAPER_S,
            }
        )
    slowest = max(times)
    return {
        "name": "drives.settling",
        "target": "seed 000: the fingers take 'around 0.5 s to reach a steady position'",
        "sim": slowest,
        "paper": SETTLING_PAPER_S,
        "unit": "s",
        "agrees": abs(slowest - SETTLING_PAPER_S) <= SETTLING_AROUND * SETTLING_PAPER_S,
        "residuals": rows,
    }


# Seed 000's FSR 400 measures "up to 20 N" (its range of interest 10 N): the drives' force limit
# (hand.motor_force_max) is the largest, in 10 N steps, at which no sensed fingertip's stall
# force passes it. The check: each flexion drive held at its limit for 2 s on seed 000's sturdy
# objects, the scene holding the object, each sensed pad's steady normal force at the end.
STALL_OBJECTS = (("cylinder80", "tri"), ("highlighter", "bi"), ("egg", "tri"))
STALL_RANGE_N = 20.0
STALL_S = 2.0


def stall_force() -> dict[str, Any]:
    """The fingertips' stall forces with the drives at their limit, against the FSR's range."""
    from grasplab.sim.hand import SENSED
    from grasplab.sim.scene import SceneConfig
    from grasplab.sim.tick import TIP_STRIDE, TIPS
    from grasplab.sim.world import World

    rows: list[dict[str, Any]] = []
    for name, grasp in STALL_OBJECTS:
        world = World.build(SceneConfig(name, grasp, start="fixed"))
        m, d = world.model, world.data
        for motor in ("motor_index", "motor_middle", "motor_thumb_fe"):
            d.ctrl[m.actuator(motor).id] = m.actuator(motor).ctrlrange[1]
        while world.time_s < STALL_S:
            world.step()
        for k, f in enumerate(SENSED):
            force = float(world.sensordata[TIPS + k * TIP_STRIDE + 1])
            rows.append(
                {
                    "what": f"{name} {f} stall (N)",
                    "sim": force,
                    "paper": STALL_RANGE_N,
                    "residual": force - STALL_RANGE_N,
                }
            )
    peak = max(r["sim"] for r in rows)
    return {
        "name": "drives.stall_force",
        "target": "seed 000: the FSR 400 measures up to 20 N",
        "sim": peak,
        "paper": STALL_RANGE_N,
        "unit": "N",
        "agrees": peak <= STALL_RANGE_N,
        "residuals": rows,
    }


# The finger-base force sensors' contact threshold (ft.threshold): above everything they read
# in free space, where the finger's own inertia loads its base. Its fastest motion is the PD
# closing on air at full drive speed (the orange out of reach, start "free"), read without
# noise; the threshold is the next 0.1 N step above that reading's peak.
FT_FREE_SPEC = {"object": "orange", "grasp": "tri", "controller": "pd", "start": "free"}
FT_FREE_S = 2.0
FT_STEP_N = 0.1


def ft_threshold() -> dict[str, Any]:
    """ft.threshold from the base sensors' free-space peak."""
    import math

    from grasplab.app.batch.protocol import build_rig
    from grasplab.app.batch.trialspec import TrialSpec
    from grasplab.sim.hand import SENSED
    from grasplab.sim.sensors import FT_THRESHOLD_N

    spec = TrialSpec(
        **FT_FREE_SPEC,  # type: ignore[arg-type]
        slip=False,
        pushes=0,
        variability="none",
        force_sensor="base-ft",
        ft_noise_n=0.0,
        ft_threshold_n=0.0,
    )
    rig, _, _ = build_rig(spec)
    peak = [0.0] * len(SENSED)
    while rig.world.time_s < FT_FREE_S:
        rig.tick()
        peak = [max(a, float(b)) for a, b in zip(peak, rig.obs.force_n, strict=True)]
    fitted = math.ceil(max(peak) / FT_STEP_N - 1e-9) * FT_STEP_N
    return {
        "name": "ft.threshold",
        "target": "above the base sensors' free-space peak while the PD closes on air at full "
        "speed, in 0.1 N steps",
        "fitted": fitted,
        "shipped": FT_THRESHOLD_N,
        "unit": "N",
        "same": math.isclose(fitted, FT_THRESHOLD_N),
        "residuals": [
            {"what": f"{f} free-space peak (N)", "sim": x, "paper": fitted, "residual": x - fitted}
            for f, x in zip(SENSED, peak, strict=True)
        ],
    }


def by_experiment() -> list[dict[str, str]]:
    """The calibrated register entries that an experiment's trials choose."""
    from grasplab.app.experiments.spec import catalogue, load

    return [{"name": n, "experiment": name} for name in catalogue() for n in load(name).calibrates]


def run_calibrate(args: argparse.Namespace) -> int:
    fits = [fsr_bridge(), *kinematics(), ft_threshold()]
    chosen = by_experiment()
    checks = [settling(), stall_force()]
    if args.json:
        print(json.dumps({"fits": fits, "by_experiment": chosen, "checks": checks}))
    else:
        for f in fits:
            state = "shipped as fitted" if f["same"] else f"SHIPPED {f['shipped']:g} DIFFERS"
            print(f"{f['name']}: {f['fitted']:.6g} {f['unit']} ({state}); target {f['target']}")
            _print_residuals(f["residuals"], 28, ".4f" if f["unit"] == "ohm" else ".2f")
        for c in chosen:
            print(f"{c['name']}: chosen by trials, grasplab experiment run {c['experiment']}")
        for check in checks:  # calibrated by nothing: a paper figure the model is held to
            verdict = "agrees" if check["agrees"] else "DIFFERS"
            what = f"{check['sim']:.3g} {check['unit']} ({verdict}); {check['target']}"
            print(f"check {check['name']}: {what}")
            _print_residuals(check["residuals"], 28, ".3f")
    return 0 if all(f["same"] for f in fits) else 1


def _print_residuals(rows: list[dict[str, Any]], width: int, fmt: str) -> None:
    for r in rows:
        print(
            f"  {r['what']:{width}s} sim {r['sim']:{fmt}}  paper {r['paper']:{fmt}}  "
            f"residual {r['residual']:+{fmt}}"
        )
