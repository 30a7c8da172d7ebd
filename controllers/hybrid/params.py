"""The hybrid law's parameters (seed 002 Sec. V: the gains D of u_x = D e, the closure ratio,
the state machine's closing and retraction)."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.controllers.pd import SliderPdParams
from grasplab.controllers.spec import param


@dataclass(frozen=True)
class HybridParams(SliderPdParams):
    d_aa_per_s: float = param(
        10.0,
        lo=0.0,
        hi=200.0,
        unit="1/s",
        doc="D_1 of u_x = D e: thumb rotation row",
        label="thumb rotation gain D_1",
    )
    d_force_m_per_ns: float = param(
        3e-3,
        lo=0.0,
        hi=0.05,
        unit="m/(N s)",
        doc="D_2 of u_x = D e: sum-of-forces row, slider speed per newton of error",
        label="force sum gain D_2",
    )
    d_ratio_per_s: float = param(
        10.0,
        lo=0.0,
        hi=200.0,
        unit="1/s",
        doc="D_3 of u_x = D e: finger to thumb closure row",
        label="closure ratio row gain D_3",
    )
    d_diff_per_s: float = param(
        10.0,
        lo=0.0,
        hi=200.0,
        unit="1/s",
        doc="D_4 of u_x = D e: finger difference row",
        label="finger difference gain D_4",
    )
    force_deadband_n: float = param(
        0.05,
        lo=0.0,
        hi=2.0,
        unit="N",
        doc="errors of the force row under this are not integrated into the setpoints: one "
        "encoder count moves a fingertip by about 0.3 N, so smaller ones make the drive hunt",
        label="force row dead band",
    )
    closure_ratio: float = param(
        0.0,
        lo=0.0,
        hi=10.0,
        unit="",
        doc="finger to thumb closure ratio of row 3 (seed 002: 1.5); 0: the ratio at hand-over",
        label="finger to thumb closure ratio",
    )
    ramp_s: float = param(
        2.0,
        lo=0.0,
        hi=10.0,
        unit="s",
        doc="hybrid references ramp (seed 002 Fig. 6: 2 s)",
        label="reference ramp time",
    )
    contact_force_n: float = param(
        0.3,
        lo=0.2,
        hi=5.0,
        unit="N",
        doc="fingertip force that counts as contact",
        label="contact force",
    )
    closing_speed_mps: float = param(
        0.01,
        lo=0.0,
        hi=0.1,
        unit="m/s",
        doc="closing past the planned touch point, per finger",
        label="closing speed",
    )
    closing_overshoot_max_m: float = param(
        0.006,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="furthest a closing finger goes past the plan",
        label="closing overshoot limit",
    )
    squeeze_max_m: float = param(
        0.008,
        lo=0.0,
        hi=0.025,
        unit="m",
        doc="limit of the hybrid law's slider correction",
        label="slider correction limit",
    )
    retract_speed_mps: float = param(
        0.05,
        lo=0.001,
        hi=0.2,
        unit="m/s",
        doc="opening speed of the sliders in retraction",
        label="retraction speed",
    )
