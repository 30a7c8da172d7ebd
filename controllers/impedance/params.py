"""Seed 003's parameters, and the constants the layers share."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.controllers.pd import SliderPdParams
from grasplab.core.params import param, register_params
from grasplab.core.register import assumed

# Seed 003 gives the laws (eqs. 2-34) and no numbers for them: every gain below is set here.
FUZZY = assumed("seed 003's fuzzy observer has no printed membership functions: set by hand")
TSM = assumed("seed 003 prints no c, beta or delta: tuned for 0.5 ms ticks and an 8-bit encoder")
PRIOR = assumed("seed 003 prints no initial estimates: of the drive model's order, T_c from 0")
ADAPT = assumed(
    "seed 003 prints no eta_1-eta_4: each estimate settles within about a second of motion"
)

# Projection bounds of a-hat and b-hat as multiples of their initial values, a standard
# addition to eqs. 31-34 (projection onto a range that holds the true value never raises the
# Lyapunov function). Without it the laws drift under what eq. 20 leaves out (the 40 Hz
# velocity filter, stiction, the encoder steps), and b-hat scales the loop gain (beta_per_s).
A_HAT_RANGE = (1.25, 0.0)
B_HAT_RANGE = (0.5, 2.0)
ENCODER_COUNTS = 255  # the IH2's 8-bit slider reading: one count is drive_max / 255
SETTLED = 0.9  # 'firm' and 'still' together this much: the contact has loaded, k_e holds
LOST_CONTACT_S = 0.05  # a contact without any force reading this long has ended
SPEED_TAU_S = 0.02  # low-pass of the motion cue: one encoder step is a 0.2 m/s spike
ACC_TAU_S = 0.005  # low-pass of the reference acceleration of u_c (eq. 30's r'')


@dataclass(frozen=True)
class ImpedanceParams(SliderPdParams):
    # Impedance layer, eqs. 2-16, in slider form: fingertip force (N) against slider metres.
    kt_n_per_m: float = param(
        3000.0,
        lo=100.0,
        hi=1e5,
        unit="N/m",
        doc="k_t, stiffness (eq. 2)",
        label="stiffness k_t",
        source=assumed(
            "seed 003 prints no k_t: the fingertip's own 3 N/mm, so the impedance neither fights "
            "nor lags the contact"
        ),
    )
    bt_ns_per_m: float = param(
        150.0,
        lo=1.0,
        hi=1e4,
        unit="N s/m",
        doc="b_t, damping (eq. 2)",
        label="damping b_t",
        source=assumed(
            "b_t / k_t = 50 ms, the time constant eq. 12 gives the force error; no paper value"
        ),
    )
    eta_w: float = param(
        0.01,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="eta, gain of w(t) (eq. 16)",
        label="adaptation gain eta of w(t)",
        source=assumed(
            "seed 003 prints no eta of eq. 16: w(t) gains a hundredth of the force error over b_t "
            "a tick"
        ),
    )
    w_common: float = param(
        1.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="share of the grasp's mean force error in w(t) (0: each finger's own, as seed 003)",
        label="mean-error share of w(t)",
        source=assumed(
            "this project's impedance law: w(t) on the grasp's mean error (the seed003 preset "
            "sets the paper's 0)"
        ),
    )
    approach_m: float = param(
        0.001,
        lo=0.0,
        hi=0.005,
        unit="m",
        doc="free-space reference past the touch point",
        label="free-space reach past touch",
        source=assumed("1 mm past the planned touch, as the pd law's closure offset"),
    )
    ke0_n_per_m: float = param(
        1500.0,
        lo=100.0,
        hi=1e5,
        unit="N/m",
        doc="prior environment stiffness k_e (eq. 8)",
        label="prior environment stiffness k_e",
        source=assumed(
            "half the fingertip stiffness: a soft prior that eq. 8's fit replaces as the contact "
            "loads"
        ),
    )
    ke_tau_s: float = param(
        0.05,
        lo=0.001,
        hi=5.0,
        unit="s",
        doc="memory of the k_e fit while loading (eq. 8)",
        label="memory of the k_e fit",
        source=assumed("50 ms of memory, a few force-sensor lags"),
    )
    # Fuzzy mode observer: force relative to its reference, slider speed.
    rho_light: float = param(
        0.3,
        lo=0.01,
        hi=1.0,
        unit="",
        doc="f/f_r that is fully 'light'",
        label="force ratio fully 'light'",
        source=FUZZY,
    )
    rho_firm: float = param(
        0.7,
        lo=0.02,
        hi=2.0,
        unit="",
        doc="f/f_r from which it is 'firm'",
        label="force ratio fully 'firm'",
        source=FUZZY,
    )
    v_still_mps: float = param(
        0.005,
        lo=0.0,
        hi=0.1,
        unit="m/s",
        doc="slider speed under which the drive is 'still'",
        label="speed under which 'still'",
        source=FUZZY,
    )
    v_moving_mps: float = param(
        0.02,
        lo=0.001,
        hi=0.2,
        unit="m/s",
        doc="slider speed over which it is 'moving'",
        label="speed over which 'moving'",
        source=FUZZY,
    )
    # Adaptive terminal sliding mode position loop, eqs. 21-34, tuned for 0.5 ms ticks and an
    # 8-bit encoder (one count, 0.098 mm, moves s = c e^(3/5) by about 0.03 m/s):
    # - c = 8: eq. 22 gives t_s = p/(c (p-q)) |e0|^(2/5) = 20 ms for a 1 mm error.
    # - delta = 0.03 m/s: the layer holds errors under a count, which the encoder cannot
    #   resolve, so eqs. 31-34 do not integrate its steps; T_fm-hat sat(s/delta) is then
    #   about the PD's 20 N per count inside it.
    # - beta = 1500/s: b-hat beta is the force per unit of s outside the layer; from about
    #   7500 N s/m on, the slider chatters against the 40 Hz velocity filter (measured), and
    #   b-hat's projection (at most 2 b_0) keeps it under 3000.
    c_tsm: float = param(
        8.0,
        lo=0.01,
        hi=1000.0,
        unit="m^(1-q/p)/s",
        doc="c, sliding surface gain (eq. 21)",
        label="sliding surface gain c",
        source=TSM,
    )
    p_tsm: float = param(
        5.0,
        lo=1.0,
        hi=15.0,
        unit="",
        doc="p, odd, q < p (eq. 21)",
        label="surface exponent p",
        source=assumed("the smallest odd pair with q < p < 2q that eq. 21 allows: p = 5, q = 3"),
    )
    q_tsm: float = param(
        3.0,
        lo=1.0,
        hi=15.0,
        unit="",
        doc="q, odd, q < p (eq. 21)",
        label="surface exponent q",
        source=assumed("the smallest odd pair with q < p < 2q that eq. 21 allows: p = 5, q = 3"),
    )
    beta_per_s: float = param(
        1500.0,
        lo=0.0,
        hi=1e5,
        unit="1/s",
        doc="beta of u_c (eq. 30)",
        label="reaching gain beta",
        source=TSM,
    )
    delta_mps: float = param(
        0.03,
        lo=1e-4,
        hi=1.0,
        unit="m/s",
        doc="delta, boundary layer of s (eq. 25)",
        label="boundary layer delta",
        source=TSM,
    )
    v_eps_mps: float = param(
        0.005,
        lo=1e-5,
        hi=0.1,
        unit="m/s",
        doc="speed that saturates sgn(x') (eqs. 24, 33)",
        label="speed that saturates sgn",
        source=assumed(
            "a quarter of the boundary layer: sgn(x') of eqs. 24 and 33 saturated under an "
            "encoder step's noise"
        ),
    )
    a0_ns_per_m: float = param(
        -2000.0,
        lo=-1e4,
        hi=0.0,
        unit="N s/m",
        doc="initial a-hat, drive damping (eq. 20)",
        label="initial a-hat",
        source=PRIOR,
    )
    b0_kg: float = param(
        1.0,
        lo=0.01,
        hi=20.0,
        unit="kg",
        doc="initial b-hat, drive mass",
        label="initial b-hat",
        source=PRIOR,
    )
    tc0_n: float = param(
        0.0,
        lo=0.0,
        hi=200.0,
        unit="N",
        doc="initial T_c-hat (eq. 19)",
        label="initial T_c-hat",
        source=PRIOR,
    )
    tfm0_n: float = param(
        20.0,
        lo=0.0,
        hi=200.0,
        unit="N",
        doc="initial T_fm-hat: eq. 23's bound T_s - T_c",
        label="initial T_fm-hat",
        source=PRIOR,
    )
    eta1: float = param(
        1e6,
        lo=0.0,
        hi=1e9,
        unit="N s^2/m^3",
        doc="eta_1 of a-hat (eq. 31)",
        label="adaptation gain eta_1 of a-hat",
        source=ADAPT,
    )
    eta2: float = param(
        1.0,
        lo=0.0,
        hi=1e4,
        unit="kg s^2/m^2",
        doc="eta_2 of b-hat (eq. 32)",
        label="adaptation gain eta_2 of b-hat",
        source=ADAPT,
    )
    eta3: float = param(
        5e4,
        lo=0.0,
        hi=1e6,
        unit="N/m",
        doc="eta_3 of T_c-hat (eq. 33)",
        label="adaptation gain eta_3 of T_c-hat",
        source=ADAPT,
    )
    eta4: float = param(
        200.0,
        lo=0.0,
        hi=1e6,
        unit="N/m",
        doc="eta_4 of T_fm-hat (eq. 34)",
        label="adaptation gain eta_4 of T_fm-hat",
        source=ADAPT,
    )
    t_max_n: float = param(
        60.0,
        lo=1.0,
        hi=250.0,
        unit="N",
        doc="projection bound of T_c-hat and T_fm-hat",
        label="bound of T_c-hat and T_fm-hat",
        source=assumed("the drive model's 60 N of stiction bounds the friction estimates"),
    )
    u_max_n: float = param(
        120.0,
        lo=1.0,
        hi=250.0,
        unit="N",
        doc="motor force limit",
        label="motor force limit",
        source=assumed("the drive model's 120 N force limit (sim.hand: hand.motor_force_max)"),
    )
    # Plain PD for the drives without a fingertip sensor (ring/little, thumb A/A).


register_params("impedance", ImpedanceParams, laws=("impedance",), skip=SliderPdParams)
