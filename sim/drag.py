"""Dragging the object: a bounded spring from a point the user holds to a point of the object,
as MuJoCo's simulate does with the mouse (its perturbation spring), applied to the object's
centre of mass as a force and the torque of that force about it.

The spring is critically damped for the object's mass (damping ratio 1: it pulls the object
to the target without ringing), and its force is clipped to max_force_n, so a drag can pull
an object out of a grasp but cannot fling it. Live, a drag is a logged engine command
(app.live.commands.SetDrag) so that a session with drags replays bit for bit."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from grasplab.core.params import param, vector

DAMPING_RATIO = 1.0  # critical damping for the object's mass


@dataclass(frozen=True)
class DragRequest:
    """A drag of the object: where the user's point is, how stiff and how strong the spring
    is, and which point of the object it holds."""

    target_m: tuple[float, ...] = vector(
        (0.0, 0.0, 0.0), lo=-1.0, hi=1.0, unit="m", doc="the held point, world frame", label="to"
    )
    stiffness_n_per_m: float = param(
        200.0, lo=1.0, hi=5000.0, unit="N/m", doc="the spring's stiffness", label="stiffness"
    )
    max_force_n: float = param(
        5.0, lo=0.0, hi=20.0, unit="N", doc="the most the spring pulls with", label="max force"
    )
    grab_m: tuple[float, ...] = vector(
        (0.0, 0.0, 0.0),
        lo=-0.1,
        hi=0.1,
        unit="m",
        doc="the object's point held, in its body frame (0: its origin)",
        label="grab point",
    )


def spring_force(
    model: mujoco.MjModel, data: mujoco.MjData, body: int, drag: DragRequest
) -> tuple[np.ndarray, np.ndarray]:
    """The drag's force (world frame, N) at the object's grab point and its torque about the
    body's centre of mass (N m): k (target - p) - c v, |force| at most max_force_n."""
    grab = data.xpos[body] + data.xmat[body].reshape(3, 3) @ np.asarray(drag.grab_m)
    vel = np.zeros(6)  # [angular, linear] at the body's frame origin, world axes
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
    v_grab = vel[3:] + np.cross(vel[:3], grab - data.xpos[body])
    k = drag.stiffness_n_per_m
    c = 2.0 * DAMPING_RATIO * math.sqrt(k * float(model.body_subtreemass[body]))
    force = k * (np.asarray(drag.target_m) - grab) - c * v_grab
    size = float(np.linalg.norm(force))
    if size > drag.max_force_n:
        force *= drag.max_force_n / size
    torque = np.cross(grab - data.xipos[body], force)
    return force, torque
