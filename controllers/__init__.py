"""Grasp control laws: pure code from Observation to Command."""

from __future__ import annotations

from controllers.parallel import ParallelController
from controllers.pd import PdController

CONTROLLERS: dict[str, type[ParallelController] | type[PdController]] = {
    "parallel": ParallelController,
    "pd": PdController,
}


def make_controller(name: str, slip: bool = True) -> ParallelController | PdController:
    """A fresh controller by name, with the slip toggle set (ignored by laws without it)."""
    if name not in CONTROLLERS:
        raise KeyError(f"controller: unknown {name!r}; allowed: {', '.join(CONTROLLERS)}")
    ctrl = CONTROLLERS[name]()
    ctrl.slip_enabled = slip and name == "parallel"
    return ctrl
