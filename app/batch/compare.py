"""A/B comparisons: one trial run twice from the same seeded start, once in its own
configuration (A) and once with the law, preset, gains or slip prevention replaced (B); both
recorded, their slip metrics side by side and their traces with the difference B - A.

Same spec and seed give the same start (the scene's draw, the grasp, the perturbations'
onsets and landings are drawn from the seed before the law runs), so what differs between
the two runs is what the configuration does with it. A comparison of a configuration with
itself gives a difference of exactly zero (tests/test_compare.py)."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any

import numpy as np

from grasplab.app.batch.background import BackgroundJobs, Job
from grasplab.app.batch.poses import PoseTrack, pose_track
from grasplab.app.batch.trial import TrialResult, run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.core.params import ParamError

# What B may change of the trial: its configuration, not its scene, seed or perturbation.
CONFIG_FIELDS = ("controller", "preset", "controller_params", "slip_params", "slip")
# The per-trial values shown side by side (sim.metrics.TrialMetrics' names).
METRICS = (
    "outcome",
    "failure_reason",
    "failed_s",
    "slip_distance_m",
    "max_slip_distance_m",
    "true_slip_onset_s",
    "slip_detected_s",
    "slip_events",
    "peak_force_n",
    "mean_force_error_n",
    "probe_peak_force_n",
)
# The traces compared, every TRACE_EVERY-th tick (10 ms at 2 kHz: what a chart shows).
TRACES = (
    "force_thumb_n",
    "force_index_n",
    "force_middle_n",
    "slip_signal",
    "slip_integral_m",
    "object_slip_m",
    "probe_travel_m",
)
TRACE_EVERY = 20


@dataclass(frozen=True)
class Comparison:
    """Two configurations of one trial: a is the trial as given, b the same with its
    configuration fields replaced."""

    a: TrialSpec
    b: TrialSpec
    labels: tuple[str, str]


def label(spec: TrialSpec) -> str:
    """A configuration's name: its preset, else its law, with slip prevention on or off."""
    return f"{spec.preset or spec.law}, slip {'on' if spec.slip else 'off'}"


def comparison(trial: TrialSpec, b: Mapping[str, Any]) -> Comparison:
    """A comparison of trial with trial under b's configuration (CONFIG_FIELDS only).

    Raises:
        ParamError: b sets another field, or a configuration that does not fit the trial.
    """
    other = [k for k in b if k not in CONFIG_FIELDS]
    if other:
        raise ParamError(
            f"b.{other[0]}: not a configuration field; B runs the same trial, and may set "
            f"{', '.join(CONFIG_FIELDS)}"
        )
    spec_b = dataclasses.replace(trial, **b)
    trial.validate()
    try:
        spec_b.validate()
    except ParamError as e:
        raise ParamError(f"b: {e}") from None
    labels = (label(trial), label(spec_b))
    if labels[0] == labels[1]:
        labels = (f"A: {labels[0]}", f"B: {labels[1]}")
    return Comparison(trial, spec_b, labels)


def _side(result: TrialResult) -> dict[str, Any]:
    m = dataclasses.asdict(result.metrics)
    assert result.series is not None
    every = slice(None, None, TRACE_EVERY)
    return {
        "metrics": {k: m[k] for k in METRICS},
        "release_s": result.release_s,
        "variation": result.variation,
        # Each perturbation's slip event (app.rig.events): onset, latency, recovery, drift.
        "events": [e.to_dict() for e in result.perturbation_events],
        "trace": {c: result.series[c][every].tolist() for c in ("time_s", *TRACES)},
    }


def difference(a: dict[str, Any], b: dict[str, Any]) -> dict[str, list[float]]:
    """B - A of each trace, tick by tick over the ticks both ran (a trial that fails ends
    early); time_s is A's."""
    n = min(len(a["time_s"]), len(b["time_s"]))
    out = {"time_s": a["time_s"][:n]}
    for c in TRACES:
        out[c] = (np.asarray(b[c][:n]) - np.asarray(a[c][:n])).tolist()
    return out


def run_recorded(spec: TrialSpec) -> tuple[TrialResult, PoseTrack]:
    """A recorded trial and its drawn bodies' poses (made where it ran: every body's poses
    stay in the worker)."""
    result = run_trial(spec, record=True)
    track = pose_track(spec, result.poses)
    result.poses = []
    return result, track


