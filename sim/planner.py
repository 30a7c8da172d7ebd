"""The grasp planner: where the object sits in the palm and how far each finger curls until
its pad touches, found on the hand's own kinematics (the touch pose the laws' references
x_ds start from; seed 000 Table 3's slider positions)."""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
import os
from pathlib import Path

import mujoco
import numpy as np
from scipy.optimize import minimize
from threadpoolctl import threadpool_limits

from grasplab.controllers.jit import cache_dir
from grasplab.sim.hand import FINGER_NAMES, HandParams
from grasplab.sim.objects import OBJECTS
from grasplab.sim.scene import GRASP_FINGERS, GraspPlan, SceneConfig, SceneError, scene_xml

# A power grasp holds the object against the palm: the palm is the surface the fingers press
# it onto. Planned 3 mm off it, the fingers' forces were not in balance while the weld held
# the object, and at release the object moved the 3 mm to the palm, away from proximal
# phalanges that stay where they stopped (the joints stick): the grasp fell apart.
PALM_GAP_M = 0.0002

# Contact places the planner may use: the pad's palmar face (0.15-1) and its tip cap up to
# 0.8 rad from the palmar face (a pen is pinched between the tips).
PAD_REACH = 1.8


def _pad_points(
    m: mujoco.MjModel, d: mujoco.MjData, c: float, x: np.ndarray | list[float]
) -> np.ndarray:
    """Pad surface points and inward pad normals of thumb, index and middle in the palm
    frame, with the fingers on their free closure path (PIP = c * MCP).

    Args:
        x: finger MCP angle, thumb MCP angle, thumb A/A angle (rad), then optionally where
            along the distal phalanx the thumb's and the fingers' contacts lie (fraction of
            its length; 0.7, the FSR's place, if absent; beyond 1, round the tip's cap).

    Returns:
        array (3, 2, 3): [finger, (point, normal), xyz].
    """
    a, b, aa = x[0], x[1], x[2]
    s_thumb, s_finger = (x[3], x[4]) if len(x) > 3 else (0.7, 0.7)
    for f, q in (("index", a), ("middle", a), ("thumb", b)):
        d.joint(f"{f}_mcp").qpos = q
        d.joint(f"{f}_pip").qpos = q * c
    d.joint("thumb_aa").qpos = aa
    mujoco.mj_kinematics(m, d)
    palm = d.body("palm")
    rot = palm.xmat.reshape(3, 3)
    out = np.empty((3, 2, 3))
    for i, f in enumerate(("thumb", "index", "middle")):
        body = d.body(f"{f}_dist")
        gid = m.geom(f"{f}_pad").id
        length = 2.0 * float(m.geom_size[gid, 1])
        radius = float(m.geom_size[gid, 0])
        u = s_thumb if f == "thumb" else s_finger
        # u <= 1: on the palmar face at u * length; beyond 1: round the tip's cap, the
        # normal turned (u - 1) rad from the palmar face toward the tip.
        s, psi = (u, 0.0) if u <= 1.0 else (1.0, u - 1.0)
        n_local = np.array([math.sin(psi), 0.0, -math.cos(psi)])
        brot = body.xmat.reshape(3, 3)
        point = body.xpos + brot @ (np.array([s * length, 0.0, 0.0]) + radius * n_local)
        out[i, 0] = rot.T @ (point - palm.xpos)
        out[i, 1] = rot.T @ (brot @ n_local)
    return out


_NON_PAD = ("index_prox_geom", "middle_prox_geom", "thumb_prox_geom", "thumb_meta", "palm_geom")


def _pads_touch_first(
    m: mujoco.MjModel, d: mujoco.MjData, c: float, x: np.ndarray, centre_palm: np.ndarray
) -> bool:
    """True if, closing along the free path to x, no phalanx other than the pads comes
    within 1 mm of the object placed at centre_palm (palm frame)."""
    obj = m.body("object").id
    qadr = m.jnt_qposadr[m.body_jntadr[obj]]
    geoms = [m.geom(n).id for n in _NON_PAD]
    target = m.geom("object_geom").id
    for frac in (0.6, 0.8, 1.0):
        _pad_points(m, d, c, [x[0] * frac, x[1] * frac, x[2]])
        palm = d.body("palm")
        d.qpos[qadr : qadr + 3] = palm.xpos + palm.xmat.reshape(3, 3) @ centre_palm
        d.qpos[qadr + 3 : qadr + 7] = (1.0, 0.0, 0.0, 0.0)
        mujoco.mj_kinematics(m, d)
        for g in geoms:
            if mujoco.mj_geomDistance(m, d, g, target, 0.01, None) < 0.001:
                return False
    return True


