"""What a machine computes for fixed inputs, as digests to compare between machines: MuJoCo
stepping under fixed controls, and reference trials (their first ticks and whole)."""

from __future__ import annotations

import hashlib
import platform
from collections.abc import Mapping
from importlib import metadata

import mujoco
import numpy as np

from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.sim.hand import HandParams
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import World

# Reference trials: Table 6's cup under one probe push with the published law and slip
# prevention, and three holds (two of them marginal: the egg's and the highlighter's pinch),
# each with the default trial-to-trial variability.
TRIALS: dict[str, dict[str, object]] = {
    "cup-push": {"object": "cup", "grasp": "tri", "preset": "seed000", "speed_mps": 0.04},
    "cup-hold": {"object": "cup", "grasp": "tri", "preset": "seed000", "pushes": 0},
    "egg-hold": {"object": "egg", "grasp": "bi", "preset": "seed000", "pushes": 0},
    "highlighter-hold": {"object": "highlighter", "grasp": "bi", "preset": "seed000", "pushes": 0},
}
FIRST_TICKS = 1000  # 0.5 s: the fingers close on the held object, long before the release
# Fixed controls: the three sensed sliders pulled with 12 N, the thumb turned with 0.02 N m.
FIXED_CTRL = (12.0, 12.0, 12.0, 0.02, 0.0)
FIXED_STEPS = (1000, 1000)  # held by the scene, then let go


def versions() -> dict[str, str]:
    """The machine and the libraries whose arithmetic a trial runs on."""
    out = {"machine": platform.machine(), "python": platform.python_version()}
    for lib in ("mujoco", "numpy", "scipy", "numba", "llvmlite"):
        out[lib] = metadata.version(lib)
    return out


def digest(arrays: Mapping[str, np.ndarray]) -> str:
    """sha256 over the arrays' names and float64 bytes, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        h.update(name.encode())
        h.update(np.ascontiguousarray(arrays[name], dtype=np.float64).tobytes())
    return h.hexdigest()[:32]


def fixed_control_run(object_name: str = "cup", grasp: str = "tri") -> dict[str, np.ndarray]:
    """MuJoCo alone: the scene built from the shipped plan, the drives' actuators held at
    FIXED_CTRL, mj_step for FIXED_STEPS[0] steps with the object held, then FIXED_STEPS[1]
    after the scene lets go. Returns qpos, qvel and sensordata of every step."""
    w = World.build(SceneConfig(object_name, grasp, HandParams()))
    m, d = w.model, w.data
    steps = sum(FIXED_STEPS)
    out = {k: np.empty((steps, n)) for k, n in (("qpos", m.nq), ("qvel", m.nv))}
    out["sensordata"] = np.empty((steps, m.nsensordata))
    d.ctrl[: len(FIXED_CTRL)] = FIXED_CTRL
    for i in range(steps):
        if i == FIXED_STEPS[0]:
            w.release()
        mujoco.mj_step(m, d)
        out["qpos"][i], out["qvel"][i], out["sensordata"][i] = d.qpos, d.qvel, d.sensordata
    return out


def trial_series(name: str, seed: int = 0) -> dict[str, np.ndarray]:
    """A reference trial's recorded 2 kHz series."""
    r = run_trial(TrialSpec(**{**TRIALS[name], "seed": seed}), record=True)  # type: ignore[arg-type]
    assert r.series is not None
    return {k: np.asarray(v, dtype=float) for k, v in r.series.items()}


def fingerprint(seeds: int = 1) -> dict[str, object]:
    """Digests of the fixed-control run and of each reference trial (first ticks, whole)."""
    trials: dict[str, dict[str, str]] = {}
    for name in TRIALS:
        for seed in range(seeds):
            trials[f"{name}/{seed}"] = trial_digests(name, seed)
    return {"versions": versions(), "mujoco": digest(fixed_control_run()), "trials": trials}


def first_ticks_digest(series: Mapping[str, np.ndarray]) -> str:
    """The digest of a trial's first FIRST_TICKS ticks."""
    return digest({k: v[:FIRST_TICKS] for k, v in series.items()})


def trial_digests(name: str, seed: int = 0) -> dict[str, str]:
    """A reference trial's digests: its first FIRST_TICKS ticks and the whole trial."""
    s = trial_series(name, seed)
    return {"first_ticks": first_ticks_digest(s), "whole": digest(s)}
