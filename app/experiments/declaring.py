"""Where the assumption register's entries are declared: importing those modules fills it."""

from __future__ import annotations

import importlib

from grasplab.core.register import REGISTER, Entry

# The modules that declare entries: importing them fills the register.
DECLARING = (
    "grasplab.controllers.cpg",
    "grasplab.controllers.hierarchical.params",
    "grasplab.controllers.hybrid.params",
    "grasplab.controllers.impedance.params",
    "grasplab.controllers.parallel",
    "grasplab.controllers.pd",
    "grasplab.controllers.presets",
    "grasplab.controllers.slip.params",
    "grasplab.controllers.threshold",
    "grasplab.sim.caps",
    "grasplab.sim.hand",
    "grasplab.sim.objects",
    "grasplab.sim.perturb",
    "grasplab.sim.probe",
    "grasplab.sim.sensors",
    "grasplab.sim.surfaces",
    "grasplab.sim.variability",
    "grasplab.app.batch.identify",
    "grasplab.app.batch.learning",
    "grasplab.app.batch.learningspec",
    "grasplab.app.batch.pibb",
    "grasplab.app.batch.trialspec",
    "grasplab.app.rig.forces",
    "grasplab.app.rig.references",
)


def entries() -> list[Entry]:
    """Every declared entry, by name (the declaring modules imported first)."""
    for module in DECLARING:
        importlib.import_module(module)
    return [REGISTER[k] for k in sorted(REGISTER)]
