"""Slip prevention's settings (SlipParams): the detector's filter, threshold and hold, and
e_s's growth, limit and reach."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.core.params import choice, param, register_params
from grasplab.core.register import assumed, paper

# Seed 000: "after preprocessing and rectification, a threshold mechanism has been adopted to
# extract a binary slip signal", with no corners, threshold or hold.
DETECTOR = assumed(
    "seed 000 gives no numbers for its slip filter and threshold: set to pass the probe's slip "
    "transients and not the grip's loading"
)


@dataclass(frozen=True)
class SlipParams:
    highpass_hz: float = param(
        5.0,
        lo=0.1,
        hi=200.0,
        unit="Hz",
        doc="high-pass corner: slower force changes are grip",
        label="high-pass corner",
        source=DETECTOR,
    )
    lowpass_hz: float = param(
        60.0,
        lo=1.0,
        hi=900.0,
        unit="Hz",
        doc="low-pass corner: faster content is noise",
        label="low-pass corner",
        source=DETECTOR,
    )
    threshold_n: float = param(
        0.04,
        lo=0.001,
        hi=5.0,
        unit="N",
        doc="rectified band level that counts as slip",
        label="slip threshold",
        source=DETECTOR,
    )
    hold_s: float = param(
        0.03,
        lo=0.0,
        hi=1.0,
        unit="s",
        doc="minimum length of a slip pulse",
        label="slip pulse hold",
        source=DETECTOR,
    )
    arm_s: float = param(
        0.3,
        lo=0.0,
        hi=5.0,
        unit="s",
        doc="all grasp fingertips in contact this long to arm",
        label="contact time to arm",
        source=assumed(
            "0.3 s of contact before a change of force counts as slip: the grasp's loading is not "
            "one"
        ),
    )
    contact_n: float = param(
        0.2,
        lo=0.0,
        hi=5.0,
        unit="N",
        doc="force that counts as contact",
        label="contact force",
        source=paper("seed 000, 'Tactile sensing': the FSR's discrimination threshold of 0.2 N"),
    )
    rise_weight: float = param(
        0.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="weight of force rises against drops in the rectified band (1: full-wave)",
        label="weight of force rises",
        source=assumed(
            "half-wave: a slip shows as a drop of the normal force (seed 000's Introduction)"
        ),
    )
    # The slip integral e_s (seed 000 eq. 10) and where it goes.
    watch: str = choice(
        "grasp",
        ("index", "grasp"),
        doc="fingertips whose slip signal drives e_s: the index FSR (seed 000: 'the index "
        "finger, on which the slippage prevention algorithm is computed') or any sensed tip "
        "of the grasp (this project's extension)",
        label="tips that drive e_s",
        source=assumed(
            "this project's extension, any sensed tip; the seed000 preset sets the paper's index"
        ),
    )
    drives: str = choice(
        "grasp",
        ("index", "grasp"),
        doc="drives that e_s tightens: the index slider (seed 000: the 'middle finger does not "
        "modify its action') or every sensed drive of the grasp (this project's extension)",
        label="drives that e_s tightens",
        source=assumed(
            "this project's extension, every sensed drive; the seed000 preset sets the paper's "
            "index"
        ),
    )
    rate_mps: float = param(
        0.05,
        lo=0.0,
        hi=0.5,
        unit="m/s",
        doc="growth of e_s while the slip signal is on (seed 000 gives no value): 5 cm/s, "
        "under half the slider's top speed, so that one 30 ms pulse tightens 1.5 mm before "
        "a probe at 2-4 cm/s has dragged the object off the pads' few millimetres of contact",
        label="growth rate of e_s",
        source=assumed(
            "seed 000 eq. 10 gives no rate for e_s: 5 cm/s, under half the slider's top speed"
        ),
    )
    max_m: float = param(
        0.003,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="limit of e_s: two pulses' worth, about 9 N of extra fingertip force at the hand's "
        "3 N/mm (3.6 N behind seed 000's proportional force loop)",
        label="limit of e_s",
        source=assumed("seed 000 gives no bound on e_s: two pulses' worth, about 9 N at 3 N/mm"),
    )
    force_gain_n_per_m: float = param(
        1000.0,
        lo=0.0,
        hi=1e5,
        unit="N/m",
        doc="for laws that regulate force: raise of each tightened fingertip's force "
        "reference per metre of e_s (1000: about what e_s buys through seed 000's position "
        "loop, the hand's 3 N/mm at the fingertip over 1 + k_fp K = 2.5)",
        label="force reference gain of e_s",
        source=assumed("what e_s buys through seed 000's position loop: 3 N/mm over 1 + k_fp K"),
    )


register_params("slip", SlipParams, when=("slip",))
