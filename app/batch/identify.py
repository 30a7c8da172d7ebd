"""Seed 001 sec. II-B: the fingertip force plant identified from input steps, and the finger
force PID computed over all the identified models.

The paper placed the index fingertip in constant contact with an object, applied steps of
the motor voltage, fitted each response with a first-order model G_i(s) = K_i / (tau_i s + 1)
(eq. 5), 32 of them over "the initial tactile values, the height of the voltage step and the
object used", and computed one PID "that is stable in all working conditions" from all of
them with MATLAB's Robust Control Toolbox. On the slider hand the force PID's output is a
slider correction (controllers.hierarchical), so the plant's input here is a step of the
index slider's reference (app.rig.DriveStep) and K is in N/m.

The fit adds a dead time to eq. 5 (the FSR under its cap answers about 5 ms late) and the
robust tuning adds the hold of the law's 50 Hz tactile sampling to it: a first-order plant
without delay is stable under any PI and would bound nothing. The PI is SIMC's (Skogestad
2003, "Simple analytic rules for model reduction and PID controller tuning", J. Process
Control 13: K_c = tau / (K (tau_c + theta)), tau_I = min(tau, 4 (tau_c + theta)), tau_c =
theta for tight control) taken on every model, then the least gain and the least integral
gain of all: a PI no faster than any model's own SIMC tuning. Its gain and phase margins on
every model are computed with python-control and reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit

from grasplab.core.register import Uses, assumed, declare, paper

# The conditions of the identification (seed 001: "varying the initial tactile values, the
# height of the voltage step and the object used", 32 models; the paper names none of them).
# The object is the cup held fixed, its wall's give spanning rigid to soft (sim.objects.Wall):
# the tuning objects differ from Fig. 8's, as the paper's did.
WALLS_N_PER_M = declare(
    "identify.walls",
    (20_000.0, 1000.0, 500.0, 200.0),
    "N/m",
    assumed(
        "seed 001 varies 'the object used' for 'different degrees of softness' without naming "
        "them: the cup's wall from rigid (20 N/mm) to soft (0.2 N/mm), not Fig. 8's objects"
    ),
    uses=Uses(("cup",), when=("identify",)),
)
START_FORCES_N = declare(
    "identify.start_forces",
    (1.0, 3.0),
    "N",
    assumed("seed 001 varies 'the initial tactile values': a light and a firm press"),
    uses=Uses(when=("identify",)),
)
STEPS_M = declare(
    "identify.steps",
    (0.0004, 0.0008, -0.0004, -0.0008),
    "m",
    assumed(
        "seed 001 steps the voltage up and down by unstated heights: 4 and 8 encoder counts "
        "of the index slider, up and down, none losing the contact"
    ),
    uses=Uses(when=("identify",)),
)
FIT_WINDOW_S = declare(
    "identify.fit_window",
    0.5,
    "s",
    assumed(
        "the fit spans the step response (settled in about 0.1 s) and stops before the "
        "slow relaxation of the held press (about 0.1 N/s) weighs on it"
    ),
    uses=Uses(when=("identify",)),
)
MODELS = declare(
    "identify.models",
    32,
    "",
    paper("seed 001 sec. II-B: 'a set of 32 first order G_i(s) systems'"),
    uses=Uses(when=("identify",)),
)
BEFORE_S = 0.1  # the level before the step: its mean over this window


@dataclass(frozen=True)
class FirstOrder:
    """eq. 5 with a dead time: K e^(-delay s) / (tau s + 1).

    Attributes:
        gain: K, the force per slider travel, N/m.
        tau_s: tau_p, s.
        delay_s: the dead time, s.
        rmse_n: the fit's residual, N.
    """

    gain: float
    tau_s: float
    delay_s: float
    rmse_n: float


def _response(t: np.ndarray, gain: float, tau: float, delay: float) -> np.ndarray:
    """The unit-step response of K e^(-delay s) / (tau s + 1) at times t after the step."""
    after = np.clip(t - delay, 0.0, None)
    return gain * (1.0 - np.exp(-after / tau))


def fit_step(
    t: np.ndarray, y: np.ndarray, at_s: float, step: float, window_s: float = FIT_WINDOW_S
) -> FirstOrder | None:
    """Fit eq. 5 (with a dead time) to the response y(t) of a step of `step` at at_s.

    Returns None where the record does not cover the step (nothing before it, or too
    little after it)."""
    before = (t >= at_s - BEFORE_S) & (t < at_s)
    after = (t >= at_s) & (t <= at_s + window_s)
    if before.sum() < 2 or after.sum() < 10 or step == 0.0:
        return None
    y0 = float(np.mean(y[before]))
    ts, dy = t[after] - at_s, (y[after] - y0) / step
    end = float(np.mean(dy[-max(len(dy) // 10, 1) :]))
    reached = np.flatnonzero(np.abs(dy) >= 0.632 * abs(end))
    tau0 = max(float(ts[reached[0]]) if reached.size else window_s / 5, 1e-3)
    try:
        (gain, tau, delay), _ = curve_fit(
            _response,
            ts,
            dy,
            p0=(end, tau0, 0.0),
            bounds=((-np.inf, 1e-4, 0.0), (np.inf, 10.0, 0.5 * window_s)),
        )
    except RuntimeError:  # no convergence
        return None
    rmse = float(np.sqrt(np.mean((dy - _response(ts, gain, tau, delay)) ** 2))) * abs(step)
    return FirstOrder(float(gain), float(tau), float(delay), rmse)


@dataclass(frozen=True)
class RobustPi:
    """A PI computed over a set of plants, with its margins on each.

    Attributes:
        kp: proportional gain (m/N for the force plant).
        ki: integral gain (m/(N s)).
        hold_s: the sampling hold added to each model's dead time, s.
        gain_margins: per model, the gain margin (inf: none).
        phase_margins_deg: per model, the phase margin, degrees.
    """

    kp: float
    ki: float
    hold_s: float
    gain_margins: tuple[float, ...]
    phase_margins_deg: tuple[float, ...]


def simc_pi(model: FirstOrder, hold_s: float) -> tuple[float, float]:
    """SIMC's PI (Skogestad 2003, tau_c = theta) of one model with the hold added to its
    dead time: (K_c, K_c / tau_I)."""
    theta = model.delay_s + hold_s
    kc = model.tau_s / (model.gain * 2.0 * theta)
    tau_i = min(model.tau_s, 8.0 * theta)
    return kc, kc / tau_i


def margins(model: FirstOrder, kp: float, ki: float, hold_s: float) -> tuple[float, float]:
    """(gain margin, phase margin in degrees) of the PI kp + ki/s on the model with the hold
    added to its dead time, the dead time as a 5th-order Pade approximant (python-control)."""
    import control

    theta = model.delay_s + hold_s
    num, den = control.pade(theta, 5)
    plant = control.tf([model.gain], [model.tau_s, 1.0]) * control.tf(num, den)
    loop = control.tf([kp, ki], [1.0, 0.0]) * plant
    gm, pm, _, _ = control.margin(loop)
    return float(gm), float(pm)


def robust_pi(models: list[FirstOrder], hold_s: float) -> RobustPi:
    """The PI no faster than any model's own SIMC tuning: the least K_c and the least
    integral gain of all the models', and its margins on every model."""
    if not models or any(m.gain <= 0.0 for m in models):
        raise ValueError("robust_pi: needs models with positive gains")
    tunings = [simc_pi(m, hold_s) for m in models]
    kp = min(k for k, _ in tunings)
    ki = min(i for _, i in tunings)
    found = [margins(m, kp, ki, hold_s) for m in models]
    return RobustPi(kp, ki, hold_s, tuple(g for g, _ in found), tuple(p for _, p in found))


def hold_delay_s(rate_hz: float) -> float:
    """The mean delay of a sample-and-hold at rate_hz: half a sample (0 for every tick)."""
    return 0.5 / rate_hz if rate_hz > 0.0 else 0.0


def significant(x: float, digits: int = 2) -> float:
    """x rounded to `digits` significant digits (how the identified gains are shipped)."""
    if x == 0.0 or not math.isfinite(x):
        return x
    return round(x, digits - 1 - math.floor(math.log10(abs(x))))
