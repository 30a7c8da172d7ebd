"""A trial's running sums and peaks: seed 000 Table 7's errors over the fingers-only hold, the
peak forces, the object's slip and its detection, in one float array the kernels index by
name (MetricsRecorder.acc)."""

from __future__ import annotations

import math

import numpy as np

from grasplab.core.jit import kernel
from grasplab.core.signals import (
    N_DOA,
    N_SENSED,
    O_DRIVE_ACTIVE,
    O_FORCE,
    O_FORCE_REF,
    O_POS,
    O_REF,
    O_SENSED_ACTIVE,
    O_SLIP,
    THUMB_AA,
    offsets,
)
from grasplab.sim.tick import OBJ_POS, TIP_STRIDE, TIPS, WALL

TRUE_SLIP_SPEED_MPS = 0.002  # pad-relative slip speed that counts as real slip
# ... when it lasts this long: the silicone caps' give lets a pad slide for a few milliseconds
# as a load comes on it (7 ms, 0.03 mm, as the scene lets go of a held highlighter), which
# is not a slip of the grasp.
TRUE_SLIP_HOLD_S = 0.01

# The accumulators, in this order, with their sizes. A time not yet known is NaN.
ACC_FIELDS = (
    ("force_error", 1),  # sum over the hold's ticks of the mean |f_d - f| (Table 7)
    ("position_error", 1),  # ... of the mean |x_ds - x_s| over the grasp's sliders
    ("thumb_aa_error", 1),  # ... of |x_ds - x_s| of the thumb's A/A
    ("tracking_error", 1),  # ... of the mean |target - x_s| over the grasp's sliders
    ("hold_ticks", 1),  # the ticks summed
    ("has_ref", 1),  # 1 once the fingers took the object at ref
    ("ref", 3),  # the object's place where the fingers took it
    ("lost", 2),  # the thumb's and the index's time off the object (sim.failure)
    ("prev_slip", 1),  # 1 while the detector reported slip at the last tick
    ("peak", 1),  # the strongest pad normal force
    ("slip", 1),  # the object's distance from ref
    ("max_slip", 1),
    ("true_onset", 1),  # when the true slip began
    ("events", 1),  # the detector's slip events
    ("detected", 1),  # when the detector first reported slip
    ("failure_x", 1),  # the figure of the failure scored last (sim.failure)
    ("sliding_since", 1),  # when the pads began to slide faster than TRUE_SLIP_SPEED_MPS
    ("peak_wall", 1),  # a giving wall's deepest press
)


# Where each starts: the kernels' names for them (compile-time constants).
(
    FORCE_ERROR,
    POSITION_ERROR,
    THUMB_AA_ERROR,
    TRACKING_ERROR,
    HOLD_TICKS,
    HAS_REF,
    REF,
    LOST,
    PREV_SLIP,
    PEAK,
    SLIP,
    MAX_SLIP,
    TRUE_ONSET,
    EVENTS,
    DETECTED,
    FAILURE_X,
    SLIDING_SINCE,
    PEAK_WALL,
) = offsets(ACC_FIELDS)
ACC_SIZE = sum(n for _, n in ACC_FIELDS)


def new_tally() -> np.ndarray:
    """Accumulators at a trial's start: zero, the times not yet known."""
    acc = np.zeros(ACC_SIZE)
    acc[[TRUE_ONSET, DETECTED, SLIDING_SINCE]] = math.nan
    return acc


@kernel
def track_peaks(acc: np.ndarray, sd: np.ndarray, wall: bool) -> float:
    """The strongest pad normal force this tick (returned) and over the trial; with a giving
    wall (sim.tick.WALL), its plates' deepest press."""
    peak = 0.0
    for k in range(N_SENSED):
        fn = sd[TIPS + k * TIP_STRIDE + 1]
        if fn > peak:
            peak = fn
    if peak > acc[PEAK]:
        acc[PEAK] = peak
    if wall:
        for k in range(N_SENSED):
            x = sd[WALL + k]
            if x > acc[PEAK_WALL]:
                acc[PEAK_WALL] = x
    return peak


