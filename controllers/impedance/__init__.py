"""Seed 003's grasping force control, by layer: impedance (eqs. 2-16), the fuzzy mode
observer, adaptive terminal sliding mode (eqs. 19-34), and the law that joins them."""

from grasplab.controllers.impedance.fuzzy import fuzzy_contact
from grasplab.controllers.impedance.impedance import (
    StiffnessEstimator,
    equivalent_stiffness,
    equivalent_stiffness_measured,
    impedance_rate,
    reference_position,
    w_update,
)
from grasplab.controllers.impedance.law import ImpedanceController
from grasplab.controllers.impedance.params import A_HAT_RANGE, B_HAT_RANGE, ImpedanceParams
from grasplab.controllers.impedance.smc import (
    SmcEstimates,
    SmcOutput,
    s_delta,
    sat,
    sliding_surface,
    smc_adapt,
    smc_force,
)

__all__ = [
    "A_HAT_RANGE",
    "B_HAT_RANGE",
    "ImpedanceController",
    "ImpedanceParams",
    "SmcEstimates",
    "SmcOutput",
    "StiffnessEstimator",
    "equivalent_stiffness",
    "equivalent_stiffness_measured",
    "fuzzy_contact",
    "impedance_rate",
    "reference_position",
    "s_delta",
    "sat",
    "sliding_surface",
    "smc_adapt",
    "smc_force",
    "w_update",
]
