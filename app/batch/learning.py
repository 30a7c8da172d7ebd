"""Seed 000's high level learned: PIBB (app.batch.pibb, eqs. 1-4) over the CPG's 15
parameters (controllers.cpg), each rollout a grasp in the sim scored by the fingertip
contact counters (eqs. 2, 5, 6; sim.metrics).

A rollout: the object rests on its support where the planner expects it, the hand closes on
the CPG's references, and the counters run for ROLLOUT_S. Seed 000 studied the preshaping
"thus not including the force control": the low level tracks the CPG's x_ds with its
position part alone, the PD of k_p 210,000 and k_d 1,000 (preset seed000-pd), with no
a-priori squeeze past x_ds (the knowledge the CPG replaces). A force loop in the rollouts
would close every finger onto the object whatever the CPG asks (its integral winds up while
a tip is off the object), and the counters would score the force loop, not the CPG. No
variability: a rollout is a deterministic function of its parameters, so the
same seed gives the same learning run whatever the number of workers (each period's samples
come from a generator seeded by (seed, period)).
"""

from __future__ import annotations

import json
import multiprocessing
import os
import tempfile
from collections.abc import Callable
from concurrent.futures import Executor, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from grasplab.app.batch import pibb
from grasplab.app.rig import References, Rig
from grasplab.controllers import CONTROLLERS, make_controller
from grasplab.controllers.cpg import NAMES, CpgParams, bounds, load_cpg
from grasplab.controllers.presets import get_preset
from grasplab.controllers.register import Uses, assumed, declare
from grasplab.controllers.slip import SlipParams
from grasplab.controllers.spec import ParamError, replace_params
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import DivergenceError, World

ROLLOUT_S = declare(
    "learning.rollout_length",
    3.0,
    "s",
    assumed("seed 000 ties tc_max to the trial's length without giving it; 3 s grasps settle"),
    uses=Uses(kinds=("learning",)),
)
COUNTER_STEP_S = 0.0005  # one counter step: the control tick (sim.scene's timestep, 2 kHz)
LAW_PRESET = "seed000-pd"
# x_ds is the CPG's alone: no squeeze past it (the PD's own is the planned positions').
ROLLOUT_PARAMS = {"closure_offset_m": 0.0, "grip_squeeze": 0.0}
FORMAT = "grasplab-cpg-learning-3"  # 2: eq. 3 on counter steps; 3: eq. 1 in a declared space


def rollout_law() -> tuple[Any, SlipParams]:
    """Seed 000's position loop as published, x_ds as the CPG gives it."""
    preset = get_preset(LAW_PRESET)
    law = CONTROLLERS[preset.law]
    params = replace_params(preset.law_params(law.params_type), ROLLOUT_PARAMS)
    return make_controller(preset.law, params), preset.slip_params()


def rollout_cost(
    object_name: str, grasp: str, vector: tuple[float, ...], duration_s: float = ROLLOUT_S
) -> float:
    """J_d = J_max - J (eq. 2) of one grasp with these CPG parameters, finger-seconds. A
    simulation that diverges costs the worst the counters allow, 2 J_max."""
    law, slip = rollout_law()
    world = _world(object_name, grasp)  # Rig() resets it: a rollout starts from scratch
    rig = Rig(world, law, slip, references=References(cpg=CpgParams.from_vector(vector)))
    try:
        while world.time_s < duration_s:
            rig.tick()
    except DivergenceError:
        return 2.0 * len(world.plan.fingers) * duration_s
    return float(rig.recorder.finish().contact_cost)


_WORLDS: dict[tuple[str, str], World] = {}


def _world(object_name: str, grasp: str) -> World:
    """This process's world for the scene, built once (the MJCF compile is a good part of a
    short rollout) and reset by every Rig made on it: reset restores the data, the sensor
    noise's generator and every counter, so a rollout does not depend on the ones before it
    in this process."""
    key = (object_name, grasp)
    if key not in _WORLDS:
        _WORLDS[key] = World(SceneConfig(object_name, grasp, start="support"))
    return _WORLDS[key]


def _rollout(job: tuple[str, str, tuple[float, ...]]) -> float:
    return rollout_cost(*job)