@kernel
def take_reference(acc: np.ndarray, sd: np.ndarray) -> None:
    """The object's place at the hold's first tick: where the fingers took it."""
    if acc[HAS_REF] == 0.0:
        acc[HAS_REF] = 1.0
        acc[REF : REF + 3] = sd[OBJ_POS.start : OBJ_POS.stop]


@kernel
def accumulate_errors(
    acc: np.ndarray, obs_f: np.ndarray, obs_b: np.ndarray, target: np.ndarray
) -> None:
    """Seed 000 Table 7 at one tick: |f_d - f| over the grasp's sensed tips (the desired
    force, not slip prevention's raise), |x_ds - x_s| over its sliders (x_ds the high level's
    reference of eq. 10; the thumb A/A hinge on its own, in rad) and the inner loop's
    |target - x_s| over the same sliders."""
    sensed, f_d, f = obs_b[O_SENSED_ACTIVE:], obs_f[O_FORCE_REF:], obs_f[O_FORCE:]
    x_s, x_ds, drives = obs_f[O_POS:], obs_f[O_REF:], obs_b[O_DRIVE_ACTIVE:]
    err, n = 0.0, 0
    for k in range(N_SENSED):
        if sensed[k]:
            err += abs(f_d[k] - f[k])
            n += 1
    if n:
        acc[FORCE_ERROR] += err / n
    pos_err, track_err, n = 0.0, 0.0, 0
    for i in range(N_DOA):
        if drives[i] and i != THUMB_AA:
            pos_err += abs(x_ds[i] - x_s[i])
            track_err += abs(target[i] - x_s[i])
            n += 1
    if n:
        acc[POSITION_ERROR] += pos_err / n
        acc[TRACKING_ERROR] += track_err / n
    acc[THUMB_AA_ERROR] += abs(x_ds[THUMB_AA] - x_s[THUMB_AA])
    acc[HOLD_TICKS] += 1.0


@kernel
def track_slip(acc: np.ndarray, sd: np.ndarray, obs_b: np.ndarray, t: float) -> float:
    """The object's distance from where the fingers took it (returned), its most, and the
    true slip's onset: a sensed pad of the grasp sliding faster than TRUE_SLIP_SPEED_MPS for
    TRUE_SLIP_HOLD_S."""
    pos = sd[OBJ_POS.start : OBJ_POS.stop]
    dx, dy, dz = pos[0] - acc[REF], pos[1] - acc[REF + 1], pos[2] - acc[REF + 2]
    slip = math.sqrt(dx**2 + dy**2 + dz**2)
    acc[SLIP] = slip
    if slip > acc[MAX_SLIP]:
        acc[MAX_SLIP] = slip
    if math.isnan(acc[TRUE_ONSET]):  # no true slip yet
        sensed = obs_b[O_SENSED_ACTIVE:]
        sliding = False
        for k in range(N_SENSED):
            o = TIPS + k * TIP_STRIDE
            speed = math.sqrt(sd[o + 5] ** 2 + sd[o + 6] ** 2) if sd[o] > 0.0 else 0.0
            sliding = sliding or (sensed[k] and speed > TRUE_SLIP_SPEED_MPS)
        if not sliding:
            acc[SLIDING_SINCE] = math.nan
        elif math.isnan(acc[SLIDING_SINCE]):
            acc[SLIDING_SINCE] = t
        if t - acc[SLIDING_SINCE] >= TRUE_SLIP_HOLD_S:  # False while NaN
            acc[TRUE_ONSET] = acc[SLIDING_SINCE]
    return slip


@kernel
def count_detections(acc: np.ndarray, obs_b: np.ndarray, t: float) -> None:
    """The slip detector's events on the grasp's sensed pads (a report after none) and the
    time of its first."""
    sensed = obs_b[O_SENSED_ACTIVE:]
    detected = False
    for k in range(N_SENSED):
        detected = detected or (obs_b[O_SLIP + k] and sensed[k])
    if detected and acc[PREV_SLIP] == 0.0:
        acc[EVENTS] += 1.0
        if math.isnan(acc[DETECTED]):
            acc[DETECTED] = t
    acc[PREV_SLIP] = 1.0 if detected else 0.0
