"""Per-trial values of the slip events (app.rig.events.SlipEvent): per kind of perturbation,
figures of the trial's first event of that kind, for experiments to aggregate (values.VALUES
holds them as `KIND_NAME`, e.g. `push_latency_s`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from grasplab.sim.perturb import PERTURBATION_KINDS

Of = Callable[[dict[str, Any]], Any]

# name, what it is, unit, the figure from the event's fields (None: not produced, NaN).
FIGURES: tuple[tuple[str, str, str, Of], ...] = (
    ("slip_after_s", "time from its onset to the true slip's (NaN: nothing slid)", "s",
     lambda e: None if e["true_onset_s"] is None else e["true_onset_s"] - e["onset_s"]),
    ("detected", "1 if the detector reported slip within it", "", lambda e: e["reports"] > 0),
    ("latency_s", "the detector's first report within it less the true slip's onset (below "
     "0: early)", "s", lambda e: e["latency_s"]),
    ("early", "1 if the detector's first report came before the true slip", "",
     lambda e: e["early"]),
    ("answer_latency_s", "the detector's first report at or after the true slip's onset, less "
     "that onset", "s", lambda e: e["answer_latency_s"]),
    ("e_s_peak_m", "e_s's most within it (seed 000 eq. 10)", "m", lambda e: e["e_s_peak_m"]),
    ("recovered", "1 if the object was still again before a drop, the next perturbation or "
     "the end", "", lambda e: e["recovered_s"] is not None),
    ("recover_s", "time from its onset until the object was still again", "s",
     lambda e: e["time_to_recover_s"]),
    ("drift_m", "the object's displacement relative to the palm from before it to the "
     "recovery (or the event's end)", "m", lambda e: e["drift_m"]),
    ("peak_force_n", "the strongest true pad normal force within it", "N",
     lambda e: e["peak_force_n"]),
)  # fmt: skip


def first_event(result: dict[str, Any], kind: str) -> dict[str, Any] | None:
    """A trial result's first slip event of a perturbation of this kind (kinds that started
    together are joined by +)."""
    events = result.get("perturbation_events") or []
    return next((e for e in events if kind in e["kind"].split("+")), None)


def _of_result(kind: str, of: Of) -> Callable[[dict[str, Any]], float]:
    def value(result: dict[str, Any]) -> float:
        e = first_event(result, kind)
        x = None if e is None else of(e)
        return math.nan if x is None else float(x)

    return value


def event_values() -> list[tuple[str, str, str, Callable[[dict[str, Any]], float]]]:
    """Each value's name, doc, unit and how a trial's result gives it (NaN: a trial without
    such a perturbation, or one whose event did not produce the figure)."""
    return [
        (
            f"{kind}_{name}",
            f"the trial's first {kind}'s slip event: {doc}",
            unit,
            _of_result(kind, of),
        )
        for kind in PERTURBATION_KINDS
        for name, doc, unit, of in FIGURES
    ]
