"""Subcommands for the papers' experiments: `experiment` (seed 000 Tables 6-7, seed 001's
grip-strength tracking) and `learn-poses` (seed 001's stable-pose model)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.cli.common import fail, ranged, spec_options
from grasplab.app.experiments import ALIASES, BACKENDS
from grasplab.controllers.cpg import CPG_PRESETS


def add_commands(sub: Any) -> None:
    e = sub.add_parser(
        "experiment", help="the papers' experiments: declared, cached, reported (list, run)"
    )
    esub = e.add_subparsers(dest="experiment", required=True, parser_class=type(e))
    ls = esub.add_parser("list", help="the shipped experiments: name, paper, what, trials")
    ls.set_defaults(run=run_list)
    ls.add_argument("--json", action="store_true")
    r = esub.add_parser("run", help="run one experiment (or all) into an output folder")
    r.set_defaults(run=run_experiment)
    r.add_argument("name", metavar="NAME|FILE|all", help="a shipped name, a TOML file, or all")
    _run_options(r)
    ag = esub.add_parser(
        "agreement",
        help="every cell with a paper value of a run folder: sim, paper, test, p, verdict",
    )
    ag.set_defaults(run=run_agreement)
    ag.add_argument("folder", metavar="DIR", help="a `run all` folder or one experiment's")
    ag.add_argument("--json", action="store_true", help='{"cells": [...], "agrees", "differs"}')
    for alias, target in ALIASES.items():
        a = esub.add_parser(alias, help=f"the same as: run {target} --resume")
        a.set_defaults(run=run_experiment, name=target, alias=alias)
        _run_options(a)

    asm = sub.add_parser(
        "assumptions",
        help="every value the lab uses where a paper is silent, with its source and users",
    )
    asm.set_defaults(run=run_assumptions)
    asm.add_argument("--json", action="store_true", help="a list of objects")
    asm.add_argument("--markdown", action="store_true", help="the README's table")

    lr = sub.add_parser("learn", help="learn a high-level policy in the sim")
    lsub = lr.add_subparsers(dest="what", required=True, parser_class=type(lr))
    lc = lsub.add_parser(
        "cpg", help="seed 000's CPG trajectories by PIBB (eqs. 1-6): K rollouts per period"
    )
    lc.set_defaults(run=run_learn_cpg)
    spec_options(lc, LearningSpec, ("object", "grasp"), required=("object", "grasp"))
    lc.add_argument(
        "--init",
        default="zero",
        metavar="zero|FILE|PRESET",
        help="the initial mean: zero, a learned file, or a Table 5 preset "
        f"({', '.join(CPG_PRESETS)})",
    )
    spec_options(lc, LearningSpec, ("periods", "rollouts", "seed", "variability"))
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
    lp.add_argument(
        "--start-grasp",
        choices=("planned", "random"),  # sim.variability.START_GRASPS, not imported for --help
        default="planned",
        help="each demonstration from the planned grasp, or from a random start grasp (seed "
        "001: 'each starting from a different hand pose')",
    )


def _run_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default=None, help="output folder (default grasplab-results/NAME)")
    p.add_argument("--workers", type=ranged(1, 64, integer=True), default=2)
    p.add_argument("--backend", choices=list(BACKENDS), default="local")
    p.add_argument(
        "--ray-address", default=None, help="join this Ray cluster (default: a local Ray)"
    )
    p.add_argument("--resume", action="store_true", help="reuse the folder's finished trials")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="change one setting of the experiment, e.g. trial.preset=lab-parallel, seeds=3, "
        "rows[0].trial.object=cylinder80 (repeatable)",
    )
    p.add_argument(
        "--scan",
        action="append",
        default=[],
        metavar="PATH=V1,V2,...",
        help="run the experiment once per value of a setting (paths as --set takes them, "
        "e.g. trial.safety_factor=1.3,2.0); the report shows each value beside the paper",
    )
    p.add_argument("--json", action="store_true", help="print results.json on stdout")


def run_list(args: argparse.Namespace) -> int:
    from grasplab.app.experiments.spec import catalogue, load
    from grasplab.core.params import ParamError

    rows: list[dict[str, Any]] = []
    for name in catalogue():
        try:
            exp = load(name)
        except ParamError as e:
            return fail(str(e))
        rows.append(
            {
                "name": name,
                "paper": exp.paper,
                "figure": exp.figure,
                "measures": exp.measures,
                "kind": exp.kind,
                "trials": exp.trial_count,
                "scan_trials": exp.scan_trial_count(),
                "learning_runs": len(exp.learn),
            }
        )
    if args.json:
        print(json.dumps(rows))
        return 0
    for r in rows:
        what = "learning runs" if r["kind"] == "learning" else "trials"
        if r["kind"] == "trials" and r["learning_runs"]:
            what = f"trials + {r['learning_runs']} learning"
        if r["scan_trials"]:
            what += f" + {r['scan_trials']} scanned"
        print(f"{r['name']:18s} {r['trials']:5d} {what:22s} {r['paper']}: {r['figure']}")
        print(f"{'':18s} {r['measures']}")
    return 0


def run_experiment(args: argparse.Namespace) -> int:
    import sys
    from pathlib import Path

    from tqdm import tqdm

    from grasplab.app.experiments import runner
    from grasplab.app.experiments.claims import parse_scan
    from grasplab.app.experiments.experiment import scanned
    from grasplab.app.experiments.report import write_index
    from grasplab.app.experiments.spec import catalogue, load_with
    from grasplab.core.params import ParamError

    names = list(catalogue()) if args.name == "all" else [args.name]
    try:
        exps = [load_with(n, args.set) for n in names]
        scans = tuple(parse_scan(x) for x in args.scan)
        for exp in exps:  # every value checked before anything runs
            for sc in scans:
                for v in sc.values:
                    scanned(exp, sc, v)
    except ParamError as e:
        return fail(str(e))
    base = Path(args.out) if args.out else Path("grasplab-results")
    if args.name != "all" and args.out is None:
        base = base / exps[0].name
    alias = getattr(args, "alias", None)
    resume = args.resume or alias is not None  # the old commands reused what they had
    learned = base / "learned" if args.name == "all" else None  # shared by all
    index = []
    all_results = {}
    for exp in exps:
        out = base / exp.name if args.name == "all" else base
        bar = tqdm(total=exp.trial_count, unit="trial", desc=exp.name, file=sys.stderr)

        def on_trial(p: runner.Progress, bar: Any = bar) -> None:
            bar.total = p.total
            bar.n = p.done
            bar.set_postfix(cached=p.cached, failed=p.failed, refresh=False)
            bar.refresh()

        try:
            results = runner.run(
                exp,
                out,
                workers=args.workers,
                backend=args.backend,
                address=args.ray_address,
                resume=resume,
                on_trial=on_trial,
                learned=learned,
                scans=scans,
            )
        except ParamError as e:
            return fail(str(e))
        finally:
            bar.close()
        all_results[exp.name] = results
        totals = results["agreement"]
        index.append((exp.name, f"{exp.paper}: {exp.figure}", f"{exp.name}/report.html", totals))
        if not args.json:
            print(runner.format_results(exp, results))
            if results.get("scans"):
                print(runner.format_scans(exp, results))
            print(f"report: {out / 'report.html'}\n")
    if args.name == "all":
        write_index(base / "index.html", index)
        if not args.json:
            print(f"index: {base / 'index.html'}")
    if args.json:
        if alias == "table3":  # issue 11's shape of the old command: a row per object, method
            print(json.dumps({"rows": runner.table3_rows(all_results[exps[0].name])}))
        else:
            print(json.dumps(all_results if args.name == "all" else all_results[exps[0].name]))
    return 0


def run_agreement(args: argparse.Namespace) -> int:
    from pathlib import Path

    from grasplab.app.experiments.agreement import ALPHA, CLAIM_VERDICTS
    from grasplab.app.experiments.review import judge_folder
    from grasplab.app.experiments.text import claims_heading
    from grasplab.core.params import ParamError

    folder = Path(args.folder)
    if not folder.is_dir():
        return fail(f"DIR: no folder {args.folder!r}")
    try:
        judged = judge_folder(folder)
    except ParamError as e:
        return fail(str(e))
    cells = [c for j in judged for c in j["cells"]]
    claims = [{"experiment": j["experiment"], **c} for j in judged for c in j["claims"]]
    scans = [{"experiment": j["experiment"], **sc} for j in judged for sc in j["scans"]]
    verdicts = ("agrees", "differs", "inconclusive", "untested")
    count = {v: sum(c["verdict"] == v for c in cells) for v in verdicts}
    if args.json:
        print(json.dumps({"cells": cells, **count, "claims": claims, "scans": scans}))
        return 0
    head = ("experiment", "cell", "metric", "sim", "paper", "test", "p", "verdict")
    rows = [
        (
            c["experiment"],
            f"{c['row']} / {c['column']}" if c["column"] != "all" else c["row"],
            c["metric"],
            c["sim"],
            c["paper"],
            c["test"],
            "-" if c["p"] is None else f"{c['p']:.2g}",
            c["verdict"],
        )
        for c in cells
    ]
    widths = [max(len(str(r[k])) for r in (head, *rows)) for k in range(len(head))]
    widths[1] = min(widths[1], 48)
    for r in (head, *rows):
        print("  ".join(str(x)[: widths[k]].ljust(widths[k]) for k, x in enumerate(r)).rstrip())
    direction = sum(c["test"] == "direction" for c in cells)
    print(
        f"\n{len(cells)} cells judged ({len(cells) - direction} against a paper value, "
        f"{direction} against a claim's direction): {count['agrees']} agree, "
        f"{count['differs']} differ, {count['inconclusive']} inconclusive, "
        f"{count['untested']} untested (differs: p < {ALPHA})"
    )
    if claims:
        print("\n" + claims_heading())
        for c in claims:
            p = "" if c["p"] is None else f", p = {c['p']:.2g}"
            print(f"  {c['experiment']}: {c['name']}: {c['verdict']}{p} ({c['test']})")
            for v in c.get("per_value", []):
                vp = "" if v["p"] is None else f", p = {v['p']:.2g}"
                print(f"    {v['path']} = {v['value']}: {v['verdict']}{vp}")
        paper = [c for c in claims if not c.get("calibration")]
        held = {v: sum(c["verdict"] == v for c in paper) for v in CLAIM_VERDICTS}
        print(f"{len(paper)} claims: " + ", ".join(f"{n} {v}" for v, n in held.items()))
        if len(paper) < len(claims):
            met = sum(c["verdict"] == "holds" for c in claims if c.get("calibration"))
            print(f"and {len(claims) - len(paper)} calibration criteria ({met} met)")
    for sc in scans:
        print(f"\n{sc['experiment']}: scan of {sc['path']}")
        for v in sc["values"]:
            if "missing_trials" in v:
                print(f"  {v['value']}: {v['missing_trials']} trials not in the folder")
                continue
            t = v["agreement"]
            print(
                f"  {v['value']}: {t['agrees']} agree, {t['differs']} differ, "
                f"{t['inconclusive']} inconclusive, {t['untested']} untested"
            )
    return 0


def run_assumptions(args: argparse.Namespace) -> int:
    from grasplab.app.experiments.assumptions import markdown, register_rows

    rows = register_rows()
    if args.json:
        print(json.dumps(rows))
    elif args.markdown:
        print(markdown(rows))
    else:
        width = max(len(r["name"]) for r in rows)
        for r in rows:
            value = json.dumps(r["value"])
            print(f"{r['name']:{width}s}  {value} {r['unit']}".rstrip())
            print(f"{'':{width}s}  {r['source']}: {r['why']}")
            print(f"{'':{width}s}  used by: {', '.join(r['experiments']) or '(none shipped)'}")
    return 0


def run_learn_cpg(args: argparse.Namespace) -> int:
    from pathlib import Path

    from tqdm import tqdm

    from grasplab.app.batch.learning import initial_mean, learn
    from grasplab.core.params import ParamError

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
            variability=args.variability,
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
        seeds = tuple(range(args.seeds))
        summary = train(args.out, seeds=seeds, workers=args.workers, start_grasp=args.start_grasp)
    except ValueError as e:
        return fail(str(e))
    print(json.dumps(summary, default=str))
    return 0
