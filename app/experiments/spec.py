"""Experiments as declared data: a TOML file names the trials (rows x columns of a table, each
cell repeated over seeds), the per-trial values to aggregate, the paper's numbers beside them
and the plots to draw.

A file, every table optional but `name`, `[[metrics]]` and a row:

    name = "seed000-table6"            # how `grasplab experiment run` calls it
    paper = "seed 000 (Barone et al.)"
    figure = "Tables 6 and 7"
    measures = "failure % under probe pushes, with and without slip prevention"
    seeds = 6                          # repetitions per cell: seeds 0..5 (or a list)

    [trial]                            # every trial's settings: TrialSpec's fields
    preset = "seed000"

    [[rows]]                           # a table row: a label and its settings
    label = "cup (tri)"
    trial = { object = "cup", grasp = "tri" }

    [[columns]]                        # a table column, the same way
    label = "no slip, 2 pushes at 4 cm/s"
    trial = { slip = false, pushes = 2, speed_mps = 0.04 }
    vary = { "controller_params.x" = [0.0, 0.1] }  # a value per repetition, cycled

    [[metrics]]
    name = "failure_pct"               # the aggregate's name
    of = "failed"                      # a per-trial value (app.experiments.values)
    stat = "percent"                   # mean (mean, SD, n) or percent (of a 0/1 value)
    scale = 1                          # on each trial's value (1000: m shown as mm)
    paper = [[83, 0, 16]]              # rows x columns: a number, [mean, sd], or "" for none

    [[plots]]
    kind = "bars"                      # bars: sim beside paper with error bars, per metric
    metric = "failure_pct"
    # kind = "traces": row, column, seed, series columns (glob patterns), title

A cell's trial is [trial], then the row's settings, then the column's (controller_params and
slip_params merge key by key), then the repetition's `vary` values, then its seed. Each trial
is checked by TrialSpec.validate, the declaration the CLI, the API and the dashboard check
with, so a wrong key or value is one ParamError naming where it is.

This module finds and reads the files (the catalogue, `extends`, `--set`); an Experiment is
built from the tables by app.experiments.experiment, each table read by its part's module
(cells, metrics, claims).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

from grasplab.app.experiments import ALIASES
from grasplab.app.experiments.document import check_file
from grasplab.app.experiments.experiment import Experiment, parse
from grasplab.app.experiments.override import override
from grasplab.core.params import ParamError

# The lab imports these from here (the CLI, the web routes, app.batch.bench); Experiment,
# parse and override live in app.experiments.experiment and app.experiments.override.
__all__ = ["Experiment", "catalogue", "load", "load_with", "override", "parse", "read", "tables"]
CATALOGUE = "catalogue"  # the package folder of the papers' experiments


def catalogue() -> dict[str, Path]:
    """The papers' experiments shipped in the package, by name."""
    folder = resources.files(__package__).joinpath(CATALOGUE)
    out = {}
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            out[entry.name.removesuffix(".toml")] = Path(str(entry))
    return out


def tables(ref: str) -> tuple[dict[str, Any], str]:
    """A shipped experiment's file (by name or an old alias) or a TOML file, as read: its
    tables and the file's name (for error locations).

    Raises:
        ParamError: an unknown name, or a file that does not parse.
    """
    names = catalogue()
    path = names.get(ALIASES.get(ref, ref))
    if path is None:
        path = Path(ref)
        if not path.is_file():
            raise ParamError(
                f"experiment: {ref!r} is neither a shipped experiment ({', '.join(names)}) "
                "nor a file"
            )
    try:
        return tomllib.loads(path.read_text()), path.name
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ParamError(f"experiment: cannot read {str(path)!r}: {e}") from None


def load(ref: str) -> Experiment:
    """A shipped experiment by name (or an old alias), or a TOML file.

    Raises:
        ParamError: an unknown name, a file that does not parse, or a bad entry in it.
    """
    declared, where = tables(ref)
    exp = read(declared, where)
    name = ALIASES.get(ref, ref)
    if name in catalogue() and exp.name != name:
        raise ParamError(f"{where}: name {exp.name!r} differs from the file's")
    return exp


def read(declared: dict[str, Any], where: str) -> Experiment:
    """An Experiment from a file's tables, a shipped one's first where it `extends` one."""
    check_file(declared, where)  # the file's own tables, before they join another's
    return parse(extended(declared, where, catalogue()), where)


def extended(declared: dict[str, Any], where: str, names: dict[str, Path]) -> dict[str, Any]:
    """A file with `extends = "NAME"`: the shipped experiment NAME's tables, then this file's
    (a sensitivity experiment is its base with [[scan]] tables and a name of its own)."""
    base = declared.get("extends")
    if base is None:
        return declared
    parent = tomllib.loads(names[base].read_text())
    if "extends" in parent:
        raise ParamError(f"{where}.extends: {base!r} extends another experiment itself")
    return {**parent, **{k: v for k, v in declared.items() if k != "extends"}}


def load_with(ref: str, assignments: list[str]) -> Experiment:
    """load(ref) with `--set` assignments applied, in order."""
    exp = load(ref)
    if not assignments:
        return exp
    declared = exp.declared
    for a in assignments:
        declared = override(declared, a)
    return parse(declared, f"{exp.name} (with --set)")
