"""The per-trial values read from a trial's recorded series (app.experiments.values names
them): seed 001's grip (eq. 4), force tracking errors, seed 000 Table 1's sensor fit, the law's
state, the identified plant. Pure functions of the series' arrays; run inside the trials.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from grasplab.app.batch.identify import FirstOrder, fit_step
from grasplab.app.rig import RELEASE_S, SENSED
from grasplab.sim.sensors import TABLE1, FsrCalibration, FsrParams

Series = dict[str, np.ndarray]


# Seed 001 sec. III-B: the grip is measured over this window after the release (for a
# release at RELEASE_S; it shifts with the actual one).
GRIP_WINDOW_S = (RELEASE_S + 0.5, RELEASE_S + 2.0)


def grip_eq4(series: Series, prefix: str, result: dict[str, Any]) -> float:
    """Seed 001 eq. 4, g = 2/3 f_th + 1/3 (f_ind + f_mid), averaged over GRIP_WINDOW_S."""
    t = series["time_s"]
    shift = (result.get("release_s") or RELEASE_S) - RELEASE_S
    w = (t >= GRIP_WINDOW_S[0] + shift) & (t <= GRIP_WINDOW_S[1] + shift)
    if not w.any():
        return math.nan
    th, ind, mid = (series[f"{prefix}_{f}_n"][w] for f in ("thumb", "index", "middle"))
    return float(np.mean((2.0 * th + ind + mid) / 3.0))


CONTACT_N = 0.3  # a fingertip reading above this counts as contact (the laws' threshold)
OVERSHOOT_WINDOW_S = 0.5  # seed 003: "small force overshoot just after contact"
STEADY_S = 1.0  # the end of a trial over which the steady error is averaged


def _force_errors(series: Series) -> tuple[np.ndarray, np.ndarray] | None:
    """(time, f - f_ref) per active tip from its first contact on, NaN before (seed 003 Figs.
    6-7 plot the sensed force against the desired one)."""
    t = series["time_s"]
    errs = []
    for tip in ("thumb", "index", "middle"):
        ref, f = series[f"force_ref_{tip}_n"], series[f"force_{tip}_n"]
        if not (ref > 0.0).any():
            continue
        touched = np.flatnonzero(f > CONTACT_N)
        e = np.full(len(t), np.nan)
        if touched.size:
            e[touched[0] :] = (f - ref)[touched[0] :]
        errs.append(e)
    if not errs:
        return None
    return t, np.array(errs)


def rms_error(series: Series) -> float:
    fe = _force_errors(series)
    if fe is None or np.isnan(fe[1]).all():
        return math.nan
    return float(np.sqrt(np.nanmean(fe[1] ** 2)))


def _per_tip_after_contact(
    series: Series, reduce: Callable[[np.ndarray, np.ndarray, float], float | None]
) -> float:
    """The largest of reduce(t, e, t_contact) over the active tips that touched (None: that
    tip gives nothing), NaN when none does."""
    fe = _force_errors(series)
    if fe is None:
        return math.nan
    t, e = fe
    out = []
    for row in e:
        ok = np.flatnonzero(~np.isnan(row))
        if ok.size:
            v = reduce(t, row, float(t[ok[0]]))
            if v is not None:
                out.append(v)
    return max(out) if out else math.nan


def peak_error(series: Series) -> float:
    """The largest |sensed - desired| once each tip's contact transient is over
    (OVERSHOOT_WINDOW_S after its contact): the moment of touching itself, a rise from
    nothing to the reference, is the overshoot's, not the tracking's."""

    def peak(t: np.ndarray, e: np.ndarray, t0: float) -> float | None:
        w = t >= t0 + OVERSHOOT_WINDOW_S
        return float(np.nanmax(np.abs(e[w]))) if w.any() else None

    return _per_tip_after_contact(series, peak)


def index_rise(series: Series) -> float:
    """Mean index force minus its reference over the last STEADY_S (seed 000 Fig. 10(c): after
    the slip "its applied force evidently arises"); negative where the index let go."""
    t = series["time_s"]
    w = t >= t[-1] - STEADY_S
    return float(np.mean(series["force_index_n"][w] - series["force_ref_index_n"][w]))


def steady_error(series: Series) -> float:
    """Mean |sensed - desired| over the last STEADY_S of the trial."""
    fe = _force_errors(series)
    if fe is None:
        return math.nan
    t, e = fe
    w = t >= t[-1] - STEADY_S
    return float(np.nanmean(np.abs(e[:, w]))) if not np.isnan(e[:, w]).all() else math.nan


def overshoot(series: Series) -> float:
    """The largest force above the reference within OVERSHOOT_WINDOW_S of each tip's contact."""

    def over(t: np.ndarray, e: np.ndarray, t0: float) -> float:
        w = (t >= t0) & (t <= t0 + OVERSHOOT_WINDOW_S)
        return max(0.0, float(np.nanmax(e[w])))

    return _per_tip_after_contact(series, over)