def run_pair(
    c: Comparison, executor: Executor | None = None
) -> tuple[tuple[TrialResult, TrialResult], tuple[PoseTrack, PoseTrack]]:
    """Both trials, recorded, and their drawn bodies' poses (in the executor's workers at
    once, or here one after the other)."""
    if executor is not None:
        futures = [executor.submit(run_recorded, s) for s in (c.a, c.b)]
        (ra, ta), (rb, tb) = (f.result() for f in futures)
    else:
        (ra, ta), (rb, tb) = (run_recorded(s) for s in (c.a, c.b))
    return (ra, rb), (ta, tb)


def run_comparison(c: Comparison, executor: Executor | None = None) -> dict[str, Any]:
    """Both trials, recorded (in the executor's workers at once, or here one after the
    other), and what the lab and its report show of them."""
    if executor is not None:
        futures = [executor.submit(run_trial, s, True) for s in (c.a, c.b)]
        a, b = (f.result() for f in futures)
    else:
        a, b = (run_trial(s, record=True) for s in (c.a, c.b))
    return summary(c, (a, b))


def summary(c: Comparison, results: tuple[TrialResult, TrialResult]) -> dict[str, Any]:
    """What the lab and its report show of a comparison's two trials."""
    a, b = (_side(r) for r in results)
    return {
        "labels": list(c.labels),
        "spec": {"a": results[0].to_dict()["spec"], "b": results[1].to_dict()["spec"]},
        "a": a,
        "b": b,
        "difference": difference(a["trace"], b["trace"]),
    }


@dataclass
class ComparisonJob(Job):
    comparison: Comparison | None = None
    result: dict[str, Any] | None = None
    # A's and B's body poses, kept here for the 3D view and GET .../poses: the result's
    # JSON stays small.
    poses: tuple[PoseTrack, PoseTrack] | None = None

    def to_dict(self) -> dict[str, Any]:
        c = self.comparison
        assert c is not None
        d: dict[str, Any] = {
            "id": self.id,
            "status": self.status,
            "labels": list(c.labels),
            "submitted": self.submitted,
            "finished": self.finished,
        }
        if self.result is not None:
            d["result"] = self.result
            d["report"] = f"/api/comparisons/{self.id}/report"
        if self.poses is not None:
            d["poses"] = f"/api/comparisons/{self.id}/poses"
        if self.error:
            d["error"] = self.error
        return d


class ComparisonJobs(BackgroundJobs[ComparisonJob]):
    """The lab's A/B comparisons, one at a time, the two trials in the lab's worker pool."""

    kind = "comparison"

    def submit(self, c: Comparison) -> ComparisonJob:
        return self.enqueue(ComparisonJob(self.next_id(), time.time(), comparison=c))

    def run_job(self, job: ComparisonJob, pool: Executor) -> None:
        c = job.comparison
        assert c is not None
        results, job.poses = run_pair(c, pool)
        job.result = summary(c, results)


def _sd(x: np.ndarray) -> float | None:
    return float(np.std(x, ddof=1)) if len(x) > 1 else None


def paired(results: list[dict[str, Any]]) -> dict[str, Any]:
    """Seeds' comparisons judged together: per metric, A's and B's mean and SD, and whether
    the difference is real. A continuous value: the paired difference B - A, its mean, and
    Wilcoxon's signed-rank test on it (no normality assumed; None with fewer than two
    non-zero differences). A trial's failure: the pairs where one failed and the other held,
    and the exact McNemar test on them (a binomial test of those discordant pairs at 1/2)."""
    from scipy.stats import binomtest, wilcoxon

    out: dict[str, Any] = {"seeds": len(results), "values": {}}
    for k in ("slip_distance_m", "max_slip_distance_m", "peak_force_n", "mean_force_error_n"):
        a = np.array([r["a"]["metrics"][k] for r in results], dtype=float)
        b = np.array([r["b"]["metrics"][k] for r in results], dtype=float)
        d = b - a
        p = float(wilcoxon(a, b).pvalue) if np.count_nonzero(d) >= 2 else None
        out["values"][k] = {
            "a_mean": float(a.mean()),
            "a_sd": _sd(a),
            "b_mean": float(b.mean()),
            "b_sd": _sd(b),
            "difference_mean": float(d.mean()),
            "p_wilcoxon": p,
        }
    fa = [r["a"]["metrics"]["outcome"] != "held" for r in results]
    fb = [r["b"]["metrics"]["outcome"] != "held" for r in results]
    only_a = sum(x and not y for x, y in zip(fa, fb, strict=True))
    only_b = sum(y and not x for x, y in zip(fa, fb, strict=True))
    n = only_a + only_b
    out["failed"] = {
        "a": sum(fa),
        "b": sum(fb),
        "only_a": only_a,
        "only_b": only_b,
        "p_mcnemar": float(binomtest(only_a, n, 0.5).pvalue) if n else None,
    }
    return out
