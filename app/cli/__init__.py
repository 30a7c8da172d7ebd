"""The grasplab command line: the live lab, headless trials and sessions, the papers'
experiments, and the benchmarks. One module per group of subcommands; each declares its
options and sets the function that runs it."""

from __future__ import annotations

from collections.abc import Sequence

from grasplab.app.cli import calibrate, compare, experiment, identify, repro, serve, trial
from grasplab.app.cli.common import EXIT_BAD_INPUT, Parser

__all__ = ["EXIT_BAD_INPUT", "build_parser", "main"]


def build_parser() -> Parser:
    p = Parser(prog="grasplab", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True, parser_class=Parser)
    for group in (trial, compare, experiment, serve, repro, calibrate, identify):
        group.add_commands(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.run(args))


if __name__ == "__main__":
    raise SystemExit(main())
