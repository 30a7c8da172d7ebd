"""A headless trial's drawn bodies' poses, decimated: what the 3D view's A/B ghost replays."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from grasplab.app.batch.protocol import Trial
from grasplab.app.batch.trialspec import TrialSpec

DRAWN_GROUPS = 3  # geom groups below this are drawn (the viewer's filter: 3+ are internals)


@dataclass(frozen=True)
class GeomShape:
    """One drawn geom in its body's frame, as MuJoCo describes it.

    Attributes:
        body: index into PoseTrack.bodies.
        name: the geom's name (or geomN).
        type: mujoco.mjtGeom.
        size: MuJoCo's size (m), as the type reads it.
        pos_m, quat: placement in the body's frame (quat wxyz).
        rgba: colour, 0-1.
    """

    body: int
    name: str
    type: int
    size: tuple[float, ...]
    pos_m: tuple[float, ...]
    quat: tuple[float, ...]
    rgba: tuple[float, ...]


@dataclass(frozen=True)
class PoseTrack:
    """The drawn bodies' world poses over a trial: time_s (n,), pos_m (n, bodies, 3),
    quat (n, bodies, 4, wxyz as MuJoCo's xquat); the first row is the start (t = 0)."""

    bodies: tuple[str, ...]
    object_body: int  # index into bodies: the grasped object
    geoms: tuple[GeomShape, ...]
    time_s: np.ndarray
    pos_m: np.ndarray
    quat: np.ndarray

    @property
    def hz(self) -> float:
        """The samples' rate (run_trial's POSE_EVERY ticks: 50 Hz)."""
        return (
            round(1.0 / float(self.time_s[1] - self.time_s[0]), 6) if len(self.time_s) > 1 else 0.0
        )

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1]) if len(self.time_s) else 0.0

    def frame_at(self, t_s: float) -> int:
        """The last recorded frame at or before t_s (the first before the start)."""
        return max(0, int(np.searchsorted(self.time_s, t_s, side="right")) - 1)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, to a micrometre and 1e-5 of a quaternion (what the view can show)."""
        return {
            "time_s": np.round(self.time_s, 6).tolist(),
            "pos_m": np.round(self.pos_m, 6).tolist(),
            "quat": np.round(self.quat, 5).tolist(),
        }


def pose_track(
    spec: TrialSpec, samples: Sequence[tuple[float, np.ndarray, np.ndarray]]
) -> PoseTrack:
    """The drawn bodies' poses of spec's trial: its start (the reset scene, built anew from
    the spec: the same seed, the same scene) and then run_trial's samples (TrialResult.poses:
    time, every body's xpos and xquat)."""
    world = Trial.from_spec(spec).world
    m, d = world.model, world.data
    drawn = sorted(
        {
            int(m.geom_bodyid[g])
            for g in range(m.ngeom)
            if m.geom_bodyid[g] != 0 and m.geom_group[g] < DRAWN_GROUPS
        }
    )
    index = {b: i for i, b in enumerate(drawn)}
    geoms = tuple(
        GeomShape(
            index[int(m.geom_bodyid[g])],
            m.geom(g).name or f"geom{g}",
            int(m.geom_type[g]),
            tuple(float(x) for x in m.geom_size[g]),
            tuple(float(x) for x in m.geom_pos[g]),
            tuple(float(x) for x in m.geom_quat[g]),
            tuple(float(x) for x in m.geom_rgba[g]),
        )
        for g in range(m.ngeom)
        if int(m.geom_bodyid[g]) in index and m.geom_group[g] < DRAWN_GROUPS
    )
    ids = np.array(drawn, dtype=int)
    rows = [(0.0, d.xpos, d.xquat), *samples]
    return PoseTrack(
        tuple(m.body(b).name for b in drawn),
        index[world.object_body_id],
        geoms,
        np.array([t for t, _, _ in rows]),
        np.array([p[ids] for _, p, _ in rows]),
        np.array([q[ids] for _, _, q in rows]),
    )
