"""Headless trials: close the hand on an object, let go of it, perturb, report."""

from __future__ import annotations

import csv
import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from grasplab.app.batch.protocol import Trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.app.rig.events import SlipEvent
from grasplab.controllers.interface import numeric_state
from grasplab.sim.metrics import TrialMetrics
from grasplab.sim.quality import grasp_quality
from grasplab.sim.variability import Draw
from grasplab.sim.world import DivergenceError


@dataclass
class TrialResult:
    spec: TrialSpec
    metrics: TrialMetrics
    force_ref_n: tuple[float, ...]
    series: dict[str, np.ndarray] | None = None
    # The law's internal state at the end (seed 001's eta_B/eta_C, seed 002's state machine,
    # seed 003's estimates, ...) and slip prevention's e_s.
    law_state: dict[str, object] = field(default_factory=dict)
    variation: dict[str, object] = field(default_factory=dict)
    release_s: float | None = None
    # Encoder readings at the end, the drives' order (index, middle, thumb F/E, thumb A/A,
    # ring/little): seed 000 Table 3's "slider positions actually achieved".
    drive_pos_m: tuple[float, ...] = ()
    references: str = "planner"
    # Each perturbation's slip and the grasp's answer to it (app.rig.events.SlipEvent).
    perturbation_events: list[SlipEvent] = field(default_factory=list)
    # A recorded trial's body poses every POSE_EVERY ticks: (time_s, xpos, xquat wxyz).
    poses: list[tuple[float, np.ndarray, np.ndarray]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self.metrics)
        d["drive_pos_m"] = list(self.drive_pos_m)
        d["references"] = self.references
        d["force_ref_n"] = list(self.force_ref_n)
        d["law_state"] = self.law_state
        d["variation"] = self.variation
        d["release_s"] = self.release_s
        d["perturbation_events"] = [e.to_dict() for e in self.perturbation_events]
        s = dataclasses.asdict(self.spec)
        s["controller"] = self.spec.law
        s["controller_params"] = dict(self.spec.controller_params)
        s["slip_params"] = dict(self.spec.slip_params)
        d["spec"] = s
        return d


def variation(spec: TrialSpec, var: Draw) -> dict[str, object]:
    """What varied in the trial: the drawn sources, and a random start grasp's values."""
    out = var.to_dict()
    if spec.start_grasp != "planned":
        out["start"] = dataclasses.asdict(spec.start_pose())
    return out


def run_trial(spec: TrialSpec, record: bool = False) -> TrialResult:
    """Run one trial as fast as the machine allows. Same spec and seed, same result.

    Raises:
        ParamError: a bad field of the spec (nothing has run).
    """
    trial = Trial.from_spec(spec)
    rig, world, var = trial.rig, trial.world, trial.draw
    assert var is not None
    series = np.zeros((trial.max_ticks, len(SERIES_COLUMNS))) if record else None
    law_rows: list[tuple[float, dict[str, object]]] = []
    poses: list[tuple[float, np.ndarray, np.ndarray]] = []
    d = world.data
    try:
        for n in trial.ticks():
            if series is not None:
                rig.write_row(series[n])
                if n % LAW_TRACE_EVERY == 0:  # the law's state is pure: reading it is free
                    law_rows.append((world.time_s, numeric_state(rig.controller.state())))
                if (n + 1) % POSE_EVERY == 0:
                    poses.append((world.time_s, d.xpos.copy(), d.xquat.copy()))
    except DivergenceError as e:
        metrics = rig.recorder.m
        metrics.outcome = "diverged"
        metrics.failure_reason = str(e)
        metrics.failed_s = world.time_s
        return TrialResult(
            spec,
            metrics,
            rig.force_ref_n,
            variation=variation(spec, var),
            perturbation_events=list(rig.slip_events.finish()),
        )
    n = trial.ticks_run
    metrics = rig.recorder.finish()
    q = grasp_quality(world.model, world.data, world.object_body_id)
    metrics.force_closure, metrics.epsilon = q.force_closure, q.epsilon
    metrics.probe_travel_m = world.probe_travel_max_m
    metrics.probe_peak_force_n = world.probe_force_max_n
    data = None
    if series is not None:
        data = {c: series[:n, j] for j, c in enumerate(SERIES_COLUMNS)} | law_trace(law_rows)
    return TrialResult(
        spec,
        metrics,
        rig.force_ref_n,
        data,
        rig.law_state(),
        variation(spec, var),
        rig.release_s,
        tuple(rig.obs.drive_pos.tolist()),
        rig.references.source,
        list(rig.slip_events.finish()),
        poses,
    )


LAW_TRACE_EVERY = 20  # ticks between two samples of the law's state in a recorded trial (10 ms)
POSE_EVERY = 40  # ticks between two pose samples of a recorded trial (20 ms, as the live history)
LAW_PREFIX = "law."  # the law-state columns of a recorded series (law.time_s their clock)


def law_trace(rows: list[tuple[float, dict[str, object]]]) -> dict[str, np.ndarray]:
    """The law's numeric state over time (seed 001 Fig. 11's eta_B and eta_C, the impedance
    estimates, ...): `law.time_s` and a column per entry (`law.KEY[i]` for lists), NaN where
    an entry was not yet defined."""
    if not rows:
        return {}
    cols: dict[str, np.ndarray] = {f"{LAW_PREFIX}time_s": np.array([t for t, _ in rows])}
    for i, (_, st) in enumerate(rows):
        for k, v in st.items():
            values: list[float] = v if isinstance(v, list) else [float(v)]  # type: ignore[arg-type]
            for j, x in enumerate(values):
                name = f"{LAW_PREFIX}{k}" if not isinstance(v, list) else f"{LAW_PREFIX}{k}[{j}]"
                if name not in cols:
                    cols[name] = np.full(len(rows), np.nan)
                cols[name][i] = float(x)
    return cols


def write_csv(result: TrialResult, path: str) -> None:
    if result.series is None:
        raise ValueError("the trial was run without recording")
    cols = [c for c in result.series if not c.startswith(LAW_PREFIX)]  # one row a tick
    rows = np.column_stack([result.series[c] for c in cols])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in rows:
            w.writerow([f"{v:.6g}" for v in r])
