"""Subcommands for single runs: `trial` (one perturbation trial headless), `replay` (a live
session re-run headless) and `presets` (the named law configurations)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from grasplab.app.batch.trialspec import TRIAL_RANGES
from grasplab.app.cli.common import fail, ranged, vector3
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.cpg import CPG_PRESETS
from grasplab.core.params import ParamError
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.perturb import DIRECTIONS
from grasplab.sim.scene import STARTS
from grasplab.sim.variability import LEVELS, START_GRASPS


def _trial_type(field: str) -> Any:
    """The option type of a trial field, from the trial's one range declaration."""
    lo, hi, unit, integer = TRIAL_RANGES[field]
    return ranged(lo, hi, unit, integer)


def add_commands(sub: Any) -> None:
    t = sub.add_parser("trial", help="run one perturbation trial headless")
    t.set_defaults(run=run_trial_command)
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
    t.add_argument("--speed", type=_trial_type("speed_mps"), default=0.04, help="probe, m/s")
    t.add_argument("--distance", type=_trial_type("distance_m"), default=0.01, help="stroke, m")
    t.add_argument("--pushes", type=_trial_type("pushes"), default=1)
    t.add_argument("--direction", default="down", choices=list(DIRECTIONS))
    t.add_argument("--seed", type=_trial_type("seed"), default=0)
    t.add_argument("--duration", type=_trial_type("duration_s"), default=None, help="length, s")
    t.add_argument("--onset", type=_trial_type("push_onset_s"), default=2.0, help="first push, s")
    t.add_argument(
        "--force-ref",
        type=vector3("N", "thumb,index,middle"),
        default=None,
        help="thumb,index,middle N",
    )
    t.add_argument("--shake", action="store_true", help="add the seed 001 wrist shake")
    t.add_argument(
        "--variability",
        default="default",
        choices=list(LEVELS),
        help="seeded trial-to-trial variation from its physical sources (README)",
    )
    t.add_argument("--no-variability", action="store_true", help="the same as --variability none")
    t.add_argument(
        "--start",
        default="weld",
        choices=list(STARTS),
        help="weld: the scene holds the object until the grasp forms; support: it rests on a "
        "support that drops away, so a grasp can fail to form",
    )
    t.add_argument(
        "--start-grasp",
        default="planned",
        choices=list(START_GRASPS),
        help="planned: the planner's grasp; random: the seed's random start grasp (seed 001: "
        "the thumb A/A turned, the object shifted along the fingers and across the pads, the "
        "same for every law; magnitudes start.* in grasplab assumptions)",
    )
    t.add_argument(
        "--offset",
        type=vector3("m"),
        default=(0.0, 0.0, 0.0),
        metavar="X,Y,Z",
        help="where the object sits from where the planner expects it, m (world axes)",
    )
    t.add_argument("--pose-model", default=None, help="hierarchical: a learn-poses model file")
    refs = t.add_mutually_exclusive_group()
    refs.add_argument(
        "--cpg",
        metavar="FILE|PRESET",
        help="x_ds from seed 000's CPG: a `grasplab learn cpg` file or a Table 5 preset "
        f"({', '.join(CPG_PRESETS)})",
    )
    refs.add_argument(
        "--references-from",
        choices=list(OBJECTS),
        help="x_ds: the planned slider positions of another object (seed 000 Table 3)",
    )
    t.add_argument("--json", action="store_true", help="one JSON object on stdout")
    t.add_argument("--csv", metavar="FILE", help="write the full time series")

    rp = sub.add_parser("replay", help="re-run a live session (GET /api/session) headless")
    rp.set_defaults(run=run_replay)
    rp.add_argument("file", help="a session file")
    rp.add_argument("--json", action="store_true", help="a summary as one JSON object")
    rp.add_argument("--csv", metavar="FILE", help="write every tick's row")

    pr = sub.add_parser("presets", help="list the named law configurations")
    pr.set_defaults(run=run_presets)
    pr.add_argument("--json", action="store_true")


def run_trial_command(args: argparse.Namespace) -> int:
    from grasplab.app.batch.trial import run_trial, write_csv
    from grasplab.app.batch.trialspec import TrialSpec, parse_params

    try:
        law = TrialSpec(controller=args.controller, preset=args.preset).law
        law_params, slip_params = parse_params(law, args.param)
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
            start_grasp=args.start_grasp,
            offset_m=args.offset,
            controller_params=law_params,
            slip_params=slip_params,
            pose_model=args.pose_model,
            cpg=args.cpg,
            references_from=args.references_from,
        )
        result = run_trial(spec, record=args.csv is not None)
    except ParamError as e:
        return fail(str(e))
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


def run_replay(args: argparse.Namespace) -> int:
    from grasplab.app.live.session import Session, replay
    from grasplab.app.live.telemetry import to_csv
    from grasplab.app.rig import SERIES_COLUMNS

    try:
        with open(args.file) as fh:
            session = Session.from_dict(json.load(fh))
    except (OSError, ValueError) as e:  # ParamError is a ValueError, and so is bad JSON
        return fail(f"{args.file}: {e}")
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


def run_presets(args: argparse.Namespace) -> int:
    from grasplab.controllers.presets import PRESETS

    if args.json:
        print(json.dumps([p.to_dict() for p in PRESETS.values()]))
        return 0
    width = max(len(n) for n in PRESETS)
    for p in PRESETS.values():
        print(f"{p.name:{width}s}  {p.law:12s}  {p.source}")
        print(f"{'':{width}s}  {'':12s}  {p.description}")
    return 0
