"""Subcommands for the live lab and its cost: `serve` (engine, viser dashboard, HTTP API)
and `bench` (microseconds per step, or the live lab under load)."""

from __future__ import annotations

import argparse
import json
from typing import Any

from grasplab.app.cli.common import ranged


def add_commands(sub: Any) -> None:
    s = sub.add_parser("serve", help="the live lab: engine, viser dashboard and HTTP API")
    s.set_defaults(run=run_serve)
    port = ranged(1, 65535, integer=True)
    s.add_argument("--host", default="127.0.0.1", help="interface for both servers (loopback)")
    s.add_argument("--port", type=port, default=8000, help="HTTP API and dashboard page")
    s.add_argument("--viser-port", type=port, default=8080, help="viser 3D viewer")
    s.add_argument("--token", default=None, help="needed to change state (or GRASPLAB_TOKEN)")
    s.add_argument(
        "--workers",
        type=ranged(1, 16, integer=True),
        default=1,
        help="worker processes, shared by trials, learning and experiments",
    )
    s.add_argument("--pose-model", default=None, help="hierarchical: a learn-poses model file")
    s.add_argument(
        "--results",
        default=None,
        help="folder for the experiments run from the lab (default: a temporary folder)",
    )

    b = sub.add_parser(
        "bench",
        help="microseconds per step (MuJoCo's step against the full loop) and Table 6 trials "
        "per minute",
    )
    b.set_defaults(run=run_bench)
    b.add_argument("--steps", type=ranged(100, 1_000_000, integer=True), default=4000)
    b.add_argument(
        "--live",
        action="store_true",
        help="the live lab under load: 2 viewer clients, 50 API requests/s, on loopback",
    )
    b.add_argument(
        "--duration", type=ranged(1.0, 3600.0, "s"), default=10.0, help="--live: measured s"
    )
    b.add_argument(
        "--convergence",
        action="store_true",
        help="the solver-tolerance and collision-iteration curves behind the physics settings",
    )
    b.add_argument(
        "--no-table",
        action="store_true",
        help="skip the 72 Table 6 trials on all cores (trials_per_min)",
    )
    b.add_argument("--json", action="store_true")


def run_serve(args: argparse.Namespace) -> int:
    from grasplab.app.web.server import serve

    return serve(
        args.host,
        args.port,
        args.viser_port,
        args.token,
        args.workers,
        args.pose_model,
        args.results,
    )


def _fmt(v: object) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def run_bench(args: argparse.Namespace) -> int:
    if args.live:
        from grasplab.app.batch.bench_live import bench_live

        result: dict[str, Any] = bench_live(args.duration)
    elif args.convergence:
        from grasplab.app.batch.bench import convergence

        curves = convergence()
        if args.json:
            print(json.dumps(curves))
            return 0
        for name, rows in curves.items():
            print(f"{name}:")
            for row in rows:
                print("  " + "  ".join(f"{k}={_fmt(v)}" for k, v in row.items()))
        return 0
    else:
        from grasplab.app.batch.bench import bench
        from grasplab.app.cli.bench import table6_throughput

        result = dict(bench(args.steps))
        if not args.no_table:
            result |= table6_throughput()
    if args.json:
        print(json.dumps(result))
        return 0
    for k, v in result.items():
        print(f"{k:22s} {v:.3f}" if isinstance(v, float) else f"{k:22s} {v}")
    return 0
