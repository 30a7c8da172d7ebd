"""A trial's protocol (app.batch.protocol.Trial): the length and the loop every user shares."""

from __future__ import annotations

import pytest

from grasplab.app.batch.protocol import Trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import RELEASE_S, Rig
from grasplab.controllers import make_controller
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import World


def test_a_trial_runs_its_duration_past_the_actual_release() -> None:
    # The hybrid law forms its grasp along a reference ramp: the scene lets go late.
    spec = TrialSpec(object="egg", grasp="bi", controller="hybrid", pushes=0, duration_s=1.2)
    trial = Trial.from_spec(spec).run()
    release_s = trial.rig.release_s
    assert release_s is not None and release_s > RELEASE_S + 0.5
    assert trial.world.time_s == pytest.approx(1.2 + release_s - RELEASE_S, abs=trial.world.dt)


def test_a_rollout_runs_its_duration_from_the_start_whenever_the_scene_lets_go() -> None:
    world = World.build(SceneConfig("cup", "tri", start="support"))
    trial = Trial(Rig(world, make_controller("parallel")), 0.05, from_start=True).run()
    assert trial.ticks_run == round(0.05 / world.dt) == 100
    assert world.time_s == pytest.approx(0.05) and not world.released
