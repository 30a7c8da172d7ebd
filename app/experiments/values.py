"""The per-trial values an experiment aggregates, by name.

Most read a finished trial's result (its metrics, the achieved drive positions); a few need
the recorded series (seed 001's grip strength, eq. 4, over a window after the release;
app.experiments.series computes those). A value is a float; a trial that did not produce it
(no series after a divergence) gives NaN, which the aggregates leave out and count.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from grasplab.app.experiments.eventvalues import event_values
from grasplab.app.experiments.series import (
    Series,
    force_sum_end,
    grip_eq4,
    index_rise,
    law_at,
    overshoot,
    peak_error,
    plant_fit,
    ramp_done,
    rms_error,
    steady_error,
    table1_fit,
    tracking_gain,
    tracking_rms_deg,
)
from grasplab.app.rig import RELEASE_S, SENSED
from grasplab.sim.metrics import TrialMetrics

# Outcomes that fail a trial (seed 000 Table 6: a drop or a lost thumb/index contact); an
# "error" is a trial that could not run.
FAILURES = ("dropped", "unstable", "crushed", "diverged", "error")
DRIVES = ("index", "middle", "thumb_fe", "thumb_aa", "ring_little")
# The run's wall time, s: a value like the others (seed 002's timing figure), but the only
# one that differs between two runs of the same spec.
WALL = "wall_s"


@dataclass(frozen=True)
class Value:
    doc: str
    unit: str
    of_result: Callable[[dict[str, Any]], float] | None = None
    of_series: Callable[[Series, dict[str, Any]], float] | None = None

    @property
    def needs_series(self) -> bool:
        return self.of_series is not None


def _num(x: Any) -> float:
    if x is None or isinstance(x, str):
        return math.nan
    return float(x)


def _table1_value(tip: int, which: int) -> Value:
    name = SENSED[tip]
    doc = (
        f"seed 000 Table 1's S_m of the {name}'s FSR through the cap in the trial: its sensed "
        "voltage fitted against eq. 11 of the true normal force (gain and offset), the gain "
        "times eq. 11's (V(0) - V(8 N)) / 8 N"
        if which == 0
        else f"seed 000 Table 1's RMSE of the {name}'s FSR about that fit"
    )

    def of(series: Series, result: dict[str, Any]) -> float:
        fit = table1_fit(series, result, tip)
        return math.nan if fit is None else fit[which]

    return Value(doc, "V/N" if which == 0 else "V", of_series=of)


def _law_value(key: str, doc: str, unit: str, first: bool) -> Value:
    when = "at the release" if first else "at the end"
    return Value(f"{doc} {when}", unit, of_series=lambda s, r: law_at(s, r, key, first))


def _plant_value(field: str, doc: str, unit: str) -> Value:
    def of(series: Series, result: dict[str, Any]) -> float:
        fit = plant_fit(series, result)
        return math.nan if fit is None else float(getattr(fit, field))

    return Value(
        f"seed 001 eq. 5 fitted to the index force's step response: {doc}", unit, of_series=of
    )


def _failed_at_rest(r: dict[str, Any]) -> float:
    """1 if the trial failed before its protocol's first perturbation (a push's or the
    shake's onset, shifted with the release): the grasp did not hold even at rest."""
    spec = r.get("spec")
    if spec is None:
        return math.nan
    t = r.get("failed_s")
    if t is None:
        return 0.0
    onset = spec["push_onset_s"] + (r.get("release_s") or RELEASE_S) - RELEASE_S
    return float(t < onset)


# Seed 002 Fig. 5(e)'s "successful low grasp": a start this far or further below the plan
# (the grids' lowest layer: seed002-table1-power's 50 mm under the plan; 37.5 mm lies between
# it and the next one).
LOW_START_M = 0.0375


def _in_layer(r: dict[str, Any], layer: Callable[[float], bool]) -> float:
    """1 if the trial's start lies in the layer (its vertical offset from the plan)."""
    spec = r.get("spec")
    return math.nan if spec is None else float(layer(float(spec["offset_m"][2])))


def _metric_value(name: str) -> Value:
    return Value(f"the trial's {name}", "", of_result=lambda r: _num(r.get(name)))


def _drive_value(i: int) -> Value:
    return Value(
        f"the {DRIVES[i]} drive's encoder reading at the end (seed 000 Table 3)",
        "m" if DRIVES[i] != "thumb_aa" else "rad",
        of_result=lambda r: _num(r["drive_pos_m"][i]) if r.get("drive_pos_m") else math.nan,
    )