@dataclass
class LearningRun:
    """The state of a learning run, as its output file holds it (resumable)."""

    object: str
    grasp: str
    seed: int
    rollouts: int
    init: str
    mu: list[float]
    costs: list[float] = field(default_factory=list)  # mean cost of each period
    best_cost: float = float("inf")
    best_params: list[float] = field(default_factory=list)
    mean_cost: float | None = None  # the cost of the final mean's own rollout, once done

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "object": self.object,
            "grasp": self.grasp,
            "seed": self.seed,
            "rollouts": self.rollouts,
            "init": self.init,
            "periods_done": len(self.costs),
            "costs": self.costs,
            "best_cost": self.best_cost,
            "params": dict(zip(NAMES, self.mu, strict=True)),
            "best_params": dict(zip(NAMES, self.best_params, strict=True)),
            "mean_cost": self.mean_cost,
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> LearningRun:
        if d.get("format") != FORMAT:
            raise ParamError(f"resume: not a learning file (format {d.get('format')!r})")
        return cls(
            d["object"],
            d["grasp"],
            int(d["seed"]),
            int(d["rollouts"]),
            str(d["init"]),
            [float(d["params"][n]) for n in NAMES],
            [float(c) for c in d["costs"]],
            float(d["best_cost"]),
            [float(d["best_params"][n]) for n in NAMES] if d.get("best_params") else [],
            None if d.get("mean_cost") is None else float(d["mean_cost"]),
        )

    def save(self, path: Path) -> None:
        """Write atomically: an interrupted run leaves the last whole period."""
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            json.dump(self.to_dict(), fh, indent=1)
        os.replace(tmp, path)


def initial_mean(init: str) -> np.ndarray:
    """zero: every parameter 0 (the hand stays open; seed 000's "learning from zero"), or a
    CPG preset or learned file (its "learning from the plastic cup")."""
    if init == "zero":
        return np.zeros(len(NAMES))
    return load_cpg(init).vector()


def learn(
    object_name: str,
    grasp: str,
    *,
    init: str = "zero",
    periods: int = 50,
    rollouts: int = 8,
    seed: int = 0,
    workers: int = 1,
    out: Path | None = None,
    resume: bool = False,
    on_period: Callable[[int, float], None] | None = None,
    executor: Executor | None = None,
    stop: Callable[[], bool] = lambda: False,
) -> LearningRun:
    """M periods of K rollouts (seed 000: M = 50, K = 8, sigma 0.1, lambda 10).

    executor: where the rollouts run (the lab's learning workers); else a process pool of
    `workers` (none for one: in this process). stop: asked before each period."""
    lo, hi = bounds()
    if resume and out is not None and out.exists():
        run = LearningRun.from_dict(json.loads(out.read_text()))
        mine = (object_name, grasp, seed, rollouts)
        if (run.object, run.grasp, run.seed, run.rollouts) != mine:
            raise ParamError(
                f"resume: {out} is a run of {run.object} {run.grasp} seed {run.seed} with "
                f"{run.rollouts} rollouts, not {object_name} {grasp} seed {seed} with {rollouts}"
            )
    else:
        mu0 = np.clip(initial_mean(init), lo, hi)
        run = LearningRun(object_name, grasp, seed, rollouts, init, mu0.tolist())
    own = executor is None and workers > 1
    pool: Executor | None = executor
    if own:
        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    try:
        for period in range(len(run.costs), periods):
            if stop():
                break
            rng = np.random.default_rng([seed, period])
            samples = pibb.sample(np.array(run.mu), rollouts, rng, lo, hi)
            jobs = [(object_name, grasp, tuple(float(x) for x in s)) for s in samples]
            costs = list(pool.map(_rollout, jobs) if pool else map(_rollout, jobs))
            # Eq. 3 on the counters' steps (pibb.TEMPERATURE): finger-seconds / tick.
            steps = np.asarray(costs) / COUNTER_STEP_S
            run.mu = np.clip(pibb.update(samples, steps), lo, hi).tolist()
            run.costs.append(float(np.mean(costs)))
            run.mean_cost = None
            k = int(np.argmin(costs))
            if costs[k] < run.best_cost:
                run.best_cost, run.best_params = float(costs[k]), samples[k].tolist()
            if out is not None:
                run.save(out)
            if on_period is not None:
                on_period(period, run.costs[-1])
        if len(run.costs) >= periods and run.mean_cost is None:
            # The learned mean's own cost (the per-period costs are its samples').
            job = (object_name, grasp, tuple(run.mu))
            run.mean_cost = next(iter(pool.map(_rollout, [job]) if pool else map(_rollout, [job])))
            if out is not None:
                run.save(out)
    finally:
        if own and pool is not None:
            pool.shutdown(cancel_futures=True)
    return run
