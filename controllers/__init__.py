"""Grasp control laws: pure code from Observation to Command."""

from __future__ import annotations

from grasplab.controllers.hierarchical import HierarchicalController
from grasplab.controllers.hybrid import HybridController
from grasplab.controllers.impedance import ImpedanceController
from grasplab.controllers.interface import Controller, Law
from grasplab.controllers.parallel import ParallelController
from grasplab.controllers.pd import PdController
from grasplab.controllers.threshold import ThresholdController

# The laws by name. Each class declares what it offers (interface.Law): params_type,
# slip_input, actions, hands_over, uses_pose_model.
LAWS: tuple[type[Law], ...] = (
    ParallelController,
    PdController,
    HierarchicalController,
    ThresholdController,
    HybridController,
    ImpedanceController,
)
CONTROLLERS: dict[str, type[Law]] = {law.name: law for law in LAWS}


def make_controller(name: str, params: object | None = None) -> Controller:
    """A fresh controller by name, with its parameters if given."""
    if name not in CONTROLLERS:
        raise KeyError(f"controller: unknown {name!r}; allowed: {', '.join(CONTROLLERS)}")
    ctrl: Controller = CONTROLLERS[name]()
    if params is not None:
        ctrl.params = params
    return ctrl