VALUES: dict[str, Value] = {
    "evaluated": Value("1 for every trial that ran (its count: the trials)", "", lambda r: 1.0),
    "failed": Value(
        f"1 if the outcome is one of {', '.join(FAILURES)}, else 0",
        "",
        of_result=lambda r: float(r["outcome"] in FAILURES),
    ),
    "held": Value(
        "1 if the object was held to the end", "", of_result=lambda r: float(r["outcome"] == "held")
    ),
    **{
        f.name: _metric_value(f.name)
        for f in dataclasses.fields(TrialMetrics)
        if f.name not in ("outcome", "failure_reason")
    },
    **{f"drive_{d}": _drive_value(i) for i, d in enumerate(DRIVES)},
    **{n: Value(doc, unit, of_result=of) for n, doc, unit, of in event_values()},
    "failed_at_rest": Value(
        "1 if the trial failed before its first push or shake began (seed 001 Table I counts "
        "the falls 'as a result of the perturbation')",
        "",
        of_result=_failed_at_rest,
    ),
    "clear_start": Value(
        "1 if the open hand did not touch the object at the start (seed 002 Table I)",
        "",
        of_result=lambda r: 1.0 - float(bool(r.get("start_contact"))),
    ),
    "clear_closure": Value(
        "1 for a force-closure grasp from a start where the open hand did not touch the object "
        "(seed 002 Table I: a start that collides cannot be approached)",
        "",
        of_result=lambda r: float(bool(r.get("force_closure")) and not r.get("start_contact")),
    ),
    "low_closure": Value(
        "1 for a force-closure grasp from a clear start at least LOW_START_M below the "
        "planned grasp (seed 002 Fig. 5(e): 'a successful low grasp', the grid's lowest layer)",
        "",
        of_result=lambda r: (
            _in_layer(r, lambda z: z <= -LOW_START_M)
            * float(bool(r.get("force_closure")) and not r.get("start_contact"))
        ),
    ),
    "hybrid_from_s": Value(
        "seed 002 Fig. 6: when the hybrid law's hybrid state began (all fingers in contact), "
        "s after its closing began at the trial's start; NaN if it never did",
        "s",
        of_series=lambda s, r: law_at(s, r, "hybrid_since_s", first=False),
    ),
    "mid_layer": Value(
        "1 for a start at the planned grasp's height (seed 002 sec. VII-B: the grid's layer "
        "'close to the center of the object in the vertical direction')",
        "",
        of_result=lambda r: _in_layer(r, lambda z: abs(z) < 1e-6),
    ),
    "low_layer": Value(
        "1 for a start at least LOW_START_M below the planned grasp (seed 002 Fig. 5(e): the "
        "grid's lowest layer)",
        "",
        of_result=lambda r: _in_layer(r, lambda z: z <= -LOW_START_M),
    ),
    "hybrid_reached": Value(
        "1 if the hybrid law's hybrid state began (every active finger detected contact: "
        "seed 002 sec. VII-D's orange that never switched from closing)",
        "",
        of_series=lambda s, r: float(math.isfinite(law_at(s, r, "hybrid_since_s", first=False))),
    ),
    "hybrid_formed_s": Value(
        "seed 002 Fig. 6: when the hybrid state's ramp of its references ended, s; NaN if it "
        "never did",
        "s",
        of_series=lambda s, r: ramp_done(s),
    ),
    "force_sum_end_n": Value(
        "seed 002 Fig. 6: the sum of the sensed fingertip forces, mean over the last second",
        "N",
        of_series=lambda s, r: force_sum_end(s),
    ),
    "grip_sensed_n": Value(
        "seed 001 eq. 4 on the FSR readings, mean over 0.5-2 s after the release",
        "N",
        of_series=lambda s, r: grip_eq4(s, "force", r),
    ),
    "force_rms_error_n": Value(
        "RMS of the sensed minus the desired fingertip force from each tip's contact on "
        "(seed 003 Figs. 6-7)",
        "N",
        of_series=lambda s, r: rms_error(s),
    ),
    "force_peak_after_n": Value(
        "largest |sensed - desired| fingertip force from 0.5 s after each tip's contact on (a "
        "step of the reference counts in full at its instant)",
        "N",
        of_series=lambda s, r: peak_error(s),
    ),
    "force_steady_error_n": Value(
        "mean |sensed - desired| fingertip force over the last second of the trial",
        "N",
        of_series=lambda s, r: steady_error(s),
    ),
    "index_force_rise_n": Value(
        "mean index force minus its reference over the last second of the trial (seed 000 "
        "Fig. 10(c): raised after a slip)",
        "N",
        of_series=lambda s, r: index_rise(s),
    ),
    "force_overshoot_n": Value(
        "largest force above the desired one within 0.5 s of each tip's contact",
        "N",
        of_series=lambda s, r: overshoot(s),
    ),
    **{
        f"{name}_{when}": _law_value(key, f"seed 001's {doc} (eq. {eq})", unit, when == "start")
        for name, key, doc, eq, unit in (
            ("eta_b", "eta_B", "bounds penalty eta_B", 10, ""),
            ("eta_c", "eta_C_m", "contact penalty eta_C", 11, "m"),
        )
        for when in ("start", "end")
    },
    **{f"fsr_sensitivity_{f}": _table1_value(i, 0) for i, f in enumerate(SENSED)},
    **{f"fsr_fit_rmse_{f}": _table1_value(i, 1) for i, f in enumerate(SENSED)},
    "alpha_tracking_rms_deg": Value(
        "seed 001 Fig. 9: RMS of alpha_o^r - alpha_o from 1 s after the high level engaged",
        "deg",
        of_series=lambda s, r: tracking_rms_deg(s),
    ),
    "alpha_tracking_gain": Value(
        "seed 001 Fig. 9: alpha_o's swing in phase with its reference's, over the reference's "
        "(1: tracked in full)",
        "",
        of_series=lambda s, r: tracking_gain(s),
    ),
    "plant_gain_n_per_m": _plant_value("gain", "its gain K", "N/m"),
    "plant_tau_s": _plant_value("tau_s", "its time constant tau_p", "s"),
    "plant_delay_s": _plant_value("delay_s", "its dead time", "s"),
    "plant_fit_rmse_n": _plant_value("rmse_n", "the fit's residual", "N"),
    "grip_true_n": Value(
        "seed 001 eq. 4 on the true normal forces, mean over 0.5-2 s after the release",
        "N",
        of_series=lambda s, r: grip_eq4(s, "true_normal", r),
    ),
}


