"""Seed 001's plant identification (sec. II-B, eq. 5) and the PI computed over its models."""

from __future__ import annotations

import math

import numpy as np
import pytest

from grasplab.app.batch.identify import (
    FirstOrder,
    fit_step,
    hold_delay_s,
    margins,
    robust_pi,
    simc_pi,
)
from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.values import VALUES


def _first_order_series(
    gain: float, tau: float, delay: float, step: float, noise: float, seed: int
) -> tuple[np.ndarray, np.ndarray]:
    """A known plant K e^(-delay s) / (tau s + 1) answering a step at 1 s from 2 N, sampled
    at 2 kHz with white noise: what the fit must take apart."""
    t = np.arange(0.0, 2.0, 0.0005)
    after = np.clip(t - 1.0 - delay, 0.0, None)
    y = 2.0 + gain * step * (1.0 - np.exp(-after / tau)) * (t >= 1.0)
    return t, y + np.random.default_rng(seed).normal(0.0, noise, t.size)


@pytest.mark.parametrize(
    ("gain", "tau", "delay", "step"),
    [(1200.0, 0.02, 0.005, 0.0008), (500.0, 0.045, 0.0, -0.0004), (3000.0, 0.01, 0.01, 0.0002)],
)
def test_the_fit_recovers_k_and_tau_of_a_known_first_order_plant(
    gain: float, tau: float, delay: float, step: float
) -> None:
    t, y = _first_order_series(gain, tau, delay, step, noise=0.005, seed=1)
    fit = fit_step(t, y, 1.0, step)
    assert fit is not None
    assert fit.gain == pytest.approx(gain, rel=0.03)
    assert fit.tau_s == pytest.approx(tau, rel=0.1)
    assert fit.delay_s == pytest.approx(delay, abs=0.002)
    assert fit.rmse_n == pytest.approx(0.005, rel=0.2)  # the residual is the noise


def test_the_fit_refuses_a_record_without_the_step() -> None:
    t, y = _first_order_series(1000.0, 0.02, 0.0, 0.001, 0.0, 0)
    assert fit_step(t, y, 5.0, 0.001) is None  # after the record's end
    assert fit_step(t, y, 1.0, 0.0) is None  # no step


def test_the_robust_pi_is_no_faster_than_any_models_own_and_stable_on_all() -> None:
    models = [
        FirstOrder(500.0, 0.045, 0.0, 0.0),
        FirstOrder(1700.0, 0.036, 0.003, 0.0),
        FirstOrder(1300.0, 0.012, 0.006, 0.0),
    ]
    hold = hold_delay_s(50.0)
    assert hold == pytest.approx(0.01)
    pi = robust_pi(models, hold)
    for m, gm, pm in zip(models, pi.gain_margins, pi.phase_margins_deg, strict=True):
        kp, ki = simc_pi(m, hold)
        assert pi.kp <= kp and pi.ki <= ki
        assert gm > 1.0 and pm > 0.0  # the loop is stable on every model
    # The margin is the margin: the PI scaled by 1.5 times the least gain margin
    # destabilises the model that has it, and the loop's phase margin shrinks with the gain.
    worst = int(np.argmin(pi.gain_margins))
    scale = 1.5 * pi.gain_margins[worst]
    gm, pm = margins(models[worst], scale * pi.kp, scale * pi.ki, hold)
    assert gm == pytest.approx(1 / 1.5, rel=0.02) and pm < pi.phase_margins_deg[worst]
    with pytest.raises(ValueError, match="positive gains"):
        robust_pi([FirstOrder(-1.0, 0.01, 0.0, 0.0)], hold)


def test_a_step_of_the_index_slider_raises_its_pressing_force_as_a_first_order_plant() -> None:
    """The identification's trial on the simulated hand: the index reference steps by the
    drive step at its time, and the fitted K is the force rise over the step."""
    step = 0.0008
    spec = TrialSpec(
        object="cup",
        grasp="tri",
        controller="pd",
        start="fixed",
        pushes=0,
        slip=False,
        variability="none",
        force_ref_n=(1.0, 1.0, 1.0),
        drive_step_m=step,
        drive_step_at_s=2.0,
        duration_s=2.6,
    )
    r = run_trial(spec, record=True)
    assert r.series is not None and r.release_s is not None
    t, ref, f = r.series["time_s"], r.series["pos_ref_index"], r.series["force_index_n"]
    at = 2.0 + r.release_s - 1.0
    before, after = ref[(t > at - 0.05) & (t < at)], ref[t > at + 0.01]
    # The PD's target is the reference plus the squeeze its force costs (which moves a
    # little with the tendon's tension): the jump is the step.
    assert after[0] - before[-1] == pytest.approx(step, rel=0.02)
    assert after.max() - after.min() < 0.05 * step
    rise = float(
        np.mean(f[(t > at + 0.3) & (t < at + 0.5)]) - np.mean(f[(t > at - 0.1) & (t < at)])
    )
    assert rise > 0.2  # the index presses harder
    d = r.to_dict()
    k = VALUES["plant_gain_n_per_m"].of_series(r.series, d)  # type: ignore[misc]
    assert k == pytest.approx(rise / step, rel=0.15)
    tau = VALUES["plant_tau_s"].of_series(r.series, d)  # type: ignore[misc]
    assert 0.0 < tau < 0.5 and math.isfinite(tau)
