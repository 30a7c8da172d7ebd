"""The step-cost benchmark: bare mj_step against the full tick loop on the same held grasp."""

from __future__ import annotations

import time

import mujoco
import numpy as np

from grasplab.app.rig import Rig
from grasplab.controllers import make_controller
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import World


def bench(steps: int) -> dict[str, float]:
    """Time bare mj_step on the holding scene, then the full tick loop on the same scene."""
    rig = Rig(World(SceneConfig("cup", "tri")), make_controller("parallel"))
    while rig.world.time_s < 2.0:  # the grasp formed and handed over to the fingers
        rig.tick()
    state = np.zeros(mujoco.mj_stateSize(rig.world.model, mujoco.mjtState.mjSTATE_INTEGRATION))
    m, d = rig.world.model, rig.world.data
    mujoco.mj_getState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    t0 = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(m, d)
    bare = (time.perf_counter() - t0) / steps
    # The same stretch again, through the whole loop.
    mujoco.mj_setState(m, d, state, mujoco.mjtState.mjSTATE_INTEGRATION)
    t0 = time.perf_counter()
    for _ in range(steps):
        rig.tick()
    loop = (time.perf_counter() - t0) / steps
    return {
        "mj_step_us": bare * 1e6,
        "loop_us": loop * 1e6,
        "ratio": loop / bare,
        "rtf": rig.world.dt / loop,
    }
