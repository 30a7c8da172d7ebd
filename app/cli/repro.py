"""Reproducibility: grasplab plans (the catalogue's shipped grasp plans, solved again and
compared) and grasplab fingerprint (digests of what this machine computes, to compare with
another's)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from grasplab.app.cli.common import ranged


def add_commands(sub: Any) -> None:
    p = sub.add_parser(
        "plans",
        help="solve the catalogue's grasp plans and compare them with the shipped ones",
        description="Solve every catalogue object's plan for every grasp with the default "
        "hand and compare it, digit for digit, with the plan the package ships "
        "(sim/plans.json). Exit code 1 if any differs. With --write, replace the shipped "
        "plans (after a change of the hand, an object or the planner; trials change too).",
    )
    p.set_defaults(run=run_plans)
    p.add_argument("--write", action="store_true", help="write the solved plans as the shipped")
    p.add_argument("--workers", type=ranged(1, 64, integer=True), default=2, help="processes")

    f = sub.add_parser(
        "fingerprint",
        help="digests of MuJoCo's steps and of reference trials, to compare machines",
        description="Print the library versions and sha256 digests of what this machine "
        "computes for fixed inputs: MuJoCo stepping the held cup under fixed controls, and "
        "four reference trials (their first 0.5 s and whole). Two machines that print the "
        "same digests run the same trials bit for bit.",
    )
    f.set_defaults(run=run_fingerprint)
    f.add_argument("--seeds", type=ranged(1, 20, integer=True), default=1, help="seeds a trial")
    f.add_argument("--json", action="store_true", help="one JSON object")


def run_plans(args: argparse.Namespace) -> int:
    from grasplab.sim.plans import SHIPPED, catalogue_entries, write_shipped
    from grasplab.sim.plans import shipped as shipped_plans

    # As the shipped file holds them (tuples as lists), to compare digit for digit.
    now = json.loads(json.dumps(catalogue_entries(workers=int(args.workers))))
    before = shipped_plans()
    differ = 0
    for name, entry in now.items():
        old = before.get(str(entry["key"]))
        if old is None:
            status = "new (no shipped plan for this hand, object and planner)"
        elif old == entry:
            status = "same"
        else:
            status = "differs: " + ", ".join(_changed(old, entry))
        differ += status != "same"
        print(f"{name:24s} {status}")
    if args.write:
        write_shipped(now)
        print(f"wrote {len(now)} plans to {SHIPPED}")
        return 0
    print(f"{len(now) - differ} of {len(now)} plans as shipped")
    return 1 if differ else 0


def _changed(old: dict[str, object], new: dict[str, object]) -> list[str]:
    if "error" in old or "error" in new:
        return [f"{old.get('error', 'a plan')} -> {new.get('error', 'a plan')}"]
    a, b = old["plan"], new["plan"]
    assert isinstance(a, dict) and isinstance(b, dict)
    return [
        f"{k} {a.get(k)} -> {b.get(k)}" for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)
    ]


def run_fingerprint(args: argparse.Namespace) -> int:
    from grasplab.app.batch.fingerprint import fingerprint

    fp = fingerprint(seeds=int(args.seeds))
    if args.json:
        print(json.dumps(fp))
        return 0
    for k, v in fp["versions"].items():  # type: ignore[attr-defined]
        print(f"{k:24s} {v}")
    print(f"{'mujoco fixed controls':24s} {fp['mujoco']}")
    for name, d in fp["trials"].items():  # type: ignore[attr-defined]
        print(f"{name:24s} first 0.5 s {d['first_ticks']}  whole {d['whole']}")
    return 0
