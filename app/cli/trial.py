"""Subcommands for single runs: `trial` (one perturbation trial headless), `replay` (a live
session re-run headless) and `presets` (the named law configurations)."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.cli.common import fail, spec_options
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.cpg import CPG_PRESETS
from grasplab.core.params import ParamError
from grasplab.sim.objects import OBJECTS

# Shorter spellings of some generated options (the names the README has always shown).
TRIAL_FLAGS: dict[str, tuple[str, ...]] = {
    "speed_mps": ("--speed",),
    "distance_m": ("--distance",),
    "push_onset_s": ("--onset",),
    "duration_s": ("--duration",),
    "force_ref_n": ("--force-ref",),
    "offset_m": ("--offset",),
}


def add_commands(sub: Any) -> None:
    t = sub.add_parser(
        "trial",
        help="run one perturbation trial headless",
        description="One perturbation trial headless. Every option from --object on is "
        "generated from the trial's declarations (app.batch.trialspec.TrialSpec), the same "
        "that POST /api/trials validates against.",
    )
    t.set_defaults(run=run_trial_command)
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
    t.add_argument("--no-variability", action="store_true", help="the same as --variability none")
    t.add_argument("--json", action="store_true", help="one JSON object on stdout")
    t.add_argument("--csv", metavar="FILE", help="write the full time series")
    t.add_argument("--record", metavar="FILE.mcap", help="write the trial as MCAP (Foxglove)")
    t.set_defaults(declared=spec_options(t, TrialSpec, flags=TRIAL_FLAGS))

    rp = sub.add_parser("replay", help="re-run a live session (GET /api/session) headless")
    rp.set_defaults(run=run_replay)
    rp.add_argument("file", help="a session file, or a recording (.mcap) that carries one")
    rp.add_argument("--json", action="store_true", help="a summary as one JSON object")
    rp.add_argument("--csv", metavar="FILE", help="write every tick's row")
    rp.add_argument("--record", metavar="FILE.mcap", help="write the replay as MCAP (Foxglove)")

    pr = sub.add_parser("presets", help="list the named law configurations")
    pr.set_defaults(run=run_presets)
    pr.add_argument("--json", action="store_true")


def run_trial_command(args: argparse.Namespace) -> int:
    from grasplab.app.batch.paramitems import parse_params
    from grasplab.app.batch.trial import run_trial, write_csv
    from grasplab.app.batch.trialspec import TrialSpec

    try:
        law = TrialSpec(controller=args.controller, preset=args.preset).law
        law_params, slip_params = parse_params(law, args.param)
        declared = {name: getattr(args, name) for name in args.declared}
        if args.no_variability:
            declared["variability"] = "none"
        spec = TrialSpec(
            **declared,
            controller=args.controller,
            preset=args.preset,
            controller_params=law_params,
            slip_params=slip_params,
            pose_model=args.pose_model,
            cpg=args.cpg,
            references_from=args.references_from,
        )
        result = run_trial(spec, record=args.csv is not None or args.record is not None)
    except ParamError as e:
        return fail(str(e))
    if args.csv and result.series is not None:
        write_csv(result, args.csv)
    if args.record:
        from grasplab.app.export import mcap, recordings

        written = mcap.write(args.record, recordings.from_trial(result))
        print(f"recorded {written['path']}: {written['bytes']} bytes", file=sys.stderr)
    d = result.to_dict()
    if args.json:
        print(json.dumps(d))
    else:
        for k, v in d.items():
            if k != "spec":
                print(f"{k:24s} {v}")
    return 0


def run_replay(args: argparse.Namespace) -> int:
    from grasplab.app.export import mcap, recordings
    from grasplab.app.live.session import Session, replay
    from grasplab.app.live.telemetry import to_csv
    from grasplab.app.rig import SERIES_COLUMNS

    recorded = None  # a recording's metadata: its stretch of ticks and their hash
    try:
        if args.file.endswith(".mcap"):
            recorded = mcap.read(args.file)
            if recorded.trial is not None:
                return _rerun_trial(recorded, args.json)
            assert recorded.session is not None
            session = Session.from_dict(recorded.session)
        else:
            with open(args.file) as fh:
                session = Session.from_dict(json.load(fh))
    except (OSError, ValueError) as e:  # ParamError is a ValueError, and so is bad JSON
        return fail(f"{args.file}: {e}")
    result = replay(session)
    if args.csv:
        with open(args.csv, "w") as fh:
            fh.write(to_csv(SERIES_COLUMNS, result.rows))
    if args.record:
        written = mcap.write(args.record, recordings.from_replay(result, session))
        print(f"recorded {written['path']}: {written['bytes']} bytes", file=sys.stderr)
    lab = result.lab
    summary: dict[str, object] = {
        "ticks": session.ticks,
        "commands": len(session.commands),
        "time_s": lab.rig.world.time_s,
        "episode": lab.episode,
        "controller": lab.controller_name,
        "outcome": lab.rig.recorder.m.outcome,
        "failure_reason": lab.rig.recorder.m.failure_reason,
        "errors": result.errors,
    }
    if recorded is not None:
        first, n = int(recorded.meta["first_tick"]), int(recorded.meta["ticks"])
        again = mcap.trajectory_hash(result.rows[first : first + n])
        summary["trajectory_sha256"] = again
        summary["hash_matches"] = again == recorded.meta["trajectory_sha256"]
    if args.json:
        print(json.dumps(summary))
    else:
        for k, v in summary.items():
            print(f"{k:16s} {v}")
    return 1 if result.errors or summary.get("hash_matches") is False else 0


def _rerun_trial(recorded: Any, as_json: bool) -> int:
    """A recorded trial run again from its spec; whether its trajectory's hash matches."""
    import numpy as np

    from grasplab.app.batch.trial import run_trial
    from grasplab.app.export import mcap, recordings
    from grasplab.app.rig import SERIES_COLUMNS

    result = run_trial(recordings.trial_spec(recorded.trial), record=True)
    assert result.series is not None
    again = mcap.trajectory_hash(np.column_stack([result.series[c] for c in SERIES_COLUMNS]))
    summary = {
        "trial": True,
        "ticks": len(result.series["time_s"]),
        "outcome": result.metrics.outcome,
        "trajectory_sha256": again,
        "hash_matches": again == recorded.meta["trajectory_sha256"],
    }
    if as_json:
        print(json.dumps(summary))
    else:
        for k, v in summary.items():
            print(f"{k:18s} {v}")
    return 0 if summary["hash_matches"] else 1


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
