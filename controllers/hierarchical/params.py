"""Seed 001's hierarchical law: its parameters."""

from __future__ import annotations

import math
from dataclasses import dataclass

from grasplab.controllers.interface import integral_deadband, tactile_rate_param
from grasplab.controllers.pd import SliderPdParams
from grasplab.core.params import param, register_params, switch
from grasplab.core.register import assumed, paper

# Seed 001 computes its finger PIDs robustly over 32 identified plants (eq. 5) and its
# object-position PID (Fig. 6) by hand, and prints no gains: the defaults are set by hand;
# grasplab identify computes the robust ones (preset seed001-identified).
HAND_SET = assumed(
    "seed 001 prints no gains: set by hand as the parallel law's lab gains (k_fp K = 1.2 at "
    "3 N/mm); the PI computed over 32 identified plants (eq. 5) is preset seed001-identified"
)
OBJECT_PID = assumed("seed 001 Fig. 6 prints no gains: set by hand to settle alpha_o in about 1 s")


@dataclass(frozen=True)
class HierarchicalParams(SliderPdParams):
    kfp_m_per_n: float = param(
        4e-4,
        lo=0.0,
        hi=0.02,
        unit="m/N",
        doc="finger force PID, proportional (Fig. 3)",
        label="finger force PID, P gain",
        source=HAND_SET,
    )
    kfi_m_per_ns: float = param(
        0.02,
        lo=0.0,
        hi=0.5,
        unit="m/(N s)",
        doc="finger force PID, integral (Fig. 3)",
        label="finger force PID, I gain",
        source=HAND_SET,
    )
    kfd_ms_per_n: float = param(
        0.0,
        lo=0.0,
        hi=1e-3,
        unit="m s/N",
        doc="finger force PID, derivative on the reading",
        label="finger force PID, D gain",
        source=assumed(
            "a PI: seed 001 prints no gains, and a derivative on the tactile reading amplifies "
            "its noise"
        ),
    )
    force_filter_s: float = param(
        0.01,
        lo=0.0,
        hi=0.2,
        unit="s",
        doc="time constant of the force derivative's filter",
        label="force derivative filter",
        source=assumed("16 Hz, under the FSR and cap lag; acts only with a derivative gain"),
    )
    integral_common: float = param(
        0.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="share of each force integral fed by the grip error g* - g instead of the "
        "finger's own error once the high-level loop runs (0: seed 001's per-finger "
        "PIDs; before, always 1)",
        label="integral share of g* - g",
        source=paper("seed 001 Fig. 3: one PID per finger on its own tactile error"),
    )
    integral_deadband_n: float = integral_deadband()
    xf_max_m: float = param(
        0.008,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="limit of each force PID's slider correction",
        label="limit of force PID correction",
        source=assumed(
            "bounds nothing in seed 001: a third of the slider travel, as the parallel law's"
        ),
    )
    kap_n_per_rad: float = param(
        20.0,
        lo=0.0,
        hi=500.0,
        unit="N/rad",
        doc="object-position PID on u (eq. 6), proportional",
        label="object-position PID, P gain",
        source=OBJECT_PID,
    )
    kai_n_per_rad_s: float = param(
        40.0,
        lo=0.0,
        hi=2000.0,
        unit="N/(rad s)",
        doc="object-position PID, integral",
        label="object-position PID, I gain",
        source=OBJECT_PID,
    )
    kad_ns_per_rad: float = param(
        0.0,
        lo=0.0,
        hi=50.0,
        unit="N s/rad",
        doc="object-position PID, derivative on alpha_o",
        label="object-position PID, D gain",
        source=assumed(
            "a PI on alpha_o: Fig. 6 prints no gains, and the derivative of alpha_o is noisy"
        ),
    )
    alpha_filter_s: float = param(
        0.02,
        lo=0.0,
        hi=0.5,
        unit="s",
        doc="time constant of alpha_o's derivative filter",
        label="alpha_o derivative filter",
        source=assumed("8 Hz; acts only with a derivative gain"),
    )
    tactile_rate_hz: float = tactile_rate_param()
    grip_n: float = param(
        0.0,
        lo=0.0,
        hi=20.0,
        unit="N",
        doc="g*, requested grip strength; 0: eq. 4 of the grasp's force references",
        label="grip strength g*",
        source=assumed(
            "0 takes eq. 4 of the grasp's own references; Fig. 10's targets are set by its "
            "experiment"
        ),
    )
    alpha_ref_rad: float = param(
        0.0,
        lo=0.0,
        hi=math.pi,
        unit="rad",
        doc="alpha_o^r, object position reference; 0: where the object is when the "
        "high-level loop starts",
        label="object position reference alpha_o^r",
        source=assumed("hold the object where the grasp put it; the experiments shift it"),
    )
    alpha_shift_rad: float = param(
        0.0,
        lo=-0.5,
        hi=0.5,
        unit="rad",
        doc="added to alpha_o^r (start poses of experiments)",
        label="shift of alpha_o^r",
        source=assumed("no shift; seed001-fig10 and fig11 set their start poses"),
    )
    sine_amp_rad: float = param(
        0.0,
        lo=0.0,
        hi=0.5,
        unit="rad",
        doc="sine on alpha_o^r, amplitude (Fig. 9: 10 deg)",
        label="sine amplitude on alpha_o^r",
        source=assumed("off: only Fig. 9 runs a sine (10 deg)"),
    )
    sine_period_s: float = param(
        4.0,
        lo=0.2,
        hi=60.0,
        unit="s",
        doc="sine on alpha_o^r, period (Fig. 9: 4 s)",
        label="sine period on alpha_o^r",
        source=paper("seed 001 Fig. 9: a period of 4 s"),
    )
    hl_start_s: float = param(
        1.0,
        lo=0.0,
        hi=30.0,
        unit="s",
        doc="when the high-level loop starts (the lab's scene holds the object until 1 s)",
        label="high-level loop start",
        source=assumed(
            "the lab's scene holds the object until 1 s; the loop starts once it bears the load"
        ),
    )
    f_min_n: float = param(
        0.3,
        lo=0.0,
        hi=5.0,
        unit="N",
        doc="least fingertip reference (FSR floor: 0.2 N)",
        label="least fingertip reference f^r",
        source=assumed(
            "over the 0.2 N floor of seed 000's FSR, so that no finger is asked to let go"
        ),
    )
    use_pose_model: bool = switch(
        True,
        doc="steer alpha_o and thumb A/A to the pose GMM's R*",
        label="steer to the pose GMM's R*",
        source=paper("seed 001 sec. III-C: the GMM's R* (eq. 9) steers the pose"),
    )
    trust_sigma: float = param(
        3.0,
        lo=0.0,
        hi=100.0,
        unit="",
        doc="steer to R* only while L lies within this many standard deviations of the "
        "demonstrations",
        label="GMM trust radius on L, in sigmas",
        source=assumed(
            "3 standard deviations of the demonstrations; seed 001 does not say when R* is trusted"
        ),
    )
    ref_rate_rad_s: float = param(
        0.1,
        lo=0.0,
        hi=10.0,
        unit="rad/s",
        doc="rate at which alpha_o^r (before the sine) and the thumb A/A target move to a new "
        "goal: a changed reference or shift, or the GMM's R*; 0: at once",
        label="reference rate of alpha_o^r",
        source=assumed(
            "0.1 rad/s, slower than the object-position loop settles; the paper gives no rate"
        ),
    )
    adapt_after_s: float = param(
        0.0,
        lo=0.0,
        hi=30.0,
        unit="s",
        doc="time from the high-level loop's start before the GMM's R* takes over the "
        "references (the start pose holds until then)",
        label="delay before R* takes over",
        source=assumed("R* takes over as the high-level loop starts"),
    )


register_params("hierarchical", HierarchicalParams, laws=("hierarchical",), skip=SliderPdParams)
