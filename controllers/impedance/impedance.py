"""Seed 003's impedance layer, eqs. 2-16: position-based impedance in free space,
force-tracking impedance in contact (k_e estimate, eqs. 8-10), the adaptive w(t) of eq. 16."""

from __future__ import annotations

import math

# On the slider axis flexion is positive: the paper's penetration theta_e - theta is our
# x - x_e, and its force error tau_e - tau_r enters with the opposite sign, as f_r - f.


def equivalent_stiffness(kt: float, ke: float) -> float:
    """k_eq = (1/k_t + 1/k_e)^-1, eq. 5."""
    return kt * ke / (kt + ke)


def equivalent_stiffness_measured(kt: float, f: float, depth_m: float) -> float:
    """k_eq = k_t tau_e / (k_t (theta_e - theta) + tau_e), eq. 9, from a force f at depth_m."""
    return kt * f / (kt * depth_m + f)


def reference_position(x_e: float, f_r: float, k_eq: float) -> float:
    """theta_r = theta_e - tau_r / k_eq, eqs. 7 and 10: past x_e by f_r / k_eq."""
    return x_e + f_r / k_eq


def impedance_rate(
    x_c: float, x_ref: float, v_ref: float, f: float, w: float, kt: float, bt: float
) -> float:
    """d x_c / dt from the one impedance equation of both modes (eqs. 2, 11, 15):

        b_t (e' - w) + k_t e = -f,   e = x_c - x_ref

    Free space: x_ref is the plan's reference and w = 0, compliant tracking (eq. 2).
    Contact: x_ref = theta_r of eq. 10 (v_ref = 0, as theta_r' = 0 there), which holds f = f_r
    if k_e is right; w of eq. 16 takes up what a wrong or changing k_e leaves (eq. 15; eq. 15
    itself is this equation's k_t -> 0 limit). Then x_c = x_r - f/k_t: the force pushes the
    command back by the finger's own compliance, as in eq. 4.
    """
    return v_ref + w + (-f - kt * (x_c - x_ref)) / bt


def w_update(w: float, force_error_n: float, eta: float, bt: float) -> float:
    """w(t) = w(t - T_s) + eta (tau_e - tau_r)(t - T_s) / b_t, eq. 16, with force_error_n
    = f_r - f on our axis (a force below the reference pushes the finger further in)."""
    return w + eta * force_error_n / bt


class StiffnessEstimator:
    """Environment stiffness k_e from tau_e = k_e (theta_e - theta), eq. 8, for one finger.

    One reading gives k_e = f / d (d = x - x_e), but an 8-bit encoder step is a third of the
    depth of a light grip, so this is the least-squares fit of eq. 8 over a fading memory:
    k_e = sum(f d) / sum(d^2).
    """

    def __init__(self, ke0: float) -> None:
        self.ke0 = ke0
        self.reset()

    def reset(self) -> None:
        self.sum_fd = 0.0
        self.sum_dd = 0.0
        self.ke = self.ke0

    def update(
        self, f: float, depth_m: float, dt: float, tau_s: float, min_depth_m: float, weight: float
    ) -> float:
        """Add one reading with weight in [0, 1] (0: the estimate holds); depths under
        min_depth_m (one encoder count) carry no information."""
        if weight > 0.0 and depth_m >= min_depth_m and f > 0.0:
            lam = math.exp(-weight * dt / tau_s)
            self.sum_fd = lam * self.sum_fd + weight * f * depth_m
            self.sum_dd = lam * self.sum_dd + weight * depth_m * depth_m
            self.ke = self.sum_fd / self.sum_dd
        return self.ke