def _touch_angle(
    m: mujoco.MjModel, d: mujoco.MjData, c: float, fingers: tuple[str, ...], limit: float
) -> float:
    """The MCP angle at which the first of fingers (closing together along the free path,
    PIP = c * MCP) comes within 0.5 mm of the object; limit if none does."""
    target = m.geom("object_geom").id
    geoms = [m.geom(f"{f}_{g}").id for f in fingers for g in ("prox_geom", "pad")]
    for q in np.linspace(0.0, limit, 120):
        for f in fingers:
            d.joint(f"{f}_mcp").qpos = q
            d.joint(f"{f}_pip").qpos = q * c
        mujoco.mj_kinematics(m, d)
        if any(mujoco.mj_geomDistance(m, d, g, target, 0.01, None) < 0.0005 for g in geoms):
            return float(q)
    return limit


def _wrap_angle(
    m: mujoco.MjModel, d: mujoco.MjData, c: float, finger: str, q1: float, limit: float
) -> float | None:
    """With the MCP held at q1 (its proximal phalanx on the object), the PIP angle at which
    the distal pad comes within 0.5 mm of the object: how an underactuated finger wraps once
    its proximal phalanx is stopped. None if the pad is already there (the free path's c q1)."""
    target = m.geom("object_geom").id
    pad = m.geom(f"{finger}_pad").id
    d.joint(f"{finger}_mcp").qpos = q1
    for q2 in np.linspace(c * q1, limit, 120):
        d.joint(f"{finger}_pip").qpos = q2
        mujoco.mj_kinematics(m, d)
        if mujoco.mj_geomDistance(m, d, pad, target, 0.01, None) < 0.0005:
            return None if q2 == c * q1 else float(q2)
    return float(limit)


def _plan_power(cfg: SceneConfig) -> GraspPlan:
    """A power grasp: the object against the palm just in front of the thumb, every finger
    closed along its free path until it touches, then wrapped until its pad touches too."""
    hand, o = cfg.hand, cfg.obj
    r = o.half_extent(0)
    x = max(0.012, hand.thumb.base_m[0] + hand.thumb.radius_m + r + 0.003)
    pos = (x, 0.0, -hand.palm_half_m[2] - r - PALM_GAP_M)
    aa = math.radians(25)
    plan = GraspPlan(pos, aa, FINGER_NAMES)
    m = mujoco.MjModel.from_xml_string(scene_xml(cfg, plan))
    d = mujoco.MjData(m)
    d.joint("thumb_aa").qpos = aa
    c = hand.pip_curl_ratio
    full = hand.slider_travel_m / hand.slider_per_mcp_m
    limit = min(full, math.radians(hand.mcp_range_deg))
    curl = {f: _touch_angle(m, d, c, (f,), limit) for f in ("index", "thumb", "ring")}
    pip_limit = math.radians(hand.pip_range_deg)
    wrap = {f: _wrap_angle(m, d, c, f, curl[f], pip_limit) for f in curl}
    return GraspPlan(
        pos,
        aa,
        FINGER_NAMES,
        curl["index"],
        curl["thumb"],
        curl["ring"],
        finger_pip_rad=wrap["index"],
        thumb_pip_rad=wrap["thumb"],
        ring_pip_rad=wrap["ring"],
    )


@functools.cache
def plan_grasp(object_name: str, grasp: str, hand: HandParams) -> GraspPlan:
    """Place the object where the grasp's fingertips meet its sides (_solve_plan), once per
    object, grasp, hand and version of the code: a plan takes 16 SLSQP starts (1-3 s), so
    it is kept on disk (controllers.jit.cache_dir) for every later process and worker.

    Raises:
        SceneError: the hand cannot reach both sides of the object.
    """
    key = f"{object_name}|{grasp}|{OBJECTS[object_name]!r}|{hand!r}"
    path = cache_dir("plans") / f"{hashlib.sha256(key.encode()).hexdigest()[:24]}.json"
    try:
        saved = json.loads(path.read_text())
    except (OSError, ValueError):
        saved = None
    if saved is not None and saved.get("key") == key:
        if "error" in saved:
            raise SceneError(saved["error"])
        return _plan_from(saved["plan"])
    try:
        plan = _solve_plan(object_name, grasp, hand)
        entry: dict[str, object] = {"key": key, "plan": dataclasses.asdict(plan)}
    except SceneError as e:
        _write_atomic(path, json.dumps({"key": key, "error": str(e)}))
        raise
    _write_atomic(path, json.dumps(entry))
    return plan


