"""Seed 002's hybrid force/position law and grasp quality, by hand and in the sim."""

from __future__ import annotations

import numpy as np
import pytest

from grasplab.app.rig import RELEASE_S, Rig
from grasplab.controllers.hybrid import (
    FORCE_ROW,
    HybridController,
    HybridParams,
    joint_command,
    transform,
    transformed,
)
from grasplab.core.params import param_infos
from grasplab.core.signals import INDEX, MIDDLE, RING_LITTLE, THUMB_AA, THUMB_FE, Observation
from grasplab.sim import quality
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import World
from tests.conftest import assert_not_crushed

DT = 0.0005


# --- the law: eqs. 1-2 and u_q = T^T D e ------------------------------------------------


def test_transform_with_the_papers_ratio_is_seed002_eq1() -> None:
    expected = [
        [1.0, 0.0, 0.0, 0.0],  # thumb base rotation
        [0.0, 1.0, 1.0, 1.0],  # sum of the fingertip forces
        [0.0, 1 / 3, 1 / 3, -1.0],  # fingers' mean = 3/2 thumb
        [0.0, 1.0, -1.0, 0.0],  # index minus middle
    ]
    np.testing.assert_allclose(transform(1.5), expected, rtol=0, atol=1e-15)


def test_x_is_T_q_on_position_rows_and_T_f_on_the_force_row() -> None:
    # q = (A/A, index, middle, thumb), f = the same fingers' tip forces.
    q = [0.2, 0.010, 0.008, 0.004]
    f = [0.0, 0.5, 0.7, 1.2]
    x = transformed(transform(1.5), q, f)
    # x1 = 0.2 rad; x2 = 0.5 + 0.7 + 1.2 = 2.4 N; x3 = (0.010 + 0.008) / 3 - 0.004 = 0.002 m;
    # x4 = 0.010 - 0.008 = 0.002 m.
    assert x == pytest.approx([0.2, 2.4, 0.002, 0.002], abs=1e-15)


def test_u_q_is_T_transpose_D_e() -> None:
    e = [0.1, 0.5, 0.003, -0.001]
    d = [10.0, 0.002, 20.0, 5.0]
    u = joint_command(transform(1.5), d, e)
    # u_x = D e = (1.0, 0.001, 0.06, -0.005); T^T u_x:
    # A/A 1.0; index 0.001 + 0.06 / 3 - 0.005 = 0.016; middle 0.001 + 0.02 + 0.005 = 0.026;
    # thumb 0.001 - 0.06 = -0.059.
    assert u == pytest.approx([1.0, 0.016, 0.026, -0.059], abs=1e-15)
    assert u == pytest.approx(transform(1.5).T @ (np.array(d) * e), abs=1e-15)


def test_bi_digital_transform_drops_the_middle_finger_and_stays_invertible() -> None:
    t = transform(2.0, index_active=True, middle_active=False)
    # Force row sums thumb and index only; ratio row is index / 2 - thumb; the last row
    # holds the unused middle slider.
    np.testing.assert_allclose(t[1], [0.0, 1.0, 0.0, 1.0])
    np.testing.assert_allclose(t[2], [0.0, 0.5, 0.0, -1.0])
    np.testing.assert_allclose(t[3], [0.0, 0.0, 1.0, 0.0])
    # det over (index, middle, thumb): 1 + 1 / ratio.
    assert np.linalg.det(t) == pytest.approx(1.5)
    with pytest.raises(ValueError, match="needs the index or the middle"):
        transform(1.5, index_active=False, middle_active=False)
    with pytest.raises(ValueError, match="must be > 0"):
        transform(0.0)


# --- the state machine on hand-made observations ---------------------------------------


def _obs() -> Observation:
    obs = Observation()
    obs.drive_ref[:] = [0.008, 0.008, 0.004, 0.3, 0.0]
    obs.drive_max[:] = [0.025, 0.025, 0.025, 1.047, 0.025]
    obs.drive_active[:] = [True, True, True, True, False]
    obs.sensed_active[:] = [True, True, True]
    obs.force_ref_n[:] = [1.0, 0.5, 0.5]  # goal of the force row: 2.0 N
    return obs


def _run(c: HybridController, obs: Observation, n: int) -> None:
    for _ in range(n):
        c.step(obs, DT)
        obs.time_s += DT


def _to_hybrid(params: HybridParams) -> tuple[HybridController, Observation]:
    """Close for 100 ticks without contact, then the thumb touches, then all three."""
    c = HybridController(params)
    obs = _obs()
    _run(c, obs, 100)
    obs.force_n[:] = [0.4, 0.0, 0.0]
    _run(c, obs, 1)
    assert c.mode == "closing"
    obs.force_n[:] = [0.4, 0.35, 0.3]
    _run(c, obs, 1)
    return c, obs


