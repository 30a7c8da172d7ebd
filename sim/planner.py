"""The grasp planner: where the object sits in the palm and how far each finger curls until
its pad touches, found on the hand's own kinematics (the touch pose the laws' references
x_ds start from; seed 000 Table 3's slider positions)."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
from scipy.optimize import brentq, minimize, root

from grasplab.core.signals import N_SENSED
from grasplab.sim import vec3
from grasplab.sim.fingers import pad_point
from grasplab.sim.hand import FINGER_NAMES, SENSED, HandParams
from grasplab.sim.mjcf import scene_xml
from grasplab.sim.objects import OBJECTS
from grasplab.sim.scene import GRASP_FINGERS, GraspPlan, SceneConfig, SceneError

# A power grasp holds the object against the palm: the palm is the surface the fingers press
# it onto. Planned 3 mm off it, the fingers' forces were not in balance while the weld held
# the object, and at release the object moved the 3 mm to the palm, away from proximal
# phalanges that stay where they stopped (the joints stick): the grasp fell apart.
PALM_GAP_M = 0.0002

# Contact places the planner may use: the pad's palmar face (0.15-1) and its tip cap up to
# 0.8 rad from the palmar face (a pen is pinched between the tips).
PAD_REACH = 1.8

# The solvers' settings: MINPACK's relative tolerance on the curls, 1e-12; Nelder-Mead's on
# the contact places, 1e-7 of a pad's length (3 nm).
_ROOT = {"xtol": 1e-12}
_NELDER_MEAD = {"xatol": 1e-7, "fatol": 1e-13, "maxiter": 400}
# A plan's angles (rad) and contact places (pad lengths) are kept to 6 decimals: 1e-6 rad
# moves a fingertip by 0.1 um, a thousandth of an encoder count (0.1 mm).
PLAN_DECIMALS = 6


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
    a, b, aa = float(x[0]), float(x[1]), float(x[2])
    s_thumb, s_finger = (x[3], x[4]) if len(x) > 3 else (0.7, 0.7)
    for f, q in (("index", a), ("middle", a), ("thumb", b)):
        d.joint(f"{f}_mcp").qpos = q
        d.joint(f"{f}_pip").qpos = q * c
    d.joint("thumb_aa").qpos = aa
    mujoco.mj_kinematics(m, d)
    palm = d.body("palm")
    rot = palm.xmat
    out = np.empty((N_SENSED, 2, 3))
    for i, f in enumerate(SENSED):
        body = d.body(f"{f}_dist")
        gid = m.geom(f"{f}_pad").id
        length = 2.0 * float(m.geom_size[gid, 1])
        radius = float(m.geom_size[gid, 0])
        u = s_thumb if f == "thumb" else s_finger
        local, n_local = pad_point(float(u), length, radius)
        brot = body.xmat
        point = vec3.add(body.xpos, vec3.rotate(brot, local))
        out[i, 0] = vec3.rotate_back(rot, vec3.sub(point, palm.xpos))
        out[i, 1] = vec3.rotate_back(rot, vec3.rotate(brot, n_local))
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
        d.qpos[qadr : qadr + 3] = vec3.add(palm.xpos, vec3.rotate(palm.xmat, centre_palm))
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


def _place_object(m: mujoco.MjModel, d: mujoco.MjData, centre_palm: tuple[float, ...]) -> None:
    """Put the object (upright) at centre_palm, in the palm frame of the pose in d."""
    qadr = m.jnt_qposadr[m.body_jntadr[m.body("object").id]]
    palm = d.body("palm")
    d.qpos[qadr : qadr + 3] = vec3.add(palm.xpos, vec3.rotate(palm.xmat, centre_palm))
    d.qpos[qadr + 3 : qadr + 7] = (1.0, 0.0, 0.0, 0.0)
    mujoco.mj_kinematics(m, d)


def touch_on_path(
    m: mujoco.MjModel,
    d: mujoco.MjData,
    hand: HandParams,
    finger: str,
    centre_palm: tuple[float, ...],
    thumb_aa_rad: float,
) -> tuple[float, float, np.ndarray]:
    """Close one finger along its free path (PIP = c * MCP) onto the object placed at
    centre_palm until it touches (brentq on the distance, to 1e-9 rad).

    Returns:
        the MCP angle at the touch (rad), where along the distal pad it touches
        (GraspPlan.contact_u), and the touch point in the palm frame.

    Raises:
        SceneError: the finger touches at once, touches first with another phalanx than
            its pad, or does not reach the object within its travel.
    """
    c = hand.pip_curl_ratio
    target = m.geom("object_geom").id
    pad, prox = m.geom(f"{finger}_pad").id, m.geom(f"{finger}_prox_geom").id
    fromto = np.zeros(6)

    def distance(q: float, geom: int = -1) -> float:
        d.qpos[:] = 0.0
        d.joint("thumb_aa").qpos = thumb_aa_rad
        d.joint(f"{finger}_mcp").qpos = q
        d.joint(f"{finger}_pip").qpos = c * q
        mujoco.mj_kinematics(m, d)
        _place_object(m, d, centre_palm)
        geoms = (pad, prox) if geom < 0 else (geom,)
        return min(mujoco.mj_geomDistance(m, d, g, target, 0.1, fromto) for g in geoms)

    qs = np.linspace(0.0, hand.mcp_reach_rad(finger), 121)
    gaps = [distance(float(q)) for q in qs]
    if gaps[0] <= 0.0:
        raise SceneError(f"grasp: the {finger} touches the object open")
    hit = next((i for i, g in enumerate(gaps) if g <= 0.0), None)
    if hit is None:
        raise SceneError(f"grasp: the {finger} does not reach the object")
    q = float(brentq(distance, float(qs[hit - 1]), float(qs[hit]), xtol=1e-9))
    if distance(q, pad) > 1e-6:
        raise SceneError(f"grasp: the {finger} touches the object first off its pad")
    # Where the pad touches, in the distal body's frame: along its face, or round the cap.
    body = d.body(f"{finger}_dist")
    local = vec3.rotate_back(body.xmat, vec3.sub(fromto[:3], body.xpos))
    length = 2.0 * float(m.geom_size[pad, 1])
    along = float(local[0]) / length
    u = along if along <= 1.0 else 1.0 + math.atan2(float(local[0]) - length, -float(local[2]))
    palm = d.body("palm")
    point = np.asarray(vec3.rotate_back(palm.xmat, vec3.sub(fromto[3:], palm.xpos)))
    return q, round(u, PLAN_DECIMALS), point


def plan_placed(object_name: str, grasp: str, hand: HandParams, like: GraspPlan) -> GraspPlan:
    """A pinch (bi or tri) of an object placed with its axis where another object's pinch
    is planned (like): each finger closes on its free path until it touches, the index and
    middle to whichever touches first, the thumb turned as in that plan.

    Raises:
        SceneError: a finger touches off its pad or not at all (touch_on_path).
    """
    cfg = SceneConfig(object_name, grasp, hand)
    centre, aa = like.object_pos_palm_m, like.thumb_aa_rad
    m = mujoco.MjModel.from_xml_string(scene_xml(cfg, like))
    d = mujoco.MjData(m)
    fingers = GRASP_FINGERS[cfg.grasp]
    touches = {f: touch_on_path(m, d, hand, f, centre, aa) for f in fingers}
    finger = min((touches[f] for f in fingers if f != "thumb"), key=lambda t: t[0])
    thumb = touches["thumb"]
    # The opposition: the angle between the normals from the object's axis (palm y) to the
    # thumb's and the finger's touch points.
    (tx, _, tz), (ix, _, iz) = (np.subtract(t[2], centre) for t in (thumb, finger))
    cos = (tx * ix + tz * iz) / math.hypot(tx, tz) / math.hypot(ix, iz)
    return GraspPlan(
        centre,
        aa,
        fingers,
        round(finger[0], PLAN_DECIMALS),
        round(thumb[0], PLAN_DECIMALS),
        contact_u=(thumb[1], finger[1]),
        opposition_deg=round(math.degrees(math.acos(max(-1.0, min(1.0, cos)))), 6),
    )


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
    curl = {
        f: _touch_angle(m, d, c, (f,), hand.mcp_reach_rad(f)) for f in ("index", "thumb", "ring")
    }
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


def solve_plan(
    object_name: str, grasp: str, hand: HandParams, like: GraspPlan | None = None
) -> GraspPlan:
    """Place the object where the grasp's fingertips meet its sides.

    For bi- and tri-digital grasps, solve for the finger curl, thumb curl and thumb A/A angle
    that put the pads at the object's mid height on opposite sides of it. A power grasp puts
    the object against the palm, fingers and thumb wrapping it.

    Args:
        like: for an object placed like another (ObjectSpec.placed_like), that object's plan
            for the grasp (sim.plans.plan_grasp gives it): the pinch is planned on its place
            (plan_placed). Not used for a power grasp.

    Raises:
        SceneError: the hand cannot reach the grasp.
        ValueError: an object placed like another, pinched, without that one's plan.
    """
    o = OBJECTS[object_name]
    fingers = GRASP_FINGERS[grasp]
    cfg = SceneConfig(object_name, grasp, hand)
    if grasp == "power":
        return _plan_power(cfg)
    if o.placed_like is not None:
        if like is None:
            raise ValueError(f"{object_name} is placed like {o.placed_like}: give its plan")
        return plan_placed(object_name, grasp, hand, like)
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
        return vec3.dot(tips[0, 1], tips[1, 1])

    # Two levels, each on library code that runs the same arithmetic on every machine
    # (SLSQP, used before, runs on the CPU's BLAS kernel and from some starts reached other
    # optima on other kernels): for contact places u on the pads, MINPACK's hybrid Powell
    # root (no BLAS) puts both pads on the object; Nelder-Mead over u (no BLAS) seeks the
    # best opposition. Several starts: the pads can meet near the palm or far from it.
    curls = [(0.0, 1.65), (0.0, 1.65), (-0.17, 1.0)]

    def touch(u: np.ndarray, start: tuple[float, float, float]) -> np.ndarray | None:
        """x with contact places u whose pads touch both sides; None if none near start
        lies within the joints' ranges."""
        sol = root(lambda q: placement(np.concatenate([q, u])), start, method="hybr", options=_ROOT)
        x = np.concatenate([sol.x, u])
        if not sol.success or float(np.max(np.abs(placement(x)))) > 1e-9:
            return None
        if any(not lo <= float(v) <= hi for v, (lo, hi) in zip(sol.x, curls, strict=True)):
            return None
        return x

    best: tuple[float, np.ndarray] | None = None
    clear = -hand.palm_half_m[2] - 0.002
    # Starts on the pads' faces and on their tip caps (the objective has a kink between);
    # starts whose first touch is the same (the same branch of the solution) run once.
    seen: set[tuple[float, ...]] = set()
    for a0, b0, u0 in itertools.product((0.3, 0.7, 1.1, 1.5), (0.3, 0.7, 1.1, 1.5), (0.6, 1.3)):
        first = touch(np.array([u0, u0]), (a0, b0, 0.1))
        if first is None:
            continue
        branch = tuple(round(float(v), 6) for v in first)
        if branch in seen:
            continue
        seen.add(branch)
        # Each root starts from the last touch found: the search follows the branch.
        last = [(float(first[0]), float(first[1]), float(first[2]))]

        def cost(u: np.ndarray, last: list[tuple[float, float, float]] = last) -> float:
            x = touch(u, last[0])
            if x is None:
                return 2.0  # worse than any cosine
            last[0] = (float(x[0]), float(x[1]), float(x[2]))
            return opposition(x)

        res = minimize(
            cost,
            x0=[u0, u0],
            method="Nelder-Mead",
            bounds=[(0.15, PAD_REACH)] * 2,
            options=_NELDER_MEAD,
        )
        x = touch(np.asarray(res.x, dtype=float), last[0])
        if x is None:
            continue
        thumb, index = centres(x)
        centre = 0.5 * (thumb + index)
        centre[1] = target_y
        if centre[2] + half > clear or not _pads_touch_first(m, d, c, x, centre):
            continue
        score = opposition(x)
        if best is None or score < best[0]:
            best = (score, x)
    if best is None:
        raise SceneError(f"grasp: the hand cannot reach both sides of the {object_name} ({grasp})")
    # The plan to PLAN_DECIMALS, its place recomputed from there by the same arithmetic.
    plan_x = np.array([round(float(v), PLAN_DECIMALS) + 0.0 for v in best[1]])  # no -0.0
    thumb, index = centres(plan_x)
    score = opposition(plan_x)
    a, b, aa, u_thumb, u_finger = plan_x.tolist()
    return GraspPlan(
        (0.5 * float(thumb[0] + index[0]), target_y, 0.5 * float(thumb[2] + index[2])),
        aa,
        fingers,
        a,
        b,
        contact_u=(u_thumb, u_finger),
        opposition_deg=round(math.degrees(math.acos(max(-1.0, min(1.0, score)))), 6),
    )
