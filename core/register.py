"""The assumption register: every value the lab uses where a paper is silent, or that it
derived or calibrated, with its source, declared where the value is defined.

    PULLEY_MCP_M = declare(
        "hand.pulley_r1", 0.008, "m", assumed("IH2-sized; seed 000 eq. 9 gives no radii")
    )

`declare` returns the value, so the definition stays the one place it is written; a source is
one of

- `paper(where)`: the paper states it (seed and table, figure, equation or line);
- `assumed(why)`: the papers are silent; one line of why this value;
- `calibrated(to)`: fitted once to a paper quantity that is then not compared.

An entry without one of these is refused when its module is imported (TypeError), as is a
name declared twice. `uses` says which trials rest on the entry, so `grasplab assumptions`
can name the experiments that use it: a trial uses an entry when its object is among
`objects`, its law among `laws`, its experiment's kind among `kinds` (all of them where a
tuple is empty) and it has all that `when` names (a learning run's rollouts are CPG grasps
with nothing else); `field` names the TrialSpec field whose default it is (a trial that sets another
value does not rest on it), `param` the law parameter (core.params.register_params: every
law's parameters are entries, and a preset's values too, controllers.presets).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

KINDS = ("paper", "assumed", "calibrated")


@dataclass(frozen=True)
class Source:
    """Where a value comes from: kind (paper, assumed, calibrated) and the line that says it."""

    kind: str
    text: str

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise TypeError(f"source kind {self.kind!r}; allowed: {', '.join(KINDS)}")
        if not self.text.strip():
            raise TypeError(f"a {self.kind} source needs its text (where, why or to what)")

    def __str__(self) -> str:
        return f"{self.kind}: {self.text}"


def paper(where: str) -> Source:
    """Stated by a paper: the seed and the table, figure, equation or line."""
    return Source("paper", where)


def assumed(why: str) -> Source:
    """The papers are silent: one line of why this value."""
    return Source("assumed", why)


def calibrated(to: str) -> Source:
    """Fitted once to a paper quantity (which is then not compared)."""
    return Source("calibrated", to)


@dataclass(frozen=True)
class Uses:
    """Which trials rest on an entry (empty: all)."""

    objects: tuple[str, ...] = ()
    laws: tuple[str, ...] = ()
    kinds: tuple[str, ...] = ("trials", "learning")
    field: str | None = None  # the TrialSpec field it is the default of
    # TrialSpec fields that, when a trial sets them, replace the entry (the safety factor
    # only makes the default references: a trial that gives its own does not rest on it).
    unless: tuple[str, ...] = ()
    # The law parameter it is the default of (slip.NAME: slip prevention's); a trial whose
    # preset or own params set that parameter does not rest on it.
    param: str | None = None
    presets: tuple[str, ...] = ()  # only trials that run one of these presets
    # Only trials with all of: probe pushes ("push"), a wrist "shake", CPG references ("cpg"),
    # seed 003's "fold" line, slip prevention on ("slip"), trial-to-trial "variability",
    # seed 001's random start grasps ("random-start"), its plant identification's drive
    # steps ("identify"), seed 003's finger-base force sensors ("base-ft"),
    # seed 002's per-link tactile sums ("links"), soft objects built with a skin ("skin").
    when: tuple[str, ...] = ()


@dataclass(frozen=True)
class Entry:
    name: str
    value: Any
    unit: str
    source: Source
    uses: Uses
    doc: str = ""
    scan: tuple[Any, ...] = ()  # other plausible values, for a sensitivity scan


REGISTER: dict[str, Entry] = {}


def declare(
    name: str,
    value: Any,
    unit: str,
    source: Source | None = None,
    *,
    uses: Uses | None = None,
    doc: str = "",
    scan: tuple[Any, ...] = (),
) -> Any:
    """Register `value` under `name` with its source and return it. scan: the values a
    sensitivity experiment runs (`[[scan]] register = NAME`), the declared one among them.

    Raises:
        TypeError: no source (or not a Source), or the name declared twice.
    """
    if not isinstance(source, Source):
        raise TypeError(
            f"register entry {name!r}: no source; declare it with paper(where), "
            "assumed(why) or calibrated(to)"
        )
    if scan and value not in scan:
        raise TypeError(f"register entry {name!r}: its scan {scan} leaves out its value")
    entry = Entry(name, value, unit, source, uses or Uses(), doc, tuple(scan))
    if name in REGISTER and REGISTER[name] != entry:  # the same one again: a module reloaded
        raise TypeError(f"register entry {name!r} is declared twice")
    REGISTER[name] = entry
    return value