def trial_values(entry: dict[str, Any], kind: str = "trials") -> dict[str, float]:
    """Every value of one run (a cache entry): those of its result, the series ones it was
    run for, and its wall time (a learning experiment's runs give LEARNING_VALUES)."""
    table = LEARNING_VALUES if kind == "learning" else VALUES
    result = entry["result"]
    out = {n: v.of_result(result) for n, v in table.items() if v.of_result is not None}
    out.update(entry.get("series_values", {}))
    out[WALL] = float(entry.get("wall_s", math.nan))
    return out


def series_values(names: list[str], series: Series | None, result: dict[str, Any]) -> dict:
    """The named series values of a trial (NaN without a series)."""
    out: dict[str, float] = {}
    for n in names:
        fn = VALUES[n].of_series
        assert fn is not None
        out[n] = math.nan if series is None else fn(series, result)
    return out


def ends(costs: list[float], n: int = 5) -> tuple[float, float]:
    """Mean cost of the first and of the last n periods (seed 000 Table 4)."""
    if not costs:
        return (math.nan, math.nan)
    return float(np.mean(costs[:n])), float(np.mean(costs[-n:]))


def periods_needed(costs: list[float], n: int = 5, within: float = 0.1) -> int:
    """Seed 000 Table 2's "number of trials": the first period whose n-period mean is within
    `within` of the run's drop (start mean minus end mean) of the end mean."""
    start, end = ends(costs, n)
    band = within * abs(start - end)
    for k in range(len(costs)):
        window = costs[max(0, k - n + 1) : k + 1]
        if abs(float(np.mean(window)) - end) <= band:
            return k + 1
    return len(costs)


def _costs(r: dict[str, Any]) -> list[float]:
    return [float(c) for c in r.get("costs", [])]


# What a learning experiment's cells (learning runs, app.batch.learning) give; costs in
# finger-seconds (sim.metrics.ContactCounters).
LEARNING_VALUES: dict[str, Value] = {
    "start_cost": Value(
        "mean rollout cost of the first five periods", "finger s", lambda r: ends(_costs(r))[0]
    ),
    "end_cost": Value(
        "mean rollout cost of the last five periods", "finger s", lambda r: ends(_costs(r))[1]
    ),
    "periods_needed": Value(
        "the first period within 10 % of the cost drop of the final level (periods_needed)",
        "periods",
        lambda r: float(periods_needed(_costs(r))) if r.get("costs") else math.nan,
    ),
    "mean_cost": Value(
        "the learned mean's own cost (one rollout of the final mean)",
        "finger s",
        lambda r: _num(r.get("mean_cost")),
    ),
    "best_cost": Value("the best rollout's cost", "finger s", lambda r: _num(r.get("best_cost"))),
    "done": Value("1 if the run finished", "", lambda r: float(r.get("outcome") == "done")),
    WALL: Value("the run's wall time on this machine", "s"),
}
VALUES[WALL] = Value("the trial's wall time on this machine (seed 002's timing figure)", "s")
