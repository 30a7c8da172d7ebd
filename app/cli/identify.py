"""grasplab identify: seed 001's plant identification (sec. II-B, eq. 5) and the finger force
PID computed over all its models (app.batch.identify)."""

from __future__ import annotations

import argparse
import functools
import json
import math
from pathlib import Path
from typing import Any

from grasplab.app.cli.common import fail, ranged

EXPERIMENT = "seed001-identify"
PRESET = "seed001-identified"  # where the lab ships the identified gains
GAINS = ("kfp_m_per_n", "kfi_m_per_ns")


def add_commands(sub: Any) -> None:
    p = sub.add_parser(
        "identify",
        help="seed 001's force plant identification and its robust PID gains",
        description="Run experiment seed001-identify (steps of the index slider while its "
        "fingertip presses the fixed cup, its wall from rigid to soft: 32 conditions), fit "
        "eq. 5 K / (tau_p s + 1) with a dead time to each, print the models and their spread, "
        "and compute one PI over all of them (SIMC on every model, the least gains; the "
        "margins on every model by python-control). Exit code 1 if the gains the lab ships "
        f"(preset {PRESET}) are not these, rounded to two significant digits.",
    )
    p.set_defaults(run=run_identify)
    p.add_argument(
        "--out",
        default=None,
        help=f"the experiment's folder (default grasplab-results/{EXPERIMENT})",
    )
    p.add_argument("--workers", type=ranged(1, 64, integer=True), default=2)
    p.add_argument("--resume", action="store_true", help="reuse the folder's finished trials")
    p.add_argument(
        "--tactile-rate",
        type=ranged(0.0, 2000.0),
        default=None,
        help="Hz of the law's tactile sampling, whose hold adds half a sample of delay "
        "(default: the seed001 preset's, 50; 0: every tick)",
    )
    p.add_argument("--json", action="store_true", help="one JSON object")


def identified(out: Path, workers: int, resume: bool) -> list[dict[str, Any]]:
    """Run the experiment into out; one model per condition (its seeds' mean fit), with the
    conditions' labels and the seeds' spread."""
    from grasplab.app.experiments import runner
    from grasplab.app.experiments.spec import load

    exp = load(EXPERIMENT)
    runner.run(exp, out, workers=workers, resume=resume)
    cells = runner.read_trials_csv(out / "trials.csv")
    models = []
    for (row, col), trials in sorted(cells.items()):
        mean = functools.partial(_mean, trials)
        gains = [t["plant_gain_n_per_m"] for t in trials]
        models.append(
            {
                "condition": f"{exp.rows[row].label}, {exp.columns[col].label}",
                "gain_n_per_m": mean("plant_gain_n_per_m"),
                "tau_s": mean("plant_tau_s"),
                "delay_s": mean("plant_delay_s"),
                "rmse_n": mean("plant_fit_rmse_n"),
                "gain_spread_n_per_m": max(gains) - min(gains),
                "trials": len(trials),
            }
        )
    return models


def _mean(trials: list[dict[str, float]], name: str) -> float:
    """The mean of a value over a cell's trials that produced it (NaN if none did)."""
    xs = [t[name] for t in trials if math.isfinite(t.get(name, math.nan))]
    return sum(xs) / len(xs) if xs else math.nan


def _number(v: object) -> float:
    """A preset's numeric parameter."""
    if not isinstance(v, int | float):
        raise TypeError(f"not a number: {v!r}")
    return float(v)


def run_identify(args: argparse.Namespace) -> int:
    from grasplab.app.batch.identify import (
        FirstOrder,
        hold_delay_s,
        robust_pi,
        significant,
    )
    from grasplab.controllers.presets import get_preset
    from grasplab.core.params import ParamError

    rate = args.tactile_rate
    if rate is None:
        rate = _number(get_preset("seed001").params["tactile_rate_hz"])
    out = Path(args.out) if args.out else Path("grasplab-results") / EXPERIMENT
    try:
        models = identified(out, args.workers, args.resume)
    except ParamError as e:
        return fail(str(e))
    bad = [m["condition"] for m in models if not math.isfinite(m["gain_n_per_m"])]
    if bad:
        return fail(f"identify: no fit for {len(bad)} conditions: {'; '.join(bad)}")
    fits = [FirstOrder(m["gain_n_per_m"], m["tau_s"], m["delay_s"], m["rmse_n"]) for m in models]
    try:
        pi = robust_pi(fits, hold_delay_s(rate))
    except ValueError as e:
        return fail(str(e))
    shipped = get_preset(PRESET).params
    fitted = {GAINS[0]: significant(pi.kp), GAINS[1]: significant(pi.ki)}
    same = all(math.isclose(_number(shipped[k]), v, rel_tol=1e-9) for k, v in fitted.items())
    report = {
        "experiment": EXPERIMENT,
        "models": [
            {**m, "gain_margin": g, "phase_margin_deg": p}
            for m, g, p in zip(models, pi.gain_margins, pi.phase_margins_deg, strict=True)
        ],
        "tactile_rate_hz": rate,
        "hold_s": pi.hold_s,
        "kp_m_per_n": pi.kp,
        "ki_m_per_ns": pi.ki,
        "fitted": fitted,
        "shipped": {k: shipped[k] for k in GAINS},
        "preset": PRESET,
        "same": same,
    }
    if args.json:
        print(json.dumps(report))
    else:
        print(format_report(report))
    return 0 if same else 1


def format_report(r: dict[str, Any]) -> str:
    lines = [f"{'condition':<52} {'K N/mm':>7} {'tau ms':>7} {'dead ms':>7} {'GM':>6} {'PM':>6}"]
    for m in r["models"]:
        lines.append(
            f"{m['condition']:<52} {m['gain_n_per_m'] / 1000:7.3f} {m['tau_s'] * 1000:7.1f} "
            f"{m['delay_s'] * 1000:7.1f} {m['gain_margin']:6.2f} {m['phase_margin_deg']:6.1f}"
        )
    ks = [m["gain_n_per_m"] / 1000 for m in r["models"]]
    taus = [m["tau_s"] * 1000 for m in r["models"]]
    lines += [
        f"K {min(ks):.3f}-{max(ks):.3f} N/mm, tau_p {min(taus):.1f}-{max(taus):.1f} ms over "
        f"{len(ks)} models; the hold of {r['tactile_rate_hz']:g} Hz sampling adds "
        f"{r['hold_s'] * 1000:.1f} ms",
        f"robust PI: k_p {r['kp_m_per_n']:.4g} m/N, k_i {r['ki_m_per_ns']:.4g} m/(N s); least "
        f"gain margin {min(m['gain_margin'] for m in r['models']):.2f}, least phase margin "
        f"{min(m['phase_margin_deg'] for m in r['models']):.1f} deg",
        f"preset {r['preset']}: "
        + ", ".join(f"{k} {v:g}" for k, v in r["shipped"].items())
        + (
            "  (the fit's)"
            if r["same"]
            else "  (NOT the fit's: "
            + ", ".join(f"{k} {v:g}" for k, v in r["fitted"].items())
            + ")"
        ),
    ]
    return "\n".join(lines)
