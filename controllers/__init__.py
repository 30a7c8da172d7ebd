"""Grasp control laws: pure code from Observation to Command."""

from __future__ import annotations

from typing import Any

from grasplab.controllers.hierarchical import HierarchicalController
from grasplab.controllers.hybrid import HybridController
from grasplab.controllers.impedance import ImpedanceController
from grasplab.controllers.interface import Controller
from grasplab.controllers.parallel import ParallelController
from grasplab.controllers.pd import PdController
from grasplab.controllers.threshold import ThresholdController

# Each law's class: its params_type, name, slip_input (how it takes slip prevention's e_s),
# and an optional handover() (takes over a live grasp without a jump) and actions/act()
# (e.g. the hybrid law's release).
CONTROLLERS: dict[str, Any] = {
    "parallel": ParallelController,
    "pd": PdController,
    "hierarchical": HierarchicalController,
    "threshold": ThresholdController,
    "hybrid": HybridController,
    "impedance": ImpedanceController,
}


def make_controller(name: str, params: object | None = None) -> Controller:
    """A fresh controller by name, with its parameters if given."""
    if name not in CONTROLLERS:
        raise KeyError(f"controller: unknown {name!r}; allowed: {', '.join(CONTROLLERS)}")
    ctrl: Controller = CONTROLLERS[name]()
    if params is not None:
        ctrl.params = params
    return ctrl
