"""Subcommands for the papers' experiments: `experiment` (seed 000 Tables 6-7, seed 001's
grip-strength tracking) and `learn-poses` (seed 001's stable-pose model)."""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from grasplab.app.cli.common import fail, ranged
from grasplab.controllers.cpg import CPG_PRESETS
from grasplab.controllers.presets import PRESETS
from grasplab.sim.objects import GRASPS, OBJECTS


def _targets(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not numbers like 3,6 (N)") from None
    if not values or any(not 0.3 <= v <= 20.0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: each target in [0.3, 20] N")
    return values


def add_commands(sub: Any) -> None:
    e = sub.add_parser("experiment", help="run a paper's experiment over seeded trials")
    e.set_defaults(run=run_experiment)
    e.add_argument(
        "name",
        choices=["table6", "grip", "table2", "table3", "table4"],
        help="table6: seed 000's slip experiment; grip: seed 001's grip-strength tracking "
        "(hierarchical against the threshold baseline, sec. III-B); table2, table3, table4: "
        "seed 000's CPG learning (from zero against from the cup; PD with the cup's positions "
        "against the learned CPG; cost at the start and end of learning)",
    )
    e.add_argument(
        "--runs",
        default="grasplab-cpg-runs",
        help="table2-4: the folder of learning runs (made when missing, resumed when short)",
    )
    e.add_argument("--periods", type=ranged(1, 1000, integer=True), default=50, help="table2-4: M")
    e.add_argument("--rollouts", type=ranged(2, 64, integer=True), default=8, help="table2-4: K")
    e.add_argument(
        "--trials", type=ranged(1, 100, integer=True), default=10, help="table3: per cell"
    )
    e.add_argument(
        "--seeds", type=ranged(1, 100, integer=True), default=6, help="table6: repetitions"
    )
    e.add_argument(
        "--preset",
        default="seed000",
        choices=list(PRESETS),
        help="table6: the law's configuration (grasplab presets)",
    )
    e.add_argument(
        "--poses", type=ranged(1, 50, integer=True), default=5, help="grip: start poses per cell"
    )
    e.add_argument("--targets", type=_targets, default=(3.0, 6.0), help="grip: g* in N, a,b")
    e.add_argument(
        "--workers", type=ranged(1, 64, integer=True), default=2, help="worker processes"
    )
    e.add_argument("--json", action="store_true")

    lr = sub.add_parser("learn", help="learn a high-level policy in the sim")
    lsub = lr.add_subparsers(dest="what", required=True, parser_class=type(lr))
    lc = lsub.add_parser(
        "cpg", help="seed 000's CPG trajectories by PIBB (eqs. 1-6): K rollouts per period"
    )
    lc.set_defaults(run=run_learn_cpg)
    lc.add_argument("--object", required=True, choices=list(OBJECTS))
    lc.add_argument("--grasp", required=True, choices=list(GRASPS))
    lc.add_argument(
        "--init",
        default="zero",
        metavar="zero|FILE|PRESET",
        help="the initial mean: zero, a learned file, or a Table 5 preset "
        f"({', '.join(CPG_PRESETS)})",
    )
    lc.add_argument("--periods", type=ranged(1, 1000, integer=True), default=50, help="M")
    lc.add_argument("--rollouts", type=ranged(2, 64, integer=True), default=8, help="K")
    lc.add_argument("--seed", type=ranged(0, 2**32 - 1, integer=True), default=0)
    lc.add_argument("--workers", type=ranged(1, 64, integer=True), default=1)
    lc.add_argument("--out", required=True, help="the run's file (JSON), written each period")
    lc.add_argument("--resume", action="store_true", help="go on from --out's last period")
    lc.add_argument("--json", action="store_true", help="one JSON object on stdout")

    lp = sub.add_parser(
        "learn-poses", help="seed 001's stable-pose GMM from sim grasps that survive a shake"
    )
    lp.set_defaults(run=run_learn_poses)
    lp.add_argument("--out", default="poses.npz", help="where to save the model (.npz/.json)")
    lp.add_argument(
        "--seeds", type=ranged(1, 20, integer=True), default=2, help="demonstrations per setting"
    )
    lp.add_argument("--workers", type=ranged(1, 64, integer=True), default=2)


def run_experiment(args: argparse.Namespace) -> int:
    if args.name in ("table2", "table3", "table4"):
        return _cpg_table(args)
    if args.name == "grip":
        from grasplab.app.experiments.grip import format_grip, grip_experiment

        rows = grip_experiment(args.targets, args.poses, args.workers)
        if args.json:
            print(json.dumps([dataclasses.asdict(r) for r in rows]))
        else:
            print(format_grip(rows))
        return 0
    from grasplab.app.experiments.table6 import format_table6, table6

    cells = table6(args.seeds, args.workers, args.preset)
    if args.json:
        print(json.dumps({"preset": args.preset, "cells": [c.to_dict() for c in cells]}))
    else:
        print(f"seed 000 Tables 6 and 7, preset {args.preset}, {args.seeds} seeds per cell")
        print(format_table6(cells))
    return 0


def _cpg_table(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from grasplab.app.experiments import cpg_tables as t

    def note(msg: str) -> None:
        print(f"grasplab: {msg}", file=sys.stderr)

    runs = t.Runs(Path(args.runs), args.periods, args.rollouts, args.workers, progress=note)
    if args.name == "table2":
        rows2 = t.table2(runs)
        print(json.dumps({"rows": rows2}) if args.json else t.format_table2(rows2))
    elif args.name == "table3":
        d = t.table3(runs, args.trials)
        print(json.dumps(d) if args.json else t.format_table3(d))
    else:
        rows4 = t.table4(runs)
        print(json.dumps({"rows": rows4}) if args.json else t.format_table4(rows4))
    return 0


def run_learn_cpg(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tqdm import tqdm

    from grasplab.app.batch.learning import initial_mean, learn
    from grasplab.controllers.spec import ParamError

    try:
        initial_mean(args.init)
    except ParamError as e:
        return fail(f"--init: {e}")
    out = Path(args.out)
    if not out.parent.is_dir():
        return fail(f"--out: no folder {str(out.parent)!r}")
    done = 0
    if args.resume and out.exists():
        try:
            done = len(json.loads(out.read_text()).get("costs", []))
        except ValueError as e:
            return fail(f"--resume: {out}: {e}")
    bar = tqdm(total=args.periods, initial=min(done, args.periods), unit="period", leave=False)

    def on_period(period: int, cost: float) -> None:
        bar.set_postfix(cost=f"{cost:.2f}")
        bar.update(1)

    try:
        run = learn(
            args.object,
            args.grasp,
            init=args.init,
            periods=args.periods,
            rollouts=args.rollouts,
            seed=args.seed,
            workers=args.workers,
            out=out,
            resume=args.resume,
            on_period=on_period,
        )
    except ParamError as e:
        return fail(str(e))
    finally:
        bar.close()
    d = run.to_dict()
    if args.json:
        print(json.dumps(d))
    else:
        print(f"{args.object} {args.grasp}: cost {d['costs'][0]:.2f} -> {d['costs'][-1]:.2f}")
        if d["mean_cost"] is not None:
            print(f"the learned mean's cost {d['mean_cost']:.2f}")
        print(f"best rollout cost {d['best_cost']:.2f}; parameters in {out}")
    return 0


def run_learn_poses(args: argparse.Namespace) -> int:
    from grasplab.app.batch.pose_learning import train

    try:
        summary = train(args.out, seeds=tuple(range(args.seeds)), workers=args.workers)
    except ValueError as e:
        return fail(str(e))
    print(json.dumps(summary, default=str))
    return 0
