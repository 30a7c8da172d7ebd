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


def bench(steps: int, trials: bool = True, repeats: int = 5) -> dict[str, float]:
    """Time the full tick loop on the holding scene and MuJoCo's own timer of the mj_step
    calls inside it (the same steps on the same trajectory: a bare mj_step loop would step
    the grasp without its controller, another trajectory), `repeats` times `steps` ticks,
    and report the median repeat (a shared machine's noise moves single runs by 20-40 %);
    then a Table 6 trial's wall time and, unless trials is False, the 72 trials of Table 6
    on all cores."""
    rig = Rig(World(SceneConfig("cup", "tri")), make_controller("parallel"))
    while rig.world.time_s < 2.0:  # the grasp formed and handed over to the fingers
        rig.tick()
    timer = rig.world.data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)]
    runs = []
    for _ in range(repeats):
        timer.duration, timer.number = 0.0, 0
        t0 = time.perf_counter()
        for _ in range(steps):
            rig.tick()
        loop = (time.perf_counter() - t0) / steps
        runs.append((loop, timer.duration / max(timer.number, 1)))  # the timer counts in s
    loop, step = sorted(runs)[len(runs) // 2]
    out = {
        "mj_step_us": step * 1e6,
        "loop_us": loop * 1e6,
        "ratio": loop / step,
        "rtf": rig.world.dt / loop,
        "loop_us_min": min(r[0] for r in runs) * 1e6,
        "loop_us_max": max(r[0] for r in runs) * 1e6,
    }
    walls = []
    for _ in range(3):
        t0 = time.perf_counter()
        run_trial(TABLE6_TRIAL)
        walls.append(time.perf_counter() - t0)
    out["trial_s"] = sorted(walls)[1]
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
