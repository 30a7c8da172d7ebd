"""Grasp quality from the sim's true contacts: force closure and epsilon (seed 002 Sec. VI).

Epsilon is the radius of the largest wrench-space ball centred at the origin that fits in
the grasp wrench space (GWS), Ferrari and Canny's epsilon_1, the measure GraspIt! reports
and seed 002 rates its grasps by ("the unit grasp wrench space"). Each point contact with
Coulomb friction contributes its friction cone linearised with m edges; every edge has a
unit normal component (the normal forces sum to at most one: the L1 GWS is the convex hull
of all the contacts' edge wrenches). A wrench is (f, tau / L): torques about the object's
centre of mass are divided by a characteristic length L so that both halves are in
newtons; grasp_quality() takes L as the object's radius (the largest distance of its
bounding spheres from the centre of mass), the normalisation GraspIt! uses, so that
epsilon does not change with the units or the size of a scaled grasp.
The contacts are point contacts with friction: MuJoCo's torsional and rolling friction
(condim 4 and 6) are left out, which can only make epsilon smaller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from grasplab.sim import vec3

# The origin counts as inside the hull when it is this far from every facet, relative to
# the largest wrench; below it, the grasp sits on the boundary (not force closure).
_INSIDE_TOL = 1e-9
Contact = tuple[np.ndarray, np.ndarray, float]


@dataclass(frozen=True)
class Quality:
    """A grasp's quality from its true contacts."""

    force_closure: bool
    epsilon: float
    n_contacts: int
    torque_scale_m: float


def contacts(model: mujoco.MjModel, data: mujoco.MjData, object_body_id: int) -> list[Contact]:
    """The object's active contacts with the hand: (position, normal into the object, mu).

    The object is its body and the bodies inside it (a giving wall's plates). The hand is
    every body that is not the object, not the world (floor), not a mocap body
    (the support) and not the probe (the arm's tool, sim.perturb.ProbeArm): fingers and palm,
    whose contacts all belong to the grasp. A contact
    counts when it carries a positive normal force (MuJoCo also lists contacts inside a
    margin that push nothing). MuJoCo's frame normal points from geom1 to geom2, so it is
    flipped when the object is geom1. mu is the contact's sliding friction, after MuJoCo's
    priority/max mixing of the two geoms.
    """
    out: list[Contact] = []
    force = np.zeros(6)
    probe = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "probe")  # -1 if none
    for i in range(data.ncon):
        c = data.contact[i]
        if c.efc_address < 0:
            continue
        b1, b2 = int(model.geom_bodyid[c.geom1]), int(model.geom_bodyid[c.geom2])
        # A giving wall's plates (sim.surfaces.wall_xml) are bodies inside the object's.
        b1 = object_body_id if int(model.body_rootid[b1]) == object_body_id else b1
        b2 = object_body_id if int(model.body_rootid[b2]) == object_body_id else b2
        if object_body_id not in (b1, b2):
            continue
        other = b2 if b1 == object_body_id else b1
        if other in (0, probe, object_body_id) or model.body_mocapid[other] >= 0:
            continue
        mujoco.mj_contactForce(model, data, i, force)
        if force[0] <= 0.0:
            continue
        normal = np.array(c.frame[:3], dtype=float)
        if b1 == object_body_id:
            normal = -normal
        out.append((np.array(c.pos, dtype=float), normal, float(c.friction[0])))
    return out