def test_closing_overshoots_the_plan_until_each_finger_touches() -> None:
    c = HybridController(HybridParams(closing_speed_mps=0.01, kd_ns_per_m=0.0))
    obs = _obs()
    obs.drive_pos[:] = [0.008, 0.0, 0.0, 0.0, 0.0]
    _run(c, obs, 100)
    # 100 ticks at 0.01 m/s: 0.5 mm past the plan on each sensed finger's slider.
    assert c.mode == "closing"
    assert c.setpoint[INDEX] == pytest.approx(0.0085, abs=1e-12)
    assert c.setpoint[THUMB_FE] == pytest.approx(0.0045, abs=1e-12)
    assert c.setpoint[THUMB_AA] == 0.3 and c.setpoint[RING_LITTLE] == 0.0
    # The inner loop: F = T_g + T_e + k_p (target - x) = 2.1e5 * (0.0085 - 0.008) = 105 N.
    assert c.step(obs, DT).drive_force[INDEX] == pytest.approx(105.0 + 2.1e5 * 5e-6)


def test_hand_over_to_hybrid_on_contact_is_bumpless() -> None:
    c, obs = _to_hybrid(
        HybridParams(closing_speed_mps=0.01, d_force_m_per_ns=0.002, force_deadband_n=0.0)
    )
    assert c.mode == "hybrid" and c.state()["state"] == "hybrid"
    # Thumb stopped at its touch (100 ticks), index and middle one tick later (101 ticks).
    assert c.setpoint[THUMB_FE] == pytest.approx(0.0045, abs=1e-12)
    assert c.setpoint[INDEX] == pytest.approx(0.008505, abs=1e-12)
    before = list(c.setpoint)
    # x_ref starts at x of the hand-over: A/A 0.3, the measured force sum 1.05 N, x3 = 0
    # (the ratio is that of the hand-over, 0.008505 / 0.0045), x4 = 0.
    assert c.state()["x_ref"] == pytest.approx([0.3, 1.05, 0.0, 0.0], abs=1e-12)
    assert c.ratio == pytest.approx(0.008505 / 0.0045)
    cmd = c.step(obs, DT)
    # One tick into the 2 s ramp: e_f = (0.0005 / 2) * (2.0 - 1.05) = 2.375e-4 N, the other
    # rows still at their goals; each flexion setpoint moves D_2 e_f dt = 2.375e-10 m.
    assert c.e == pytest.approx([0.0, 2.375e-4, 0.0, 0.0], abs=1e-15)
    for doa in (INDEX, MIDDLE, THUMB_FE):
        assert cmd.drive_target[doa] - before[doa] == pytest.approx(2.375e-10, rel=1e-6)
    assert cmd.drive_target[THUMB_AA] == before[THUMB_AA]


def test_references_ramp_over_two_seconds_then_hold() -> None:
    c, obs = _to_hybrid(HybridParams())
    start = c.hybrid_since_s
    assert start is not None
    obs.time_s = start + 1.0
    c.step(obs, DT)
    # Halfway: 1.05 + 0.5 * (2.0 - 1.05) = 1.525 N.
    assert c.x_ref[FORCE_ROW] == pytest.approx(1.525, abs=1e-12)
    assert c.ramp == pytest.approx(0.5)
    obs.time_s = start + 3.0
    c.step(obs, DT)
    assert c.x_ref[FORCE_ROW] == pytest.approx(2.0, abs=1e-12)


def test_hybrid_step_moves_setpoints_by_T_transpose_D_e() -> None:
    # Fixed ratio 3/2 and no ramp: x_ref is the goal at once.
    p = HybridParams(
        closure_ratio=1.5,
        ramp_s=0.0,
        d_force_m_per_ns=0.002,
        d_ratio_per_s=10.0,
        force_deadband_n=0.0,
    )
    c, obs = _to_hybrid(p)
    before = list(c.setpoint)
    c.step(obs, DT)
    # x3 at hand-over: 0.008505 / 1.5 - 0.0045 = 0.00117 m, goal 0: e3 = -0.00117 m;
    # e_f = 2.0 - 1.05 = 0.95 N.
    assert c.e == pytest.approx([0.0, 0.95, -0.00117, 0.0], abs=1e-12)
    # u_index = 0.002 * 0.95 + (1/3) * 10 * -0.00117 = -0.002 m/s;
    # u_thumb = 0.002 * 0.95 - 10 * -0.00117 = 0.0136 m/s.
    assert c.setpoint[INDEX] - before[INDEX] == pytest.approx(-0.002 * DT, rel=1e-9)
    assert c.setpoint[MIDDLE] - before[MIDDLE] == pytest.approx(-0.002 * DT, rel=1e-9)
    assert c.setpoint[THUMB_FE] - before[THUMB_FE] == pytest.approx(0.0136 * DT, rel=1e-9)


