"""The grasplab command line: headless trials and the step-cost benchmark."""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections.abc import Sequence

import mujoco
import numpy as np

from grasplab.controllers import CONTROLLERS
from grasplab.controllers.spec import ParamError
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.perturb import DIRECTIONS
from grasplab.sim.scene import STARTS
from grasplab.sim.variability import LEVELS

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad input as one line and exit code 2, without usage noise."""

    def error(self, message: str) -> None:  # type: ignore[override]
        print(f"grasplab: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _force_refs(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    if len(parts) != 3:
        raise argparse.ArgumentTypeError("expected three numbers: thumb,index,middle (N)")
    try:
        a, b, c = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not three numbers") from None
    return (a, b, c)


def _offset(text: str) -> tuple[float, float, float]:
    parts = text.split(",")
    try:
        if len(parts) != 3:
            raise ValueError
        x, y, z = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not three numbers x,y,z (m)") from None
    return (x, y, z)


def _targets(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not numbers like 3,6 (N)") from None
    if not values or any(not 0.3 <= v <= 20.0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: each target in [0.3, 20] N")
    return values


def _build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="grasplab", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    t = sub.add_parser("trial", help="run one perturbation trial headless")
    t.add_argument("--object", default="cup", choices=list(OBJECTS))
    t.add_argument("--grasp", default="tri", choices=list(GRASPS))
    t.add_argument(
        "--controller", default=None, choices=list(CONTROLLERS), help="default: the preset's law"
    )
    t.add_argument("--preset", default=None, help="a named configuration (grasplab presets)")
    t.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set one parameter of the law, or of slip prevention as slip.NAME (repeatable; "
        "after the preset)",
    )
    t.add_argument("--slip", default="on", choices=["on", "off"])
    t.add_argument("--speed", type=float, default=0.04, help="probe speed, m/s")
    t.add_argument("--distance", type=float, default=0.01, help="probe stroke, m")
    t.add_argument("--pushes", type=int, default=1)
    t.add_argument("--direction", default="down", choices=list(DIRECTIONS))
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--duration", type=float, default=None, help="trial length, s")
    t.add_argument("--onset", type=float, default=2.0, help="first push, s")
    t.add_argument("--force-ref", type=_force_refs, default=None, help="thumb,index,middle N")
    t.add_argument("--shake", action="store_true", help="add the seed 001 wrist shake")
    t.add_argument(
        "--variability",
        default="default",
        choices=list(LEVELS),
        help="seeded trial-to-trial variation from its physical sources (README)",
    )
    t.add_argument(
        "--no-variability",
        action="store_true",
        help="the same as --variability none",
    )
    t.add_argument(
        "--start",
        default="weld",
        choices=list(STARTS),
        help="weld: the scene holds the object until the grasp forms; support: it rests on a "
        "support that drops away, so a grasp can fail to form",
    )
    t.add_argument(
        "--offset",
        type=_offset,
        default=(0.0, 0.0, 0.0),
        metavar="X,Y,Z",
        help="where the object sits from where the planner expects it, m (world axes)",
    )
    t.add_argument("--pose-model", default=None, help="hierarchical: a learn-poses model file")
    t.add_argument("--json", action="store_true", help="one JSON object on stdout")
    t.add_argument("--csv", metavar="FILE", help="write the full time series")
    rp = sub.add_parser("replay", help="re-run a live session (GET /api/session) headless")
    rp.add_argument("file", help="a session file")
    rp.add_argument("--json", action="store_true", help="a summary as one JSON object")
    rp.add_argument("--csv", metavar="FILE", help="write every tick's row")
    pr = sub.add_parser("presets", help="list the named law configurations")
    pr.add_argument("--json", action="store_true")
    e = sub.add_parser("experiment", help="run a paper's experiment over seeded trials")
    e.add_argument(
        "name",
        choices=["table6", "grip"],
        help="table6: seed 000's slip experiment; grip: seed 001's grip-strength tracking "
        "(hierarchical against the threshold baseline, sec. III-B)",
    )
    e.add_argument("--seeds", type=int, default=6, help="table6: repetitions (paper: 6)")
    e.add_argument(
        "--preset", default="seed000", help="table6: the law's configuration (grasplab presets)"
    )
    e.add_argument("--poses", type=int, default=5, help="grip: start poses per cell")
    e.add_argument("--targets", type=_targets, default=(3.0, 6.0), help="grip: g* in N, a,b")
    e.add_argument("--workers", type=int, default=2, help="worker processes")
    e.add_argument("--json", action="store_true")
    lp = sub.add_parser(
        "learn-poses", help="seed 001's stable-pose GMM from sim grasps that survive a shake"
    )
    lp.add_argument("--out", default="poses.npz", help="where to save the model (.npz/.json)")
    lp.add_argument("--seeds", type=int, default=2, help="seeded demonstrations per setting")
    lp.add_argument("--workers", type=int, default=2)
    s = sub.add_parser("serve", help="the live lab: engine, viser dashboard and HTTP API")
    s.add_argument("--host", default="127.0.0.1", help="interface for both servers (loopback)")
    s.add_argument("--port", type=int, default=8000, help="HTTP API and dashboard page")
    s.add_argument("--viser-port", type=int, default=8080, help="viser 3D viewer")
    s.add_argument("--token", default=None, help="needed to change state (or GRASPLAB_TOKEN)")
    s.add_argument("--workers", type=int, default=1, help="processes for posted trials")
    s.add_argument("--pose-model", default=None, help="hierarchical: a learn-poses model file")
    b = sub.add_parser("bench", help="microseconds per step: bare mj_step against the full loop")
    b.add_argument("--steps", type=int, default=4000)
    b.add_argument(
        "--live",
        action="store_true",
        help="the live lab under load: 2 viewer clients, 50 API requests/s, on loopback",
    )
    b.add_argument("--duration", type=float, default=10.0, help="--live: measured seconds")
    b.add_argument("--json", action="store_true")
    return p


def _trial(args: argparse.Namespace) -> int:
    from grasplab.app.batch.trial import TrialSpec, parse_params, run_trial, write_csv

    try:
        law = TrialSpec(controller=args.controller, preset=args.preset).law
        law_params, slip_params = parse_params(law, args.param)
    except ParamError as e:
        print(f"grasplab: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    spec = TrialSpec(
        object=args.object,
        grasp=args.grasp,
        controller=args.controller,
        preset=args.preset,
        slip=args.slip == "on",
        speed_mps=args.speed,
        distance_m=args.distance,
        pushes=args.pushes,
        seed=args.seed,
        direction=args.direction,
        duration_s=args.duration,
        push_onset_s=args.onset,
        force_ref_n=args.force_ref,
        shake=args.shake,
        variability="none" if args.no_variability else args.variability,
        start=args.start,
        offset_m=args.offset,
        controller_params=law_params,
        slip_params=slip_params,
        pose_model=args.pose_model,
    )
    try:
        result = run_trial(spec, record=args.csv is not None)
    except ParamError as e:
        print(f"grasplab: error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.csv and result.series is not None:
        write_csv(result, args.csv)
    d = result.to_dict()
    if args.json:
        print(json.dumps(d))
    else:
        for k, v in d.items():
            if k != "spec":
                print(f"{k:24s} {v}")
    return 0


def _replay(args: argparse.Namespace) -> int:
    from grasplab.app.live.session import Session, replay
    from grasplab.app.live.telemetry import to_csv
    from grasplab.app.rig import SERIES_COLUMNS

    try:
        with open(args.file) as fh:
            session = Session.from_dict(json.load(fh))
    except (OSError, ValueError) as e:  # ParamError is a ValueError, and so is bad JSON
        print(f"grasplab: error: {args.file}: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    result = replay(session)
    if args.csv:
        with open(args.csv, "w") as fh:
            fh.write(to_csv(SERIES_COLUMNS, result.rows))
    lab = result.lab
    summary = {
        "ticks": session.ticks,
        "commands": len(session.commands),
        "time_s": lab.rig.world.time_s,
        "episode": lab.episode,
        "controller": lab.controller_name,
        "outcome": lab.rig.recorder.m.outcome,
        "failure_reason": lab.rig.recorder.m.failure_reason,
        "errors": result.errors,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        for k, v in summary.items():
            print(f"{k:16s} {v}")
    return 1 if result.errors else 0


def _presets(args: argparse.Namespace) -> int:
    from grasplab.controllers.presets import PRESETS

    if args.json:
        print(json.dumps([p.to_dict() for p in PRESETS.values()]))
        return 0
    width = max(len(n) for n in PRESETS)
    for p in PRESETS.values():
        print(f"{p.name:{width}s}  {p.law:12s}  {p.source}")
        print(f"{'':{width}s}  {'':12s}  {p.description}")
    return 0


def _experiment(args: argparse.Namespace) -> int:
    from grasplab.app.experiments.table6 import format_table6, table6

    if args.name == "grip":
        return _grip_experiment(args)
    if not 1 <= args.seeds <= 100:
        print(
            f"grasplab: error: seeds: {args.seeds} is out of range; allowed [1, 100]",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    if not 1 <= args.workers <= 64:
        print(
            f"grasplab: error: workers: {args.workers} is out of range; allowed [1, 64]",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    from grasplab.controllers.presets import PRESETS

    if args.preset not in PRESETS:
        allowed = ", ".join(PRESETS)
        print(
            f"grasplab: error: preset: unknown {args.preset!r}; allowed: {allowed}", file=sys.stderr
        )
        return EXIT_BAD_INPUT
    cells = table6(args.seeds, args.workers, args.preset)
    if args.json:
        print(json.dumps({"preset": args.preset, "cells": [c.to_dict() for c in cells]}))
    else:
        print(f"seed 000 Tables 6 and 7, preset {args.preset}, {args.seeds} seeds per cell")
        print(format_table6(cells))
    return 0


def _grip_experiment(args: argparse.Namespace) -> int:
    from grasplab.app.experiments.grip import format_grip, grip_experiment

    for name, v, lo, hi in (("poses", args.poses, 1, 50), ("workers", args.workers, 1, 64)):
        if not lo <= v <= hi:
            print(
                f"grasplab: error: {name}: {v} is out of range; allowed [{lo}, {hi}]",
                file=sys.stderr,
            )
            return EXIT_BAD_INPUT
    rows = grip_experiment(args.targets, args.poses, args.workers)
    if args.json:
        print(json.dumps([dataclasses.asdict(r) for r in rows]))
    else:
        print(format_grip(rows))
    return 0


def _learn_poses(args: argparse.Namespace) -> int:
    from grasplab.app.batch.pose_learning import train

    if not 1 <= args.seeds <= 20:
        print(
            f"grasplab: error: seeds: {args.seeds} is out of range; allowed [1, 20]",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    summary = train(args.out, seeds=tuple(range(args.seeds)), workers=args.workers)
    print(json.dumps(summary, default=str))
    return 0


def bench(steps: int) -> dict[str, float]:
    """Time bare mj_step on the holding scene, then the full tick loop on the same scene."""
    from grasplab.app.rig import Rig
    from grasplab.controllers import make_controller
    from grasplab.sim.scene import SceneConfig
    from grasplab.sim.world import World

    rig = Rig(World(SceneConfig("cup", "tri")), make_controller("parallel"))
    while rig.world.time_s < 2.0:  # the grasp formed and handed over to the fingers
        rig.tick()
    state = np.zeros(mujoco.mj_stateSize(rig.world.model, mujoco.mjtState.mjSTATE_INTEGRATION))
    m, d = rig.world.model, rig.world.data
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    bare = (time.perf_counter() - t0) / steps
    # The same stretch again, through the whole loop.
    mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    t0 = time.perf_counter()
    for _ in range(steps):
        rig.tick()
    loop = (time.perf_counter() - t0) / steps
    return {
        "mj_step_us": bare * 1e6,
        "loop_us": loop * 1e6,
        "ratio": loop / bare,
        "rtf": rig.world.dt / loop,
    }


def main(argv: Sequence[str] | None = None) -> int:
    args = _build_parser().parse_args(argv)
    if args.command == "trial":
        return _trial(args)
    if args.command == "experiment":
        return _experiment(args)
    if args.command == "learn-poses":
        return _learn_poses(args)
    if args.command == "presets":
        return _presets(args)
    if args.command == "replay":
        return _replay(args)
    if args.command == "serve":
        from grasplab.app.web.server import serve

        for name, v, lo, hi in (
            ("port", args.port, 1, 65535),
            ("viser-port", args.viser_port, 1, 65535),
            ("workers", args.workers, 1, 16),
        ):
            if not lo <= v <= hi:
                bad = f"{name}: {v} is out of range; allowed [{lo}, {hi}]"
                print(f"grasplab: error: {bad}", file=sys.stderr)
                return EXIT_BAD_INPUT
        return serve(
            args.host, args.port, args.viser_port, args.token, args.workers, args.pose_model
        )
    if args.command == "bench" and args.live:
        from grasplab.app.batch.bench_live import bench_live

        if not 1.0 <= args.duration <= 120.0:
            print(
                f"grasplab: error: duration: {args.duration:g} is out of range; allowed [1, 120] s"
            )
            return EXIT_BAD_INPUT
        live = bench_live(args.duration)
        if args.json:
            print(json.dumps(live))
        else:
            for k, v in live.items():
                print(f"{k:22s} {v:.3f}" if isinstance(v, float) else f"{k:22s} {v}")
        return 0
    if args.command == "bench":
        r = bench(max(args.steps, 100))
        if args.json:
            print(json.dumps(r))
        else:
            print(f"mj_step   {r['mj_step_us']:8.1f} us")
            print(f"full loop {r['loop_us']:8.1f} us")
            print(f"ratio     {r['ratio']:8.2f}")
            print(f"real-time factor (one core) {r['rtf']:.1f}")
        return 0
    return EXIT_BAD_INPUT


if __name__ == "__main__":
    raise SystemExit(main())