def _tangents(n: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors that complete n to a right-handed orthonormal frame."""
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(n, a)
    t1 /= vec3.norm(t1)
    return t1, np.cross(n, t1)


def primitive_wrenches(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float | np.ndarray,
    centre: np.ndarray,
    torque_scale: float,
    edges: int = 8,
) -> np.ndarray:
    """The edge wrenches of the linearised friction cones, one row (f, (p - c) x f / L)
    per contact and edge: f = n + mu (cos a_j t1 + sin a_j t2), a_j = 2 pi j / edges.

    Args:
        points: contact positions (n, 3), m.
        normals: contact normals into the object (n, 3); normalised here.
        mu: friction coefficient, one for all or one per contact.
        centre: the point torques are taken about (the object's centre of mass), m.
        torque_scale: L, the characteristic length that torques are divided by, m.
        edges: m, edges per linearised cone.

    Returns:
        array (n * edges, 6).
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    nrm = np.atleast_2d(np.asarray(normals, dtype=float))
    mus = np.broadcast_to(np.asarray(mu, dtype=float), (len(p),))
    if edges < 3:
        raise ValueError(f"edges: {edges} must be at least 3")
    if not torque_scale > 0.0:
        raise ValueError(f"torque_scale: {torque_scale!r} must be > 0")
    # The edges' cosines and sines by libm, element by element: numpy's vectorised cos and
    # sin take other code paths (and digits) on CPUs with AVX-512.
    angles = [2.0 * math.pi * j / edges for j in range(edges)]
    cos_a = np.array([math.cos(a) for a in angles])
    sin_a = np.array([math.sin(a) for a in angles])
    rows = []
    for pi, ni, mi in zip(p, nrm, mus, strict=True):
        n = ni / vec3.norm(ni)
        t1, t2 = _tangents(n)
        f = n + mi * (np.outer(cos_a, t1) + np.outer(sin_a, t2))
        tau = np.cross(pi - np.asarray(centre, dtype=float), f) / torque_scale
        rows.append(np.hstack([f, tau]))
    return np.vstack(rows) if rows else np.zeros((0, 6))


def ball_radius(wrenches: np.ndarray) -> float:
    """Radius of the largest origin-centred ball inside the convex hull of the wrenches:
    the smallest distance from the origin to a facet plane; 0 when the origin is not
    strictly inside or the hull is degenerate (fewer than 7 points, or flat in 6D)."""
    w = np.asarray(wrenches, dtype=float)
    dim = w.shape[1] if w.ndim == 2 else 0
    if dim == 0 or len(w) <= dim:
        return 0.0
    scale = float(np.abs(w).max())
    if scale == 0.0 or np.linalg.matrix_rank(w - w.mean(axis=0), tol=1e-9 * scale) < dim:
        return 0.0
    try:
        hull = ConvexHull(w)
    except QhullError:
        return 0.0
    # Facets: normal . x + offset <= 0 inside, unit normals; the distance is -offset.
    dist = float(-hull.equations[:, -1].max())
    return dist if dist > _INSIDE_TOL * scale else 0.0


def epsilon(
    points: np.ndarray,
    normals: np.ndarray,
    mu: float | np.ndarray,
    centre: np.ndarray,
    torque_scale: float,
    edges: int = 8,
) -> tuple[bool, float]:
    """Force closure and epsilon_1 of point contacts with friction (arguments as for
    primitive_wrenches). Force closure: the origin is strictly inside the GWS, so the
    contacts can resist any wrench. Degenerate sets give (False, 0.0)."""
    if len(np.atleast_2d(np.asarray(points, dtype=float))) == 0:
        return False, 0.0
    eps = ball_radius(primitive_wrenches(points, normals, mu, centre, torque_scale, edges))
    return eps > 0.0, eps


def object_radius(model: mujoco.MjModel, data: mujoco.MjData, object_body_id: int) -> float:
    """The object's characteristic length L: the largest distance from its centre of mass
    to the far side of one of its geoms' bounding spheres, m."""
    com = data.xipos[object_body_id]
    geoms = np.flatnonzero(model.geom_bodyid == object_body_id)
    if len(geoms) == 0:
        raise ValueError(f"body {object_body_id} has no geoms")
    return float(max(vec3.norm(data.geom_xpos[g] - com) + model.geom_rbound[g] for g in geoms))


def grasp_quality(
    model: mujoco.MjModel, data: mujoco.MjData, object_body_id: int, edges: int = 8
) -> Quality:
    """Force closure and epsilon of the current grasp, from the true contacts, torques about
    the object's centre of mass over its radius (object_radius)."""
    cs = contacts(model, data, object_body_id)
    scale = object_radius(model, data, object_body_id)
    if not cs:
        return Quality(False, 0.0, 0, scale)
    pts = np.array([c[0] for c in cs])
    nrm = np.array([c[1] for c in cs])
    mus = np.array([c[2] for c in cs])
    fc, eps = epsilon(pts, nrm, mus, data.xipos[object_body_id], scale, edges)
    return Quality(fc, eps, len(cs), scale)