def test_release_action_retracts_and_unknown_actions_are_refused() -> None:
    c, obs = _to_hybrid(HybridParams(retract_speed_mps=0.05))
    assert HybridController.actions == ("release",)
    with pytest.raises(
        ValueError, match=r"action: 'grip' is not an action of hybrid; allowed: release$"
    ):
        c.act("grip")
    before = list(c.setpoint)
    c.act("release")
    c.step(obs, DT)
    assert c.state()["state"] == "retraction"
    # 0.05 m/s for one tick: 25 um open on every slider; the thumb rotation is held.
    assert c.setpoint[INDEX] == pytest.approx(before[INDEX] - 2.5e-5)
    assert c.setpoint[THUMB_AA] == before[THUMB_AA]
    _run(c, obs, 1000)
    assert c.setpoint[INDEX] == c.setpoint[MIDDLE] == c.setpoint[THUMB_FE] == 0.0
    c.reset()
    assert c.mode == "closing"


def test_every_hybrid_parameter_is_declared_with_unit_and_range() -> None:
    infos = {i.name: i for i in param_infos(HybridParams)}
    assert infos["d_force_m_per_ns"].unit == "m/(N s)"
    assert infos["ramp_s"].default == 2.0
    assert len(infos) == len(HybridParams.__dataclass_fields__)


# --- epsilon by hand -------------------------------------------------------------------


# --- in the sim --------------------------------------------------------------------------


def _hold(obj: str) -> tuple[Rig, HybridController]:
    c = HybridController()
    rig = Rig(World.build(SceneConfig(obj, "tri")), c, safety_factor=3.0)
    while rig.world.time_s < 4.0:
        rig.tick()
    return rig, c


@pytest.mark.slow
@pytest.mark.parametrize("obj", ["cup", "egg"])
def test_hybrid_law_holds_cup_and_egg_for_3_s_after_release(obj: str) -> None:
    rig, c = _hold(obj)
    m = rig.recorder.m
    assert m.outcome == "held", m.failure_reason
    assert_not_crushed(rig)
    # The grasp formed (every finger touched) while the weld still held the object.
    assert c.mode == "hybrid"
    assert c.hybrid_since_s is not None and c.hybrid_since_s < RELEASE_S
    # The sum-of-forces row reached its reference: the grip, plus whatever slip prevention
    # raised it by (the egg, pinched deep in the index's travel, slips once after release
    # and is caught); FSR sum within the sensors' 10 % (seed 002).
    raised = float(rig.obs.slip_force_n[rig.obs.sensed_active].sum())
    target = sum(rig.force_ref_n) + raised
    assert c.x_ref[FORCE_ROW] == pytest.approx(target)
    assert abs(float(rig.obs.force_n.sum()) - target) < 0.1 * target


@pytest.mark.slow
def test_held_cup_is_force_closure_from_its_true_contacts() -> None:
    rig, _ = _hold("cup")
    w = rig.world
    obj = w.object_body_id
    cs = quality.contacts(w.model, w.data, obj)
    assert len(cs) >= 3
    com = w.data.xipos[obj]
    for pos, normal, mu in cs:
        assert normal @ (com - pos) > 0.0  # normals point into the object
        assert mu == pytest.approx(w.cfg.obj.friction)
    q = quality.grasp_quality(w.model, w.data, obj)
    assert q.force_closure and q.epsilon > 0.0


@pytest.mark.slow
def test_release_opens_the_hand_and_lets_the_cup_go() -> None:
    c = HybridController()
    rig = Rig(World.build(SceneConfig("cup", "tri")), c, safety_factor=3.0)
    while rig.release_s is None or rig.world.time_s < rig.release_s + 0.5:
        rig.tick()  # the scene lets go once the grasp has formed (the 2 s ramp is done)
    assert rig.recorder.m.outcome == "held"
    c.act("release")
    t_release = rig.world.time_s
    while rig.world.time_s < t_release + 1.5:
        rig.tick()
    assert c.mode == "retraction"
    assert max(rig.obs.drive_pos[[INDEX, MIDDLE, THUMB_FE]]) < 0.001
    assert rig.recorder.m.outcome == "dropped", rig.recorder.m.failure_reason


def test_seed002_closure_derives_its_ratio_from_this_hands_planned_wrap() -> None:
    """Seed 002 sec. VII-C reads the closure ratio off the final grasp's tendon retractions
    (the KTHand's 18 / 12 mm): the experiment's derived row is this hand's, the fingers' to
    the thumb's planned slider travel for its object and grasp."""
    from grasplab.app.experiments.spec import load
    from grasplab.app.rig import planned_x_ds
    from grasplab.sim.hand import HandParams
    from grasplab.sim.plans import plan_grasp

    exp = load("seed002-closure")
    row = next(r for r in exp.rows if "derived" in r.label)
    base = exp.declared["trial"]
    x = planned_x_ds(plan_grasp(base["object"], base["grasp"], HandParams()), HandParams())
    ratio = (x[0] + x[1]) / 2 / x[2]
    assert row.trial["controller_params"]["closure_ratio"] == pytest.approx(ratio, abs=0.005)
    declared = {d.name: d.value for d in exp.assumptions}
    assert declared["derived_closure_ratio"] == row.trial["controller_params"]["closure_ratio"]
