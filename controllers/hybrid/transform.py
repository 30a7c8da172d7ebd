"""Seed 002's transformed space x = T q (eq. 1) and its errors (eq. 2), as plain functions."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from grasplab.core.signals import INDEX, MIDDLE, THUMB_AA, THUMB_FE

# q of seed 002 Sec. V-B, in the paper's order: q1 thumb base rotation, q2 and q3 the two
# fingers opposing the thumb (the paper's "index" and "ring finger"; here index and middle,
# the sensed ones), q4 the thumb's tendon. The position part of q is the inner loop's slider
# setpoints (see HybridController), the force part the FSR readings of the same fingers.
Q_DRIVES = (THUMB_AA, INDEX, MIDDLE, THUMB_FE)
# Sensed fingertip (controllers.interface.SENSED_NAMES order) of each q entry; the thumb base
# has no force sensor.
Q_SENSED = (None, 1, 2, 0)
# Rows of T. Only FORCE_ROW is force controlled (S_f of eq. 2: "one force controller and
# three position controllers"); S_x = I - S_f.
AA_ROW, FORCE_ROW, RATIO_ROW, DIFF_ROW = range(4)
PAPER_RATIO = 1.5  # seed 002 eq. 1: "the two opposing fingers' average position = 3/2 thumb"
RATIO_LIMITS = (0.1, 50.0)  # keeps T well conditioned when a hand-over ratio is extreme

STATES = ("closing", "hybrid", "retraction")
# The law's functions take arrays or plain lists (scalar Python in the 2 kHz loop: numpy's
# per-call cost on 4-element arrays was most of the step) and return lists.
Vector = Sequence[float] | np.ndarray
Matrix = Sequence[Sequence[float]] | np.ndarray
ACTIONS = ("release",)


def transform(ratio: float, index_active: bool = True, middle_active: bool = True) -> np.ndarray:
    """T of seed 002 eq. 1 for this hand, q = (thumb A/A, index, middle, thumb F/E).

    Rows: thumb rotation position; the sum of the active fingertip forces; the opposing
    fingers' mean closure over ratio minus the thumb's ("the fingers close ratio times the
    thumb"; ratio 3/2 gives the paper's row (0, 1/3, 1/3, -1)); index minus middle. A
    bi-digital grasp has one opposing finger: the mean is that finger alone and the last row
    holds the unused finger's position instead of the difference, so that T stays invertible.

    Raises:
        ValueError: ratio not positive, or no opposing finger active.
    """
    if not ratio > 0.0:
        raise ValueError(f"ratio: {ratio!r} must be > 0")
    n = int(index_active) + int(middle_active)
    if n == 0:
        raise ValueError("transform: needs the index or the middle finger active")
    w_i, w_m = float(index_active) / n, float(middle_active) / n
    if index_active and middle_active:
        diff = (0.0, 1.0, -1.0, 0.0)
    elif index_active:
        diff = (0.0, 0.0, 1.0, 0.0)
    else:
        diff = (0.0, 1.0, 0.0, 0.0)
    return np.array(
        [
            (1.0, 0.0, 0.0, 0.0),
            (0.0, float(index_active), float(middle_active), 1.0),
            (0.0, w_i / ratio, w_m / ratio, -1.0),
            diff,
        ]
    )


def transformed(t_mat: Matrix, q: Vector, f: Vector) -> list[float]:
    """x = T q (eq. 1) on the position rows and T f on the force row (eq. 2's T f_act)."""
    return [_dot(row, f if i == FORCE_ROW else q) for i, row in enumerate(t_mat)]


def errors(t_mat: Matrix, x_ref: Vector, q: Vector, f: Vector) -> list[float]:
    """Eq. 2: e = S_x (x_des - T q_act) + S_f (f_des - T f_act)."""
    return [r - x for r, x in zip(x_ref, transformed(t_mat, q, f), strict=True)]


def joint_command(t_mat: Matrix, gains: Vector, e: Vector) -> list[float]:
    """u_q = T^T D e (seed 002 Sec. V-B), D = diag(gains): the proportional law u_x = D e
    mapped back to q space by the transpose."""
    u0, u1, u2, u3 = (gains[i] * e[i] for i in range(4))
    r0, r1, r2, r3 = t_mat
    return [float(r0[j] * u0 + r1[j] * u1 + r2[j] * u2 + r3[j] * u3) for j in range(4)]


def _dot(a: Vector, b: Vector) -> float:
    """Four-element dot product, unrolled (it runs several times a tick)."""
    return float(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