# Seed 000 Table 1 calibrated "the whole structure made of fingertip-sensor-cap" against a
# load cell. In a trial the load cell is the contact's true normal force: the sensed voltage
# (eq. 11 of the sensed force, exact between the threshold and the range) against eq. 11 of the
# true force, from FIT_AFTER_S after the release on. One trial's 1.5-7 N do not identify eq.
# 11's four constants, so its form is held and a gain and an offset are fitted: S_m is the
# gain times eq. 11's S_m, the RMSE the residual's.
FIT_AFTER_S = 0.5


def table1_fit(series: Series, result: dict[str, Any], tip: int) -> tuple[float, float] | None:
    """(S_m, RMSE) of one sensed fingertip's voltage against its true force (V/N, V)."""
    t = series["time_s"]
    start = (result.get("release_s") or RELEASE_S) + FIT_AFTER_S
    sensed = series[f"force_{SENSED[tip]}_n"]
    true = series[f"true_normal_{SENSED[tip]}_n"]
    fsr = FsrParams()
    w = (t >= start) & (sensed > fsr.threshold_n) & (sensed < fsr.range_n) & (true > 0.0)
    if w.sum() < 2:
        return None
    cal: FsrCalibration = TABLE1[tip]
    v_true = np.array([cal.voltage(float(f)) for f in true[w]])
    v_sensed = np.array([cal.voltage(float(f)) for f in sensed[w]])
    design = np.column_stack([v_true, np.ones_like(v_true)])
    (gain, offset), *_ = np.linalg.lstsq(design, v_sensed, rcond=None)
    residual = v_sensed - (gain * v_true + offset)
    return float(gain * cal.sensitivity()), float(np.sqrt(np.mean(residual**2)))


# Seed 001 Fig. 9: the object position alpha_o tracking its sine reference. Read from the
# law's trace once the high level has run a while (its first TRACK_AFTER_S are the pull from
# where the grasp formed to the sine).
TRACK_AFTER_S = 1.0


def _tracking(series: Series) -> tuple[np.ndarray, np.ndarray] | None:
    """(alpha_ref, alpha_o) over the trace from TRACK_AFTER_S after the high level engaged
    (the law's engaged_s), rad."""
    t, engaged = series.get("law.time_s"), series.get("law.engaged_s")
    if t is None or engaged is None or not np.isfinite(engaged).any():
        return None
    start = float(engaged[np.isfinite(engaged)][0]) + TRACK_AFTER_S
    ref, alpha = series["law.alpha_ref_rad"], series["law.alpha_o_rad"]
    w = (t >= start) & np.isfinite(ref) & np.isfinite(alpha)
    return (ref[w], alpha[w]) if w.sum() > 1 else None


def tracking_rms_deg(series: Series) -> float:
    fit = _tracking(series)
    return (
        math.nan if fit is None else math.degrees(float(np.sqrt(np.mean((fit[0] - fit[1]) ** 2))))
    )


def tracking_gain(series: Series) -> float:
    """alpha_o's part in phase with the reference's swing, over the swing: 1 tracks it."""
    fit = _tracking(series)
    if fit is None:
        return math.nan
    ref, alpha = fit[0] - fit[0].mean(), fit[1] - fit[1].mean()
    swing = float(np.dot(ref, ref))
    return float(np.dot(alpha, ref)) / swing if swing > 0.0 else math.nan


def law_at(series: Series, result: dict[str, Any], key: str, first: bool) -> float:
    """An entry of the law's state at the release (the grasp formed, the adaptation starts)
    or at the end."""
    col = series.get(f"law.{key}")
    if col is None:
        return math.nan
    t = series["law.time_s"]
    after = t >= (result.get("release_s") or RELEASE_S) if first else np.ones(len(t), bool)
    ok = np.flatnonzero(~np.isnan(col) & after)
    return float(col[ok[0] if first else ok[-1]]) if ok.size else math.nan


def plant_fit(series: Series, result: dict[str, Any]) -> FirstOrder | None:
    """Seed 001 eq. 5 fitted to the index fingertip's sensed force after the trial's drive
    step (app.batch.identify), at its time shifted with the release."""
    spec = result.get("spec") or {}
    step = float(spec.get("drive_step_m") or 0.0)
    if step == 0.0:
        return None
    at = float(spec["drive_step_at_s"]) + (result.get("release_s") or RELEASE_S) - RELEASE_S
    return fit_step(series["time_s"], series["force_index_n"], at, step)


def ramp_done(series: Series) -> float:
    """The first time the hybrid law's reference ramp reached 1 (the law trace)."""
    t, ramp = series.get("law.time_s"), series.get("law.ramp")
    if t is None or ramp is None:
        return math.nan
    done = np.flatnonzero(ramp >= 1.0)
    return float(t[done[0]]) if done.size else math.nan


def force_sum_end(series: Series) -> float:
    t = series["time_s"]
    w = t >= t[-1] - STEADY_S
    total = sum(series[f"force_{tip}_n"][w] for tip in SENSED)
    return float(np.mean(total))
