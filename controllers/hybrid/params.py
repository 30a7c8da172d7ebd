"""The hybrid law's parameters (seed 002 Sec. V: the gains D of u_x = D e, the closure ratio,
the state machine's closing and retraction)."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.controllers.interface import DEADBAND_SOURCE
from grasplab.controllers.pd import SliderPdParams
from grasplab.core.params import param, register_params
from grasplab.core.register import assumed, paper

# Seed 002 gives the transform T (eq. 1) but not the gains D of u_x = D e.
D_GAIN = assumed("seed 002 prints no D: a 0.1 s time constant on the position rows")


@dataclass(frozen=True)
class HybridParams(SliderPdParams):
    d_aa_per_s: float = param(
        10.0,
        lo=0.0,
        hi=200.0,
        unit="1/s",
        doc="D_1 of u_x = D e: thumb rotation row",
        label="thumb rotation gain D_1",
        source=D_GAIN,
    )
    d_force_m_per_ns: float = param(
        3e-3,
        lo=0.0,
        hi=0.05,
        unit="m/(N s)",
        doc="D_2 of u_x = D e: sum-of-forces row, slider speed per newton of error",
        label="force sum gain D_2",
        source=assumed(
            "seed 002 prints no D: 3 mm/s of slider per newton, a force loop that settles within "
            "its 2 s ramp at 3 N/mm"
        ),
    )
    d_ratio_per_s: float = param(
        10.0,
        lo=0.0,
        hi=200.0,
        unit="1/s",
        doc="D_3 of u_x = D e: finger to thumb closure row",
        label="closure ratio row gain D_3",
        source=D_GAIN,
    )
    d_diff_per_s: float = param(
        10.0,
        lo=0.0,
        hi=200.0,
        unit="1/s",
        doc="D_4 of u_x = D e: finger difference row",
        label="finger difference gain D_4",
        source=D_GAIN,
    )
    force_deadband_n: float = param(
        0.05,
        lo=0.0,
        hi=2.0,
        unit="N",
        doc="errors of the force row under this are not integrated into the setpoints: one "
        "encoder count moves a fingertip by about 0.3 N, so smaller ones make the drive hunt",
        label="force row dead band",
        source=DEADBAND_SOURCE,
    )
    closure_ratio: float = param(
        0.0,
        lo=0.0,
        hi=10.0,
        unit="",
        doc="finger to thumb closure ratio of row 3 (seed 002: 1.5); 0: the ratio at hand-over",
        label="finger to thumb closure ratio",
        source=assumed("0 keeps the ratio at hand-over; the seed002 preset sets the paper's 3/2"),
    )
    ramp_s: float = param(
        2.0,
        lo=0.0,
        hi=10.0,
        unit="s",
        doc="hybrid references ramp (seed 002 Fig. 6: 2 s)",
        label="reference ramp time",
        source=paper(
            "seed 002 sec. VII-E, Fig. 8: the references 'are then increased during two seconds'"
        ),
    )
    contact_force_n: float = param(
        0.3,
        lo=0.2,
        hi=5.0,
        unit="N",
        doc="fingertip force that counts as contact",
        label="contact force",
        source=assumed(
            "over the fingertip sensor's 0.2 N floor; seed 002 detects contact without a number"
        ),
    )
    closing_speed_mps: float = param(
        0.01,
        lo=0.0,
        hi=0.1,
        unit="m/s",
        doc="closing past the planned touch point, per finger",
        label="closing speed",
        source=assumed("seed 002's closing state gives no speed: 1 cm/s past the plan"),
    )
    closing_overshoot_max_m: float = param(
        0.006,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="furthest a closing finger goes past the plan",
        label="closing overshoot limit",
        source=assumed(
            "a quarter of the slider travel past the plan before the closing state gives up"
        ),
    )
    squeeze_max_m: float = param(
        0.008,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="limit of the hybrid law's slider correction",
        label="slider correction limit",
        source=assumed("a third of the slider travel, as the parallel law's force correction"),
    )
    retract_speed_mps: float = param(
        0.05,
        lo=0.001,
        hi=0.2,
        unit="m/s",
        doc="opening speed of the sliders in retraction",
        label="retraction speed",
        source=assumed("seed 002 retracts 'completely' without a speed: 5 cm/s"),
    )


register_params("hybrid", HybridParams, laws=("hybrid",), skip=SliderPdParams)
