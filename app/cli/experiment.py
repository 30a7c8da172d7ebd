"""Subcommands for the papers' experiments: `experiment` (seed 000 Tables 6-7, seed 001's
grip-strength tracking) and `learn-poses` (seed 001's stable-pose model)."""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

from grasplab.app.cli.common import fail, ranged
from grasplab.controllers.presets import PRESETS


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
        choices=["table6", "grip"],
        help="table6: seed 000's slip experiment; grip: seed 001's grip-strength tracking "
        "(hierarchical against the threshold baseline, sec. III-B)",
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


def run_learn_poses(args: argparse.Namespace) -> int:
    from grasplab.app.batch.pose_learning import train

    try:
        summary = train(args.out, seeds=tuple(range(args.seeds)), workers=args.workers)
    except ValueError as e:
        return fail(str(e))
    print(json.dumps(summary, default=str))
    return 0
