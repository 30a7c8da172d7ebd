"""The step-cost benchmark: MuJoCo's step against the full tick loop on the same held grasp,
and what a trial costs (seed 000 Table 6's trial; the whole table on all cores is the
command's, app.cli.bench, as it runs an experiment)."""

from __future__ import annotations

import time

import mujoco
import numpy as np

from grasplab.app.batch.protocol import Trial
from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import COL, Rig
from grasplab.controllers import make_controller
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import World

# One Table 6 trial: the cup tri-digital under the published law, slip prevention on, one
# 1 cm probe push at 4 cm/s (the table's third column), seed 0.
TABLE6_TRIAL = TrialSpec(object="cup", grasp="tri", preset="seed000", speed_mps=0.04)


def bench(steps: int, repeats: int = 5) -> dict[str, float]:
    """Time the full tick loop on the holding scene and MuJoCo's own timer of the mj_step
    calls inside it (the same steps on the same trajectory: a bare mj_step loop would step
    the grasp without its controller, another trajectory), `repeats` times `steps` ticks,
    and report the median repeat (a shared machine's noise moves single runs by 20-40 %);
    then a Table 6 trial's wall time."""
    rig = Rig(World.build(SceneConfig("cup", "tri")), make_controller("parallel"))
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
    return out


# The settings the convergence curve compares: the Newton solver's tolerance, and the
# iterations of the convex collision (GJK/EPA) that finds capsule-cylinder and capsule-
# ellipsoid contacts.
TOLERANCES = (1e-10, 1e-8, 1e-6, 1e-4)
CCD_ITERATIONS = (10, 15, 20, 35)
CURVE_TRIALS = {
    "cup-push": TrialSpec(object="cup", grasp="tri", preset="seed000", speed_mps=0.04),
    "egg-hold": TrialSpec(object="egg", grasp="bi", preset="seed000", pushes=0),
}


def convergence() -> dict[str, list[dict[str, object]]]:
    """The curves behind the solver settings (sim.scene): per trial and solver tolerance,
    the Newton iterations a step took (mean, max), the wall time, the outcome and how far
    the true normal forces moved from the tightest tolerance's; per convex-collision
    iteration count, the largest contact-depth error against 200 iterations at 1e-12 over
    a closing and held grasp."""
    forces = [COL[f"true_normal_{f}_n"] for f in ("thumb", "index", "middle")]
    solver: list[dict[str, object]] = []
    for name, spec in CURVE_TRIALS.items():
        reference: np.ndarray | None = None
        for tol in TOLERANCES:
            trial = Trial.from_spec(spec)
            rig = trial.rig
            rig.world.model.opt.tolerance = tol
            rig.reset()  # from the start under this tolerance
            iters, rows, row = [], [], np.zeros(len(COL))
            t0 = time.perf_counter()
            for _ in trial.ticks():
                iters.append(int(rig.world.data.solver_niter[0]))
                rig.write_row(row)
                rows.append(row[forces].copy())
            wall = time.perf_counter() - t0
            trace = np.array(rows)
            if reference is None:
                reference = trace
            n = min(len(trace), len(reference))
            solver.append(
                {
                    "trial": name,
                    "tolerance": tol,
                    "iterations_mean": float(np.mean(iters)),
                    "iterations_max": int(np.max(iters)),
                    "wall_s": wall,
                    "outcome": rig.recorder.finish().outcome,
                    "force_change_max_n": float(np.abs(trace[:n] - reference[:n]).max()),
                }
            )
    return {"solver": solver, "collision": _ccd_curve()}


def _ccd_curve() -> list[dict[str, object]]:
    out: list[dict[str, object]] = []
    for obj, grasp in (("cup", "tri"), ("egg", "bi"), ("highlighter", "bi")):
        rig = Rig(World.build(SceneConfig(obj, grasp)), make_controller("parallel"))
        m, d = rig.world.model, rig.world.data
        errs: dict[int, float] = dict.fromkeys(CCD_ITERATIONS, 0.0)
        while rig.world.time_s < 3.0:
            rig.tick()
            if rig.world.tick_count % 50:
                continue
            m.opt.ccd_iterations, m.opt.ccd_tolerance = 200, 1e-12
            mujoco.mj_collision(m, d)
            ref = {(c.geom1, c.geom2): c.dist for c in d.contact[: d.ncon]}
            for it in CCD_ITERATIONS:
                m.opt.ccd_iterations, m.opt.ccd_tolerance = it, 1e-6
                mujoco.mj_collision(m, d)
                got = {(c.geom1, c.geom2): c.dist for c in d.contact[: d.ncon]}
                for pair, dist in ref.items():
                    err = abs(got[pair] - dist) if pair in got else float("inf")
                    errs[it] = max(errs[it], err)
            m.opt.ccd_iterations, m.opt.ccd_tolerance = 35, 1e-6
            mujoco.mj_forward(m, d)
        for k, v in errs.items():
            out.append({"object": obj, "ccd_iterations": k, "depth_error_max_m": v})
    return out
