"""A learning run as the lab, the API and the experiments describe it (LearningSpec)."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.controllers.cpg import CPG_PRESETS
from grasplab.core.params import choice, integer, params_dict, replace_params
from grasplab.core.register import Uses, assumed, declare
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.variability import LEVELS

LEARNING_VARIABILITY = declare(
    "learning.variability",
    "none",
    "",
    assumed(
        "seed 000 learned in simulation without saying with what variation; the rollouts "
        "all in the planned scene (seed000-table3 also learns under the trials' variability)"
    ),
    uses=Uses(kinds=("learning",)),
    scan=("none", "default"),
)


@dataclass(frozen=True)
class LearningSpec:
    """A learning run started from the lab (seed 000: M = 50 periods of K = 8 rollouts)."""

    object: str = choice("cylinder80", tuple(OBJECTS), doc="the object to learn a grasp of")
    grasp: str = choice("tri", GRASPS, doc="the grasp")
    init: str = choice(
        "zero",
        ("zero", *CPG_PRESETS),
        doc="the initial mean: zero (learning from zero) or a Table 5 preset",
    )
    periods: int = integer(
        50, lo=1, hi=200, unit="periods", label="M", doc="M, periods of learning (seed 000: 50)"
    )
    rollouts: int = integer(
        8, lo=2, hi=64, unit="rollouts", label="K", doc="K, rollouts per period (seed 000: 8)"
    )
    seed: int = integer(0, lo=0, hi=2**31 - 1, unit="", doc="seeds the exploration")
    variability: str = choice(
        LEARNING_VARIABILITY,
        LEVELS,
        doc="the rollouts' scenes: none (the planned one) or default (drawn as a trial's)",
    )

    def validate(self) -> None:
        replace_params(LearningSpec(), params_dict(self))
