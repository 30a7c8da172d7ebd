"""Grasp quality (seed 002 Sec. VI): edge wrenches, force closure and epsilon of known
grasps, and the contacts read from MuJoCo."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from grasplab.sim import quality


def test_edge_wrenches_have_unit_normal_force_and_scaled_torque() -> None:
    p = np.array([[0.0, 0.0, 0.05]])
    n = np.array([[0.0, 0.0, -1.0]])
    w = quality.primitive_wrenches(p, n, 0.5, np.zeros(3), 0.05, edges=4)
    assert w.shape == (4, 6)
    f, tau = w[:, :3], w[:, 3:]
    np.testing.assert_allclose(f @ n[0], 1.0)  # unit normal component
    np.testing.assert_allclose(np.linalg.norm(f - n[0], axis=1), 0.5)  # tangential mu
    # tau / L = (0, 0, 0.05) x f / 0.05 = (-f_y, f_x, 0).
    np.testing.assert_allclose(tau, np.column_stack([-f[:, 1], f[:, 0], 0 * f[:, 0]]), atol=1e-15)


def test_ball_radius_of_known_polytopes() -> None:
    eye = np.eye(6)
    # Cross-polytope conv{+-e_i}: facets x . s = 1 with s in {+-1}^6, distance 1 / sqrt(6).
    assert quality.ball_radius(np.vstack([eye, -eye])) == pytest.approx(1 / math.sqrt(6))
    cube = np.array(np.meshgrid(*[[-1.0, 1.0]] * 6)).reshape(6, -1).T
    assert quality.ball_radius(cube) == pytest.approx(1.0)
    assert quality.ball_radius(cube + 1.0) == 0.0  # origin on a corner: not inside
    flat = cube.copy()
    flat[:, 5] = 0.0  # a 5D cube in 6D: no ball fits
    assert quality.ball_radius(flat) == 0.0
    assert quality.ball_radius(eye) == 0.0  # six points cannot enclose a 6D ball


def _on_sphere(dirs: list[tuple[float, float, float]], r: float = 0.04) -> tuple[np.ndarray, ...]:
    d = np.array(dirs, dtype=float)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return r * d, -d  # points on the surface, normals into the sphere


EQUATOR = [(math.cos(a), math.sin(a), 0.0) for a in (0.0, 2 * math.pi / 3, 4 * math.pi / 3)]
TETRA = [(1.0, 1.0, 1.0), (1.0, -1.0, -1.0), (-1.0, 1.0, -1.0), (-1.0, -1.0, 1.0)]


def test_two_antipodal_point_contacts_are_not_force_closure() -> None:
    # Point contacts with friction on the x axis: every force passes through the axis, so
    # no wrench has a torque about it; the wrench set is 5-dimensional and the hull is flat.
    p, n = _on_sphere([(1.0, 0.0, 0.0), (-1.0, 0.0, 0.0)])
    w = quality.primitive_wrenches(p, n, 1.0, np.zeros(3), 0.04)
    assert np.allclose(w[:, 3], 0.0)
    assert quality.epsilon(p, n, 1.0, np.zeros(3), 0.04) == (False, 0.0)


def test_three_contacts_round_the_equator_need_friction() -> None:
    p, n = _on_sphere(EQUATOR)
    fc, eps = quality.epsilon(p, n, 0.5, np.zeros(3), 0.04)
    assert fc and eps > 0.0
    # Frictionless, all normals pass through the centre: no torque at all.
    assert quality.epsilon(p, n, 0.0, np.zeros(3), 0.04) == (False, 0.0)
    eps_mu = [quality.epsilon(p, n, mu, np.zeros(3), 0.04)[1] for mu in (0.2, 0.4, 0.8)]
    assert eps_mu[0] < eps_mu[1] < eps_mu[2]  # wider cones, larger hull


def test_epsilon_is_at_most_the_hulls_support_in_any_direction() -> None:
    p, n = _on_sphere(TETRA)
    w = quality.primitive_wrenches(p, n, 0.4, np.zeros(3), 0.04)
    fc, eps = quality.epsilon(p, n, 0.4, np.zeros(3), 0.04)
    assert fc
    u = np.random.default_rng(0).standard_normal((500, 6))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    # The ball of radius eps lies in the hull, so eps <= max_i w_i . u for every unit u.
    assert eps <= (w @ u.T).max(axis=0).min() + 1e-12


def test_epsilon_invariant_to_moving_and_scaling_the_whole_grasp() -> None:
    p, n = _on_sphere(TETRA)
    c = np.zeros(3)
    eps = quality.epsilon(p, n, 0.4, c, 0.04)[1]
    shift = np.array([0.3, -0.1, 0.2])
    assert quality.epsilon(p + shift, n, 0.4, c + shift, 0.04)[1] == pytest.approx(eps)
    # Twice the size with twice the torque scale: same dimensionless wrenches.
    assert quality.epsilon(2 * p, n, 0.4, c, 0.08)[1] == pytest.approx(eps)


def test_epsilon_of_a_rotated_grasp_is_bracketed_by_the_cone_linearisation() -> None:
    # The m-edge cone of radius mu contains the round cone of radius mu cos(pi/m), which
    # contains the m-edge cone of that radius in any orientation about the normal: so a
    # rotated grasp's epsilon lies between those of the unrotated one at mu cos(pi/m) and
    # at mu / cos(pi/m), whatever tangent basis the rotation gives each contact.
    p, n = _on_sphere(TETRA)
    mu, m = 0.4, 8
    a, b = 0.7, 1.9
    rz = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, math.cos(b), -math.sin(b)], [0, math.sin(b), math.cos(b)]])
    r = rz @ rx
    c = np.zeros(3)
    rotated = quality.epsilon(p @ r.T, n @ r.T, mu, c, 0.04, m)[1]
    lo = quality.epsilon(p, n, mu * math.cos(math.pi / m), c, 0.04, m)[1]
    hi = quality.epsilon(p, n, mu / math.cos(math.pi / m), c, 0.04, m)[1]
    assert lo <= rotated + 1e-12 and rotated <= hi + 1e-12


def test_contacts_all_on_one_side_are_not_force_closure() -> None:
    # Four contacts near the bottom of a sphere, normals 30 deg off vertical: with mu 0.5
    # (cone half-angle 26.6 deg) every edge force has an upward component; nothing pulls down.
    s = math.sin(math.radians(30.0))
    dirs = [(s, 0.0, -1.0), (-s, 0.0, -1.0), (0.0, s, -1.0), (0.0, -s, -1.0)]
    p, n = _on_sphere(dirs)
    w = quality.primitive_wrenches(p, n, 0.5, np.zeros(3), 0.04)
    assert (w[:, 2] > 0.0).all()
    assert quality.epsilon(p, n, 0.5, np.zeros(3), 0.04) == (False, 0.0)
    assert quality.epsilon(np.zeros((0, 3)), np.zeros((0, 3)), 0.5, np.zeros(3), 0.04) == (
        False,
        0.0,
    )


# --- true contacts from MuJoCo ------------------------------------------------------------


def _pressed(object_shape: str) -> tuple[mujoco.MjModel, mujoco.MjData, int]:
    """An object resting 0.5 mm into the floor and pressed 0.5 mm from +x by a fixed pad of
    the other shape. MuJoCo orders a pair by geom type (sphere before box), so the object is
    geom1 as a sphere and geom2 as a box."""
    pad_shape = "box" if object_shape == "sphere" else "sphere"
    size = {"sphere": "0.01", "box": "0.01 0.01 0.01"}[object_shape]
    pad_size = {"box": "0.005 0.02 0.02", "sphere": "0.005"}[pad_shape]
    xml = f"""<mujoco><worldbody><geom type="plane" size="1 1 0.1"/>
      <body name="object" pos="0 0 0.0095"><freejoint/>
        <geom type="{object_shape}" size="{size}" friction="0.6 0 0" priority="2"/></body>
      <body name="pad" pos="0.0145 0 0.0095">
        <geom type="{pad_shape}" size="{pad_size}" friction="1.0 0 0" priority="1"/></body>
    </worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    return m, d, m.body("object").id


