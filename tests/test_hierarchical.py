"""Seed 001's hierarchical controller, its baseline and pose GMM, against hand-worked numbers."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from grasplab.app.rig import Rig
from grasplab.controllers.hierarchical import (
    HierarchicalController,
    HierarchicalParams,
    bounds_penalty,
    centroid,
    contact_offsets,
    contact_penalty,
    edge_lengths,
    grip_strength,
    object_angle,
    partition,
    resultant,
    u_limits,
)
from grasplab.controllers.posegmm import TRI_CONTROLLABLE, TRI_OBJECT, PoseModel
from grasplab.controllers.threshold import ThresholdController, ThresholdParams, thresholds
from grasplab.core.signals import (
    INDEX,
    MIDDLE,
    THUMB_AA,
    THUMB_FE,
    Command,
    HandGeometry,
    Observation,
)
from grasplab.sim.hand import HandParams
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import World
from tests.conftest import assert_not_crushed

DT = 0.0005
# O, midway between A (middle finger base) and B (thumb base), Fig. 5.
GEO = HandGeometry()  # the default hand, as the world reports it
O_XZ = (0.0225, -0.017)


def _tri_obs() -> Observation:
    obs = Observation()
    obs.sensed_active[:] = True
    obs.drive_active[:] = [True, True, True, True, False]
    obs.drive_max[:] = [0.025, 0.025, 0.025, math.radians(60.0), 0.025]
    obs.drive_min[THUMB_AA] = math.radians(-10.0)
    # A triangle whose centroid lies at O + 2 (0.013, -0.0225): square to OA (see below).
    obs.tip_pos_palm_m[:] = [
        [0.0185, 0.018, -0.072],
        [0.0635, 0.027, -0.057],
        [0.0635, 0.009, -0.057],
    ]
    obs.tip_normal_palm[:] = [[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]]
    obs.tip_to_drive[:] = [7.0, 6.0, 6.0]
    return obs


# --- the laws on numbers -------------------------------------------------------------------


def test_grip_strength_is_eq4() -> None:
    # 2/3 * 2.0 + 1/3 * (0.4 + 0.5) = 1.3333 + 0.3 = 1.6333 N.
    assert grip_strength(2.0, [0.4, 0.5]) == pytest.approx(1.633333333, abs=1e-9)
    # The thumb weighs twice the finger pair: the same sum split differently changes g.
    assert grip_strength(1.0, [1.0, 1.0]) == pytest.approx(4.0 / 3.0)
    assert grip_strength(2.0, [0.0, 0.0]) == pytest.approx(4.0 / 3.0)
    # One opposing finger (n = 1): the same argmin gives the plain mean.
    assert grip_strength(1.0, [2.0]) == pytest.approx(1.5)


def test_resultant_sign_is_eq6() -> None:
    # u = f_ind + f_mid - f_th: fingers pushing harder than the thumb is positive.
    assert resultant(1.0, [0.7, 0.5]) == pytest.approx(0.2)
    assert resultant(1.5, [0.7, 0.5]) == pytest.approx(-0.3)


def test_partition_is_eq8_and_solves_eq7() -> None:
    # g* = 3 N, u* = 0.6 N: f_th = 3 - 0.2 = 2.8 N, f_ind = f_mid = 1.5 + 0.2 = 1.7 N.
    f_th, f_fi = partition(3.0, 0.6)
    assert (f_th, f_fi) == pytest.approx((2.8, 1.7))
    # Back through eqs. 6 and 4: the references give exactly u* and g*.
    assert resultant(f_th, [f_fi, f_fi]) == pytest.approx(0.6)
    assert grip_strength(f_th, [f_fi, f_fi]) == pytest.approx(3.0)
    # The u* range that keeps every reference at 0.3 N: f_th = 3 - u/3 >= 0.3 -> u <= 8.1;
    # f_fi = 1.5 + u/3 >= 0.3 -> u >= -3.6.
    assert u_limits(3.0, 0.3) == pytest.approx((-3.6, 8.1))


def test_the_world_tells_the_law_its_hand_geometry_from_the_hand_model() -> None:
    hand = HandParams(pad_radius_ratio=0.9)
    world = World.build(SceneConfig("cup", "tri", hand=hand))
    obs = Observation()
    world.sense(obs)
    middle = hand.fingers[1]
    geo = obs.hand
    assert geo.middle_base_xz_m == pytest.approx((middle.base_m[0], middle.base_m[2]))
    thumb_mcp_z = hand.thumb.base_m[2] - hand.thumb_metacarpal_m
    assert geo.thumb_base_xz_m == pytest.approx((hand.thumb.base_m[0], thumb_mcp_z))
    assert geo.pad_radius_m[0] == pytest.approx(hand.thumb.radius_m * 0.9)
    assert geo.pad_radius_m[1] == pytest.approx(hand.fingers[0].radius_m * 0.9)
    assert obs.drive_min[THUMB_AA] == pytest.approx(math.radians(hand.thumb_aa_range_deg[0]))
    # The interface's defaults are those of the default hand (pure tests use them).
    default = Observation()
    World.build(SceneConfig("cup", "tri")).sense(default)
    assert default.hand.pad_radius_m == pytest.approx(HandGeometry().pad_radius_m, abs=1e-4)
    assert default.hand.thumb_base_xz_m == pytest.approx(HandGeometry().thumb_base_xz_m)


def test_object_angle_of_known_triangles() -> None:
    tips = _tri_obs().tip_pos_palm_m.tolist()
    c = centroid(tips)
    # Centroid: x = (0.0185 + 2 * 0.0635) / 3 = 0.0485, z = (-0.072 - 2 * 0.057) / 3 = -0.062,
    # i.e. O + 2 (0.013, -0.0225); OA = (0.0225, 0.013), and the dot product is zero.
    assert (c[0], c[2]) == pytest.approx((0.0485, -0.062))
    a_xz, b_xz = GEO.middle_base_xz_m, GEO.thumb_base_xz_m

    def angle(x: float, z: float) -> float:
        return object_angle(x, z, a_xz, b_xz)

    assert angle(c[0], c[2]) == pytest.approx(math.pi / 2)
    # On OA itself: 0; on OB: pi; 60 deg from OA toward the palm side: pi/3.
    ax, az = a_xz
    assert angle(O_XZ[0] + 2 * (ax - O_XZ[0]), O_XZ[1] + 2 * (az - O_XZ[1])) == (
        pytest.approx(0.0, abs=1e-12)
    )
    bx, bz = b_xz
    assert abs(angle(bx - 0.001 * (ax - bx), bz - 0.001 * (az - bz))) == pytest.approx(math.pi)
    a0 = math.atan2(az - O_XZ[1], ax - O_XZ[0]) - math.pi / 3
    assert angle(O_XZ[0] + 0.05 * math.cos(a0), O_XZ[1] + 0.05 * math.sin(a0)) == (
        pytest.approx(math.pi / 3)
    )
    # The object moving toward the thumb (-x) raises alpha_o, as eq. 6's u > 0 should.
    assert angle(c[0] - 0.005, c[2]) > angle(c[0], c[2])


def test_edge_lengths() -> None:
    tips = [[0.0, 0.0, 0.0], [0.03, 0.04, 0.0], [0.0, 0.0, 0.012]]
    assert edge_lengths(tips) == pytest.approx((0.05, 0.012, math.sqrt(0.05**2 + 0.012**2)))


def test_high_level_pid_moves_references_by_eq8() -> None:
    p = HierarchicalParams(
        grip_n=3.0,
        alpha_ref_rad=math.pi / 2 + 0.1,
        kap_n_per_rad=20.0,
        kai_n_per_rad_s=0.0,
        hl_start_s=0.0,
        ref_rate_rad_s=0.0,  # the reference steps at once
    )
    c = HierarchicalController(p)
    obs = _tri_obs()
    obs.force_n[:] = [3.0, 1.5, 1.5]
    c.step(obs, DT)
    # alpha_o = pi/2 (the triangle above), e = 0.1 rad: u* = 20 * 0.1 = 2 N > 0, toward the
    # thumb: f_th = 3 - 2/3 = 2.3333 N, f_ind = f_mid = 1.5 + 2/3 = 2.1667 N (eq. 8).
    assert c.alpha_o == pytest.approx(math.pi / 2)
    assert c.u_star == pytest.approx(2.0)
    assert c.force_ref == pytest.approx([3.0 - 2.0 / 3.0, 1.5 + 2.0 / 3.0, 1.5 + 2.0 / 3.0])
    # Past the range that keeps the thumb at f_min (u <= 8.1 N), u* saturates.
    c2 = HierarchicalController(dataclasses.replace(p, kap_n_per_rad=500.0))
    c2.step(obs, DT)
    assert c2.u_star == pytest.approx(8.1)
    assert c2.force_ref[0] == pytest.approx(0.3)


def test_force_pid_one_step_by_hand() -> None:
    p = HierarchicalParams(
        grip_n=1.5, kfp_m_per_n=4e-4, kfi_m_per_ns=0.02, kp_n_per_m=1e5, integral_deadband_n=0.0
    )
    c = HierarchicalController(p)
    obs = _tri_obs()
    obs.force_n[:] = [1.0, 0.5, 0.5]
    obs.drive_ref[:] = [0.008, 0.008, 0.002, 0.0, 0.0]
    obs.drive_pos[:] = [0.008, 0.008, 0.002, 0.0, 0.0]
    cmd = c.step(obs, DT)
    # t = 0 < hl_start: u* = 0, references by eq. 8: thumb 1.5 N, fingers 0.75 N.
    # g = 2/3 * 1.0 + 1/3 * 1.0 = 1.0 N; before the high-level loop the integrals see the
    # grip error 0.5 N, the thumb all of it, each finger half (its share of g*).
    # Thumb: x_f = 4e-4 * 0.5 + 0.02 * (0.5 * 0.0005) = 2e-4 + 5e-6 = 2.05e-4 m.
    # Index: x_f = 4e-4 * 0.25 + 0.02 * (0.25 * 0.0005) = 1e-4 + 2.5e-6 = 1.025e-4 m.
    assert cmd.drive_target[THUMB_FE] == pytest.approx(0.002 + 2.05e-4, abs=1e-12)
    assert cmd.drive_target[INDEX] == pytest.approx(0.008 + 1.025e-4, abs=1e-12)
    assert cmd.drive_target[MIDDLE] == pytest.approx(0.008 + 1.025e-4, abs=1e-12)
    # Slider force: k_p (target - x) + J^T f: 1e5 * 2.05e-4 + 7.0 * 1.0 = 27.5 N.
    assert cmd.drive_force[THUMB_FE] == pytest.approx(27.5, abs=1e-9)


def test_pose_quality_indexes_eq10_eq11() -> None:
    # Slider at 5 mm of 25: s = 0.2, 1/0.2 + 1/0.8 = 6.25. A/A at 0 rad in [-10, 60] deg:
    # s = 1/7, 7 + 7/6 = 8.1667. Eq. 10 sums them: 14.4167.
    lo, hi = [0.0, math.radians(-10.0)], [0.025, math.radians(60.0)]
    assert bounds_penalty([0.005, 0.0], lo, hi) == pytest.approx(6.25 + 7.0 + 7.0 / 6.0)
    assert bounds_penalty([0.0125], [0.0], [0.025]) == pytest.approx(4.0)  # mid range
    assert contact_penalty([0.003, 0.004, 0.0]) == pytest.approx(0.005)
    # Thumb normal along the grasp axis (toward the fingers' mean): d = 0. The index's
    # normal turned 0.1 rad off the direction to the thumb: d = r_pad * 0.1.
    tips = [[0.0, 0.0, 0.0], [0.06, 0.01, 0.0], [0.06, -0.01, 0.0]]
    to_thumb = -np.array(tips[1]) / np.linalg.norm(tips[1])
    rot = np.array(
        [[math.cos(0.1), -math.sin(0.1), 0], [math.sin(0.1), math.cos(0.1), 0], [0, 0, 1]]
    )
    to_thumb_mid = -np.array(tips[2]) / np.linalg.norm(tips[2])
    normals = [[1.0, 0.0, 0.0], (rot @ to_thumb).tolist(), to_thumb_mid.tolist()]
    d = contact_offsets(tips, normals, [True, True, True], GEO.pad_radius_m)
    assert d == pytest.approx([0.0, GEO.pad_radius_m[1] * 0.1, 0.0], abs=1e-9)


def test_controller_reports_pose_indexes_and_model_distance() -> None:
    obs = _tri_obs()
    obs.drive_pos[:] = [0.0125, 0.0125, 0.0125, math.radians(25.0), 0.0]
    obs.force_n[:] = [1.0, 0.5, 0.5]
    c = HierarchicalController()
    c.step(obs, DT)
    s = c.state()
    # Four active drives at mid range: 4 each.
    assert s["eta_B"] == pytest.approx(16.0)
    assert s["eta_C_m"] is not None
    assert s["pose_error"] is None and s["alpha_star_rad"] is None  # no model
    # A one-component model with no R-Q covariance: R* is its mean whatever L is, and the
    # distance is the RMS of (R - mu_R) / scale over the controllable features.
    names = TRI_CONTROLLABLE + TRI_OBJECT
    mu = np.array([0.0125, 0.0125, 0.0125, math.radians(25.0), math.pi / 2 + 0.1, 0.05, 0.05])
    scale = np.array([0.005, 0.005, 0.005, 0.1, 0.2, 0.02, 0.02])
    model = PoseModel(
        TRI_CONTROLLABLE,
        TRI_OBJECT,
        np.array([1.0]),
        np.zeros((1, len(names))),
        np.eye(len(names))[None] * 0.1,
        mu,
        scale,
    )
    c = HierarchicalController(pose_model=model)
    c.step(obs, DT)
    assert c.r_star is not None
    assert c.r_star["alpha_o"] == pytest.approx(math.pi / 2 + 0.1)
    # Only alpha_o differs, by -0.1 rad = -0.5 in units of its scale: sqrt(0.25 / 5).
    assert c.pose_error == pytest.approx(math.sqrt(0.25 / 5))


def test_threshold_baseline_stops_at_x_and_half_x() -> None:
    assert thresholds(4.0, 2) == (4.0, 2.0)
    assert thresholds(4.0, 1) == (4.0, 4.0)
    c = ThresholdController(ThresholdParams(grip_n=2.0, speed_mps=0.01))
    obs = _tri_obs()
    obs.drive_active[:] = [True, True, True, False, False]
    touch = {THUMB_FE: 0.002, INDEX: 0.006, MIDDLE: 0.007}
    stiffness_n_per_m = 2000.0
    cmd = Command()
    for i in range(4000):  # 2 s
        obs.time_s = i * DT
        # A spring plant: the fingertip force grows with the target past its touch point.
        for k, d in enumerate((THUMB_FE, INDEX, MIDDLE)):
            obs.force_n[k] = max(0.0, stiffness_n_per_m * (cmd.drive_target[d] - touch[d]))
        cmd = c.step(obs, DT)
    step = 0.01 * DT
    # Thumb stops at x = 2 N: 1 mm past its touch; index and middle at x/2 = 1 N: 0.5 mm.
    assert cmd.drive_target[THUMB_FE] == pytest.approx(0.002 + 0.001, abs=step)
    assert cmd.drive_target[INDEX] == pytest.approx(0.006 + 0.0005, abs=step)
    assert cmd.drive_target[MIDDLE] == pytest.approx(0.007 + 0.0005, abs=step)
    assert all(s is not None for s in c.stopped_s)
    # With no grip set, the thresholds are the grasp's own force references.
    c = ThresholdController()
    obs.force_ref_n[:] = [1.2, 0.6, 0.6]
    c.step(obs, DT)
    assert c.threshold_n == pytest.approx([1.2, 0.6, 0.6])


# --- the pose GMM ---------------------------------------------------------------------------


# --- in the sim --------------------------------------------------------------------------


def _hold(obj: str, ctrl: HierarchicalController | ThresholdController) -> Rig:
    rig = Rig(World.build(SceneConfig(obj, "tri")), ctrl, safety_factor=3.0)
    while rig.world.time_s < 4.0:  # 3 s on the fingers alone after the 1 s hand-over
        rig.tick()
    return rig


@pytest.mark.slow
@pytest.mark.parametrize("obj", ["cup", "egg"])
def test_hierarchical_holds_cup_and_egg_3_s_after_release(obj: str) -> None:
    rig = _hold(obj, HierarchicalController())
    m = rig.recorder.m
    assert m.outcome == "held", m.failure_reason  # "crushed" would be the outcome otherwise
    assert_not_crushed(rig)


@pytest.mark.slow
def test_threshold_baseline_holds_the_cup_3_s_after_release() -> None:
    rig = _hold("cup", ThresholdController())
    m = rig.recorder.m
    assert m.outcome == "held", m.failure_reason


@pytest.mark.slow
def test_threshold_baseline_holds_the_egg_3_s_after_release() -> None:
    rig = _hold("egg", ThresholdController())
    m = rig.recorder.m
    assert m.outcome == "held", m.failure_reason
    assert_not_crushed(rig)


@pytest.mark.slow
def test_object_position_and_grip_track_their_references() -> None:
    # Start pose shifted 0.05 rad toward the thumb, grip strength 3 N.
    ctrl = HierarchicalController(HierarchicalParams(alpha_shift_rad=0.05, grip_n=3.0))
    rig = Rig(World.build(SceneConfig("cup", "tri")), ctrl, safety_factor=3.0)
    rig.slip_enabled = False  # the object moving on purpose is not to be taken for slip
    grips, errors = [], []
    while rig.world.time_s < 4.0:
        rig.tick()
        if rig.world.time_s >= 3.0:
            grips.append(ctrl.g)
            errors.append(ctrl.alpha_ref - ctrl.alpha_o)
    assert rig.recorder.m.outcome == "held", rig.recorder.m.failure_reason
    assert ctrl.engaged_s is not None
    assert ctrl.alpha_ref - ctrl._alpha_latched == pytest.approx(0.05)
    # Over the last second: alpha_o within 0.01 rad of its reference, g within 0.1 N of g*.
    assert max(abs(e) for e in errors) < 0.01
    assert abs(float(np.mean(grips)) - 3.0) < 0.1


def test_both_laws_take_over_a_live_grasp_without_a_jump() -> None:
    obs = _tri_obs()
    obs.drive_ref[:] = [0.008, 0.008, 0.002, 0.0, 0.0]
    obs.drive_pos[:] = [0.0095, 0.0093, 0.0031, 0.0, 0.0]
    obs.force_n[:] = [1.3, 0.6, 0.7]
    obs.force_ref_n[:] = [1.2, 0.6, 0.6]
    last = Command()
    last.drive_target[:] = [0.0096, 0.0094, 0.0032, 0.0, 0.0]
    hier = HierarchicalController()
    hier.handover(obs, last)
    cmd = hier.step(obs, DT)
    # The targets move only by one tick of the integral: k_i e dt < 0.02 * 1 * 0.0005 m.
    for d in (INDEX, MIDDLE, THUMB_FE):
        assert cmd.drive_target[d] == pytest.approx(last.drive_target[d], abs=1e-5)
    base = ThresholdController()
    base.handover(obs, last)
    cmd = base.step(obs, DT)
    # Every reading is at or over its threshold: the ramps are stopped where they were.
    assert all(s is not None for s in base.stopped_s)
    for d in (INDEX, MIDDLE, THUMB_FE):
        assert cmd.drive_target[d] == pytest.approx(last.drive_target[d], abs=1e-12)


def test_fig9_tracking_values_read_the_laws_trace() -> None:
    """seed001-fig9's values, from 1 s after the high level engaged (the law's engaged_s):
    a tracker that follows the sine has no error and a gain of 1, one that swings half as far
    a gain of 0.5 and the RMS of the missing half."""
    import math

    import numpy as np

    from grasplab.app.experiments.values import series_values

    t = np.arange(0.0, 10.0, 0.01)
    ref = np.where(t < 1.0, 1.2, 1.3 + 0.17 * np.sin(2.0 * np.pi * (t - 1.0) / 4.0))
    names = ["alpha_tracking_rms_deg", "alpha_tracking_gain"]
    for share in (1.0, 0.5):
        alpha = np.where(t < 1.0, ref, 1.3 + share * (ref - 1.3))
        engaged = np.where(t < 1.0, np.nan, 1.0)
        series = {"law.time_s": t, "law.alpha_ref_rad": ref, "law.alpha_o_rad": alpha}
        series["law.engaged_s"] = engaged
        v = series_values(names, series, {})
        missing = (1.0 - share) * (ref - 1.3)[t >= 2.0]
        rms = math.degrees(float(np.sqrt(np.mean(missing**2))))
        assert v["alpha_tracking_gain"] == pytest.approx(share, rel=1e-9)
        assert v["alpha_tracking_rms_deg"] == pytest.approx(rms, rel=1e-9, abs=1e-12)
