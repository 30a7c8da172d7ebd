"""`grasplab compare`: one trial in two configurations from the same seeded start (A/B,
app.batch.compare), over one or more seeds, with both runs' slip metrics side by side and,
over several seeds, whether each difference is real (paired tests)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.cli.common import fail, spec_options
from grasplab.app.cli.trial import TRIAL_FLAGS
from grasplab.controllers import CONTROLLERS
from grasplab.core.params import ParamError


def add_commands(sub: Any) -> None:
    c = sub.add_parser(
        "compare",
        help="A/B: one trial in two configurations from the same seeded start",
        description="The trial (A, in its configuration: --controller, --preset, --param) run "
        "again in B's (--b-controller, --b-preset, --b-param, --b-slip/--b-no-slip), from the "
        "same seeded start, for --seeds seeds; the trial's options are generated from its "
        "declarations, as for `grasplab trial`.",
    )
    c.set_defaults(run=run_compare)
    for side in ("", "b-"):
        who = "B's" if side else "A's"
        c.add_argument(
            f"--{side}controller", default=None, choices=list(CONTROLLERS), help=f"{who} law"
        )
        c.add_argument(f"--{side}preset", default=None, help=f"{who} named configuration")
        c.add_argument(
            f"--{side}param",
            action="append",
            default=[],
            metavar="NAME=VALUE",
            help=f"one of {who} parameters, or slip.NAME (repeatable)",
        )
    c.add_argument(
        "--b-slip",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="B's slip prevention (default: on)",
    )
    c.add_argument("--seeds", type=int, default=1, help="seeds from --seed on (default 1)")
    c.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    c.add_argument("--report", metavar="FILE", help="write the first seed's report page")
    c.add_argument("--json", action="store_true", help="one JSON object on stdout")
    c.set_defaults(declared=spec_options(c, TrialSpec, flags=TRIAL_FLAGS))


def _config(law: str | None, preset: str | None, items: list[str]) -> dict[str, Any]:
    from grasplab.app.batch.paramitems import parse_params

    name = TrialSpec(controller=law, preset=preset).law
    law_params, slip_params = parse_params(name, items)
    return {
        "controller": law,
        "preset": preset,
        "controller_params": law_params,
        "slip_params": slip_params,
    }


def run_compare(args: argparse.Namespace) -> int:
    import dataclasses
    from concurrent.futures import ProcessPoolExecutor

    from grasplab.app.batch.compare import comparison, paired, run_comparison

    if not 1 <= args.seeds <= 100 or not 1 <= args.workers <= 64:
        return fail("compare: --seeds in [1, 100] and --workers in [1, 64]")
    try:
        declared = {name: getattr(args, name) for name in args.declared}
        trial = TrialSpec(**declared, **_config(args.controller, args.preset, args.param))
        b = {**_config(args.b_controller, args.b_preset, args.b_param), "slip": args.b_slip}
        runs = [
            comparison(dataclasses.replace(trial, seed=trial.seed + k), b)
            for k in range(args.seeds)
        ]
    except ParamError as e:
        return fail(str(e))
    with ProcessPoolExecutor(min(args.workers, 2 * args.seeds)) as pool:
        results = [run_comparison(r, pool) for r in runs]
    if args.report:
        from grasplab.app.experiments.comparison_report import render

        with open(args.report, "w") as fh:
            fh.write(render(results[0], f"A/B: {' against '.join(results[0]['labels'])}"))
    summary = paired(results)
    if args.json:
        print(json.dumps({"labels": results[0]["labels"], "runs": results, "paired": summary}))
        return 0
    la, lb = results[0]["labels"]
    print(f"A: {la}    B: {lb}    {trial.object} ({trial.grasp}), {trial.pushes} push(es)")
    for k, r in zip(range(args.seeds), results, strict=True):
        a, b = r["a"]["metrics"], r["b"]["metrics"]
        sa, sb = a["slip_distance_m"] * 1e3, b["slip_distance_m"] * 1e3
        print(
            f"seed {trial.seed + k:3d}  A {a['outcome']:8s} slip {sa:7.2f} mm"
            f"   B {b['outcome']:8s} slip {sb:7.2f} mm"
        )
    if args.seeds > 1:
        for name, v in summary["values"].items():
            p = "-" if v["p_wilcoxon"] is None else f"{v['p_wilcoxon']:.3g}"
            print(
                f"{name:20s} A {v['a_mean']:.4g} (SD {v['a_sd']:.2g})  B {v['b_mean']:.4g} "
                f"(SD {v['b_sd']:.2g})  B - A {v['difference_mean']:+.3g}  Wilcoxon p {p}"
            )
        f = summary["failed"]
        p = "-" if f["p_mcnemar"] is None else f"{f['p_mcnemar']:.3g}"
        print(
            f"failed               A {f['a']} of {args.seeds}  B {f['b']} of {args.seeds}  "
            f"(only A {f['only_a']}, only B {f['only_b']})  McNemar exact p {p}"
        )
    return 0
