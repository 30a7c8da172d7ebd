"""PIBB, seed 000 eqs. 1-4: sample K parameter sets around the mean, test them, and move the
mean to their soft-max weighted average."""

from __future__ import annotations

import math

import numpy as np

from grasplab.core.register import Uses, declare, paper

EXPLORATION_VARIANCE = 0.1  # eq. 1's diagonal covariance sigma ("elements 0.1")
# Eq. 1's sigma, read in each parameter's own unit (raw, the paper's words) or on the
# parameters normalised to their search box (the boxes run from 0.5 Hz to 2 pi rad, so raw
# explores a phase by 5 % of its range and the frequency by 63 %). Scanned on the cup and the
# three cylinders (README, "PIBB"): normalised explores so widely that the period's mean cost
# does not fall on the 2 cm cylinder within the paper's 50 periods (18.0 -> 17.9) and rises
# again on the cup (4.4 at period 30, 12.4 at 50), where the paper's "training was always
# successful"; raw falls on each.
SPACES = ("raw", "normalised")
EXPLORATION_SPACE = declare(
    "learning.exploration_space",
    "raw",
    "",
    paper("seed 000 eq. 1: 'a diagonal covariance matrix with elements 0.1', no scaling"),
    uses=Uses(kinds=("learning",)),
    scan=SPACES,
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
    space: str = EXPLORATION_SPACE,
) -> np.ndarray:
    """Eq. 1: K sets mu_k ~ N(mu, sigma) with sigma = variance I, in each parameter's own
    unit (space "raw") or on the parameters normalised to their search box [lo, hi]
    ("normalised"), kept inside the box (a sample beyond a bound is clipped to it).
    Shape (k, n)."""
    if space not in SPACES:
        raise ValueError(f"learning.exploration_space: {space!r}; allowed: {', '.join(SPACES)}")
    box = np.asarray(hi, dtype=float) - np.asarray(lo, dtype=float)
    width = box if space == "normalised" else np.ones_like(box)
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
