"""Where the assumption register's entries are declared: importing those modules fills it."""

from __future__ import annotations

import importlib

from grasplab.core.register import REGISTER, Entry

# The modules that declare entries: importing them fills the register.
DECLARING = (
    "grasplab.controllers.pd",
    "grasplab.controllers.parallel",
    "grasplab.controllers.threshold",
    "grasplab.controllers.hierarchical.params",
    "grasplab.controllers.hybrid.params",
    "grasplab.controllers.impedance.params",
    "grasplab.controllers.presets",
    "grasplab.sim.hand",
    "grasplab.sim.objects",
    "grasplab.sim.scene",
    "grasplab.sim.caps",
    "grasplab.sim.perturb",
    "grasplab.sim.sensors",
    "grasplab.sim.variability",
    "grasplab.controllers.cpg",
    "grasplab.controllers.slip",
    "grasplab.app.rig",
    "grasplab.app.batch.trial",
    "grasplab.app.batch.learning",
)


def entries() -> list[Entry]:
    """Every declared entry, by name (the declaring modules imported first)."""
    for module in DECLARING:
        importlib.import_module(module)
    return [REGISTER[k] for k in sorted(REGISTER)]