@pytest.mark.parametrize("object_shape", ["sphere", "box"])
def test_contacts_point_into_the_object_and_skip_the_floor(object_shape: str) -> None:
    m, d, obj = _pressed(object_shape)
    assert d.ncon > 1  # the floor touches the object too, but it is not the hand
    cs = quality.contacts(m, d, obj)
    assert len(cs) == 1
    pos, normal, mu = cs[0]
    np.testing.assert_allclose(normal, [-1.0, 0.0, 0.0], atol=1e-9)  # from the pad inward
    assert pos[0] == pytest.approx(0.00975, abs=1e-4)  # mid-penetration
    assert mu == pytest.approx(0.6)  # the higher-priority geom's friction, the object's


def test_the_probe_pressing_the_object_is_not_a_grasp_contact() -> None:
    """The arm's probe (a body on slides now, not a mocap body) pushes the object; its
    contact is a disturbance, not part of the grasp's wrench space. The same press by a
    body of another name is a hand contact."""

    def press(body: str) -> list[quality.Contact]:
        xml = f"""<mujoco><worldbody><geom type="plane" size="1 1 0.1"/>
          <body name="object" pos="0 0 0.0095"><freejoint/>
            <geom type="sphere" size="0.01" friction="0.6 0 0" priority="2"/></body>
          <body name="{body}" pos="0.0145 0 0.0095"><joint type="slide" axis="1 0 0"/>
            <geom type="box" size="0.005 0.02 0.02" friction="1.0 0 0" priority="1"/></body>
        </worldbody></mujoco>"""
        m = mujoco.MjModel.from_xml_string(xml)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        assert d.ncon > 1  # the floor and the pressing body both touch the object
        return quality.contacts(m, d, m.body("object").id)

    assert len(press("pad")) == 1
    assert press("probe") == []
