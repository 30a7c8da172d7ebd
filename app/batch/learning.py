"""Seed 000's high level learned: PIBB (app.batch.pibb, eqs. 1-4) over the CPG's 15
parameters (controllers.cpg), each rollout a grasp in the sim scored by the fingertip
contact counters (eqs. 2, 5, 6; sim.metrics).

A rollout: the object rests on its support where the planner expects it, the hand closes on
the CPG's references, and the counters run for ROLLOUT_S. Seed 000 studied the preshaping
"thus not including the force control": the low level tracks the CPG's x_ds with its
position part alone, the PD of k_p 210,000 and k_d 1,000 (preset seed000-pd), with no
a-priori squeeze past x_ds (the knowledge the CPG replaces). A force loop in the rollouts
would close every finger onto the object whatever the CPG asks (its integral winds up while
a tip is off the object), and the counters would score the force loop, not the CPG.

Variability (LEARNING_VARIABILITY): "none" by default, every rollout the same scene; or
"default", each rollout in its own scene drawn as a trial's is (sim.variability: placement,
tilt, friction, mass, the FSRs' errors), the draw seeded by (seed, period, rollout), so the
CPG is learned for the grasps Table 3 tests. Either way the same seed gives the same learning
run whatever the number of workers (each period's samples come from a generator seeded by
(seed, period)).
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
from grasplab.app.batch.learningspec import LEARNING_VARIABILITY
from grasplab.app.batch.protocol import Trial, trial_world
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import References, Rig
from grasplab.controllers import CONTROLLERS, make_controller
from grasplab.controllers.cpg import NAMES, CpgParams, bounds, load_cpg
from grasplab.controllers.presets import get_preset
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamError, replace_params
from grasplab.core.register import Uses, assumed, declare
from grasplab.sim.scene import SceneConfig
from grasplab.sim.variability import LEVELS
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
    object_name: str,
    grasp: str,
    vector: tuple[float, ...],
    duration_s: float = ROLLOUT_S,
    varied: int | None = None,
) -> float:
    """J_d = J_max - J (eq. 2) of one grasp with these CPG parameters, finger-seconds. A
    simulation that diverges costs the worst the counters allow, 2 J_max. varied: the seed
    of the scene's variation (a trial's "default", sim.variability), None for none."""
    law, slip = rollout_law()
    if varied is None:
        world = _world(object_name, grasp)  # Rig() resets it: a rollout starts from scratch
    else:
        spec = TrialSpec(object_name, grasp, start="support", seed=varied, variability="default")
        world, _ = trial_world(spec, np.random.default_rng(varied))
    rig = Rig(world, law, slip, references=References(cpg=CpgParams.from_vector(vector)))
    try:  # the counters run for duration_s from the start, whenever the scene lets go
        Trial(rig, duration_s, from_start=True).run()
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
        _WORLDS[key] = World.build(SceneConfig(object_name, grasp, start="support"))
    return _WORLDS[key]


def _rollout(job: tuple[str, str, tuple[float, ...], int | None]) -> float:
    object_name, grasp, vector, varied = job
    return rollout_cost(object_name, grasp, vector, varied=varied)


def _varied_seeds(seed: int, period: int, n: int, variability: str) -> list[int | None]:
    """Each rollout's variation seed in a period (None without variability): drawn from
    (seed, period, 1), apart from the exploration's (seed, period) generator."""
    if variability == "none":
        return [None] * n
    rng = np.random.default_rng([seed, period, 1])
    return [int(x) for x in rng.integers(0, 2**32 - 1, n)]


@dataclass
class LearningRun:
    """The state of a learning run, as its output file holds it (resumable)."""

    object: str
    grasp: str
    seed: int
    rollouts: int
    init: str
    mu: list[float]
    variability: str = LEARNING_VARIABILITY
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
            "variability": self.variability,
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
            str(d.get("variability", "none")),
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
    variability: str = LEARNING_VARIABILITY,
    workers: int = 1,
    out: Path | None = None,
    resume: bool = False,
    on_period: Callable[[int, float], None] | None = None,
    executor: Executor | None = None,
    stop: Callable[[], bool] = lambda: False,
) -> LearningRun:
    """M periods of K rollouts (seed 000: M = 50, K = 8, sigma 0.1, lambda 10), each
    rollout in the planned scene or, with variability "default", in one drawn as a trial's.

    executor: where the rollouts run (the lab's learning workers); else a process pool of
    `workers` (none for one: in this process). stop: asked before each period."""
    if variability not in LEVELS:
        raise ParamError(f"variability: unknown {variability!r}; allowed: {', '.join(LEVELS)}")
    lo, hi = bounds()
    if resume and out is not None and out.exists():
        run = LearningRun.from_dict(json.loads(out.read_text()))
        mine = (object_name, grasp, seed, rollouts, variability)
        if (run.object, run.grasp, run.seed, run.rollouts, run.variability) != mine:
            raise ParamError(
                f"resume: {out} is a run of {run.object} {run.grasp} seed {run.seed} with "
                f"{run.rollouts} rollouts and variability {run.variability}, not "
                f"{object_name} {grasp} seed {seed} with {rollouts} and {variability}"
            )
    else:
        mu0 = np.clip(initial_mean(init), lo, hi)
        run = LearningRun(object_name, grasp, seed, rollouts, init, mu0.tolist(), variability)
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
            varied = _varied_seeds(seed, period, rollouts, variability)
            jobs = [
                (object_name, grasp, tuple(float(x) for x in s), v)
                for s, v in zip(samples, varied, strict=True)
            ]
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
            job = (
                object_name,
                grasp,
                tuple(run.mu),
                _varied_seeds(seed, periods, 1, variability)[0],
            )
            run.mean_cost = next(iter(pool.map(_rollout, [job]) if pool else map(_rollout, [job])))
            if out is not None:
                run.save(out)
    finally:
        if own and pool is not None:
            pool.shutdown(cancel_futures=True)
    return run
