"""The step-cost benchmark: MuJoCo's step against the full tick loop on the same held grasp,
and what a trial costs (seed 000 Table 6: one trial, and the whole table on all cores)."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import mujoco

from grasplab.app.batch.trial import TrialSpec, run_trial
from grasplab.app.rig import Rig
from grasplab.controllers import make_controller
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import World

TABLE6 = "seed000-table6"
# One Table 6 trial: the cup tri-digital under the published law, slip prevention on, one
# 1 cm probe push at 4 cm/s (the table's third column), seed 0.
TABLE6_TRIAL = TrialSpec(object="cup", grasp="tri", preset="seed000", speed_mps=0.04)


def bench(steps: int, trials: bool = True) -> dict[str, float]:
    """Time the full tick loop on the holding scene and MuJoCo's own timer of the mj_step
    calls inside it (the same steps on the same trajectory: a bare mj_step loop would step
    the grasp without its controller, another trajectory); then a Table 6 trial's wall time
    and, unless trials is False, the 72 trials of Table 6 on all cores."""
    rig = Rig(World(SceneConfig("cup", "tri")), make_controller("parallel"))
    while rig.world.time_s < 2.0:  # the grasp formed and handed over to the fingers
        rig.tick()
    d = rig.world.data
    timer = d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)]
    timer.duration, timer.number = 0.0, 0
    t0 = time.perf_counter()
    for _ in range(steps):
        rig.tick()
    loop = (time.perf_counter() - t0) / steps
    step = timer.duration / max(timer.number, 1)  # s: the Python bindings time in seconds
    out = {
        "mj_step_us": step * 1e6,
        "loop_us": loop * 1e6,
        "ratio": loop / step,
        "rtf": rig.world.dt / loop,
    }
    t0 = time.perf_counter()
    run_trial(TABLE6_TRIAL)
    out["trial_s"] = time.perf_counter() - t0
    if trials:
        out |= table6_throughput()
    return out


def table6_throughput(workers: int | None = None) -> dict[str, float]:
    """Seed 000's Table 6 experiment (72 trials) on `workers` processes (all cores), from an
    empty cache: trials per minute and the run's wall time."""
    from grasplab.app.experiments.runner import run
    from grasplab.app.experiments.spec import load

    exp = load(TABLE6)
    n = workers or os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="grasplab-bench-") as tmp:
        t0 = time.perf_counter()
        results = run(exp, Path(tmp), workers=n)
        wall = time.perf_counter() - t0
    count = int(results["trials"])
    return {"table6_trials": count, "table6_s": wall, "trials_per_min": 60.0 * count / wall}