def _plan_from(d: dict[str, object]) -> GraspPlan:
    """A GraspPlan from its JSON (lists back to tuples; floats round-trip exactly)."""
    return GraspPlan(**{k: tuple(v) if isinstance(v, list) else v for k, v in d.items()})  # type: ignore[arg-type]


def _write_atomic(path: Path, text: str) -> None:
    """Write via a temporary file and a rename: parallel workers never see half a plan."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(text)
        os.replace(tmp, path)
    except OSError:
        pass  # a read-only cache folder: plan again next time


def _solve_plan(object_name: str, grasp: str, hand: HandParams) -> GraspPlan:
    """Place the object where the grasp's fingertips meet its sides.

    For bi- and tri-digital grasps, solve for the finger curl, thumb curl and thumb A/A angle
    that put the pads at the object's mid height on opposite sides of it. A power grasp puts
    the object against the palm, fingers and thumb wrapping it.
    """
    o = OBJECTS[object_name]
    fingers = GRASP_FINGERS[grasp]
    cfg = SceneConfig(object_name, grasp, hand)
    if grasp == "power":
        return _plan_power(cfg)
    m = mujoco.MjModel.from_xml_string(scene_xml(cfg, GraspPlan((0.1, 0.0, -0.1), 0.0, fingers)))
    d = mujoco.MjData(m)
    index_y = hand.fingers[0].base_m[1]
    middle_y = hand.fingers[1].base_m[1]
    target_y = index_y if grasp == "bi" else 0.5 * (index_y + middle_y)
    # The object's vertical axis runs along palm y, so each pad meets the full radius.
    half = o.half_extent(0)
    c = hand.pip_curl_ratio

    def centres(x: np.ndarray) -> np.ndarray:
        """Where each pad would put the object's axis: R along its inward normal."""
        tips = _pad_points(m, d, c, x)
        return tips[:2, 0] + half * tips[:2, 1]

    def placement(x: np.ndarray) -> np.ndarray:
        """Zero when both pads touch the object's surface, centred on the grasp's fingers."""
        thumb, index = centres(x)
        return np.array([index[0] - thumb[0], index[2] - thumb[2], thumb[1] - target_y])

    def opposition(x: np.ndarray) -> float:
        """Cosine between the pad normals, -1 when antipodal: a pinch whose normal forces
        cancel needs friction only for the weight, any tilt squeezes it toward the palm."""
        tips = _pad_points(m, d, c, x)
        return float(tips[0, 1] @ tips[1, 1])

    # Several starts: the pads can meet near the palm or far from it; keep the solutions
    # that clear the palm and take the one whose pad normals oppose best.
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    clear = -hand.palm_half_m[2] - 0.002
    bounds = [(0.0, 1.65), (0.0, 1.65), (-0.17, 1.0), (0.15, PAD_REACH), (0.15, PAD_REACH)]
    # Starts on the pads' faces and on their tip caps (the objective has a kink between).
    # One BLAS thread: SLSQP's linear algebra sums in a thread-count-dependent order, and the
    # plan (so every trial) must be the same in this process, a worker or a Ray task.
    for a0, b0, u0 in itertools.product((0.3, 0.7, 1.1, 1.5), (0.3, 0.7, 1.1, 1.5), (0.6, 1.3)):
        with threadpool_limits(limits=1):
            sol = minimize(
                opposition,
                x0=[a0, b0, 0.1, u0, u0],
                method="SLSQP",
                bounds=bounds,
                constraints=[{"type": "eq", "fun": placement}],
                options={"maxiter": 200, "ftol": 1e-9},
            )
        if np.max(np.abs(placement(sol.x))) > 1e-4:
            continue
        centre = centres(sol.x).mean(axis=0)
        centre[1] = target_y
        if centre[2] + half > clear:
            continue
        if not _pads_touch_first(m, d, c, sol.x, centre):
            continue
        score = opposition(sol.x)
        if best is None or score < best[0]:
            best = (score, sol.x.copy(), centre)
    if best is None:
        raise SceneError(f"grasp: the hand cannot reach both sides of the {object_name} ({grasp})")
    score, x, centre = best
    pos = (float(centre[0]), target_y, float(centre[2]))
    return GraspPlan(
        pos,
        float(x[2]),
        fingers,
        float(x[0]),
        float(x[1]),
        contact_u=(float(x[3]), float(x[4])),
        opposition_deg=math.degrees(math.acos(max(-1.0, min(1.0, score)))),
    )
