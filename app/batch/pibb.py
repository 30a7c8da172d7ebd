"""PIBB, seed 000 eqs. 1-4: sample K parameter sets around the mean, test them, and move the
mean to their soft-max weighted average."""

from __future__ import annotations

import math

import numpy as np

from grasplab.controllers.register import Uses, assumed, declare

EXPLORATION_VARIANCE = 0.1  # eq. 1's diagonal covariance sigma ("elements 0.1")
# Eq. 1's sigma is on the parameters normalised to their search box: the 15 boxes run from
# 0.5 Hz (f) to 2 pi rad (the phases), and one variance of 0.1 in each one's own unit would
# explore a phase by 5 % of its range and the frequency by 63 %.
EXPLORATION_SPACE = declare(
    "learning.exploration_space",
    "normalised",
    "",
    assumed("eq. 1 gives sigma's elements (0.1), not their units: each box scaled to 1"),
    uses=Uses(kinds=("learning",)),
)
# Eq. 3's lambda, in the cost's own unit: seed 000's counters "updated their values at each
# step", so its J counts steps and lambda = 10 is ten steps of one counter. The lab's costs
# are in finger-seconds; app.batch.learning divides them by the control tick before eq. 3.
TEMPERATURE = 10.0


def sample(
    mu: np.ndarray,
    k: int,
    rng: np.random.Generator,
    lo: np.ndarray,
    hi: np.ndarray,
    variance: float = EXPLORATION_VARIANCE,
) -> np.ndarray:
    """Eq. 1: K sets mu_k ~ N(mu, sigma) with sigma = variance I on the parameters normalised
    to their search box [lo, hi] (EXPLORATION_SPACE), kept inside it (a sample beyond a
    bound is clipped to it). Shape (k, n)."""
    width = np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)
    draws = mu + width * rng.normal(0.0, np.sqrt(variance), size=(k, len(mu)))
    clipped: np.ndarray = np.clip(draws, lo, hi)
    return clipped


def weights(costs: np.ndarray | list[float], temperature: float = TEMPERATURE) -> np.ndarray:
    """Eq. 3: p_k = exp(-J_k / lambda) / sum_k exp(-J_k / lambda). (Shifting every cost by
    the least one leaves the ratios unchanged and keeps the exponentials finite.)"""
    # math.exp element by element and a sum in order: numpy's vectorised exp and BLAS take
    # other code paths (and digits) on other CPUs, and a learning run compounds them.
    c = [float(x) for x in costs]
    least = min(c)
    e = [math.exp(-(x - least) / temperature) for x in c]
    total = sum(e)
    return np.array([x / total for x in e])


def update(
    samples: np.ndarray, costs: np.ndarray | list[float], temperature: float = TEMPERATURE
) -> np.ndarray:
    """Eq. 4: the new mean, sum_k p_k mu_k."""
    p = weights(costs, temperature).tolist()
    s = np.asarray(samples, dtype=float)
    new = np.zeros(s.shape[1])
    for pk, mu_k in zip(p, s, strict=True):  # in order, without BLAS's kernel (see weights)
        new += pk * mu_k
    return new
