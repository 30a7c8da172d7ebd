"""Control laws against hand-worked numbers from their equations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from grasplab.controllers import CONTROLLERS
from grasplab.controllers.parallel import ParallelController, ParallelParams
from grasplab.controllers.pd import PdController, PdParams
from grasplab.controllers.slip import SlipDetector, SlipLayer, SlipParams
from grasplab.core.params import ParamError, param_infos, replace_params
from grasplab.core.signals import INDEX, MIDDLE, THUMB_AA, THUMB_FE, Observation

DT = 0.0005


def _obs() -> Observation:
    obs = Observation()
    obs.drive_pos[:] = [0.010, 0.0, 0.012, 0.2, 0.0]
    obs.drive_vel[:] = [0.01, 0.0, 0.0, 0.0, 0.0]
    obs.drive_ref[:] = [0.011, 0.0, 0.012, 0.25, 0.0]
    obs.force_n[:] = [0.5, 0.4, 0.0]
    obs.force_ref_n[:] = [0.6, 0.5, 0.0]
    obs.sensed_active[:] = [True, True, False]
    obs.drive_active[:] = [True, False, True, True, False]
    obs.gravity_drive[:] = [0.1, 0.0, 0.2, 0.0, 0.0]
    obs.elastic_drive[:] = [1.0, 0.0, 1.5, 0.0, 0.0]
    obs.tip_to_drive[:] = [7.0, 6.0, 6.0]
    return obs


def test_parallel_law_matches_seed000_eq10_by_hand() -> None:
    p = ParallelParams(
        kp_n_per_m=1e5,
        kd_ns_per_m=500.0,
        kfp_m_per_n=1e-3,
        kfi_m_per_ns=1e-2,
        aa_kp_nm_per_rad=2.0,
        aa_kd_nms_per_rad=0.1,
        integral_deadband_n=0.0,
    )
    c = ParallelController(p)
    cmd = c.step(_obs(), DT)
    # Index: e_f = 0.5 - 0.4 = 0.1 N; int e_f = 0.1 * 0.0005 = 5e-5 N s.
    # x_fs = 1e-3 * 0.1 + 1e-2 * 5e-5 = 1.005e-4 m (eq. 8).
    # F = T_g + T_e - k_d v + k_p (x_fs + x_ds - x_s) + J^T f_a
    #   = 0.1 + 1.0 - 500 * 0.01 + 1e5 * (1.005e-4 + 0.011 - 0.010) + 6.0 * 0.4 = 108.55 N.
    assert cmd.drive_force[INDEX] == pytest.approx(108.55, abs=1e-9)
    # Thumb: e_f = 0.1 N, same x_fs; x_ds = x_s; v = 0.
    # F = 0.2 + 1.5 + 1e5 * 1.005e-4 + 7.0 * 0.5 = 15.25 N.
    assert cmd.drive_force[THUMB_FE] == pytest.approx(15.25, abs=1e-9)
    # Thumb A/A: 2.0 * (0.25 - 0.2) = 0.1 N m.
    assert cmd.drive_force[THUMB_AA] == pytest.approx(0.1, abs=1e-12)
    # Middle is not in the grasp: no force loop, position hold at its reference 0.
    assert cmd.drive_target[MIDDLE] == 0.0


def test_common_mode_integral_only_tightens_or_loosens_the_whole_grip() -> None:
    obs = _obs()
    obs.force_n[:] = [0.7, 0.4, 0.0]  # thumb 0.1 N over its reference, index 0.1 N under
    per_finger = ParallelController(ParallelParams(integral_common=0.0, integral_deadband_n=0.0))
    common = ParallelController(ParallelParams(integral_common=1.0, integral_deadband_n=0.0))
    half = ParallelController(ParallelParams(integral_common=0.5, integral_deadband_n=0.0))
    for c in (per_finger, common, half):
        c.step(obs, DT)
    # Seed 000: each integral on its own error: -0.1 and +0.1 N times 0.5 ms.
    assert per_finger.force_integral[:2] == pytest.approx([-5e-5, 5e-5])
    # The grasp's mean error is zero: the grip is right on average, nothing to integrate,
    # so the opposing fingers do not push the object toward one side.
    assert common.force_integral[:2] == [0.0, 0.0]
    # Half and half: (0.5 * -0.1 + 0.5 * 0) * 0.5 ms.
    assert half.force_integral[:2] == pytest.approx([-2.5e-5, 2.5e-5])


def _layer(slip_input: str, **kw: object) -> tuple[SlipLayer, Observation]:
    params = {"rate_mps": 0.02, "max_m": 0.006} | kw
    layer = SlipLayer(SlipParams(**params))  # type: ignore[arg-type]
    obs = _obs()
    obs.sensed_active[:] = [True, True, True]
    obs.slip[:] = [False, False, True]  # the middle fingertip slips
    for _ in range(100):  # 50 ms
        layer.update(obs, True, slip_input, DT)
    return layer, obs


def test_slip_layer_integrates_the_watched_tips_into_e_s_and_off_zeroes_it() -> None:
    # Watching the whole grasp: e_s = 0.02 m/s * 50 ms = 1 mm; the thumb takes all of it and
    # each of the two fingers opposing it half, so that the grasp stays in balance.
    layer, obs = _layer("position", watch="grasp", drives="grasp")
    assert layer.e_s == pytest.approx(1e-3)
    assert obs.slip_pos_m[[INDEX, MIDDLE, THUMB_FE]] == pytest.approx([5e-4, 5e-4, 1e-3])
    assert obs.slip_pos_m[THUMB_AA] == 0.0 and not obs.slip_force_n.any()
    # Seed 000: slip is computed on the index alone, so a slipping middle tip does nothing.
    index_only, _ = _layer("position", watch="index", drives="index")
    assert index_only.e_s == 0.0
    # The toggle off sets e_s to zero (seed 000's user interface).
    layer.update(obs, False, "position", DT)
    assert layer.e_s == 0.0 and not obs.slip_pos_m.any()
    # Limit.
    long, _ = _layer("position", max_m=0.0005)
    assert long.e_s == 0.0005


def test_slip_layer_tightens_the_index_drive_only_as_seed000_does() -> None:
    layer = SlipLayer(SlipParams(rate_mps=0.02, watch="index", drives="index"))
    obs = _obs()
    obs.sensed_active[:] = [True, True, True]
    obs.slip[:] = [False, True, False]
    layer.update(obs, True, "position", DT)
    assert obs.slip_pos_m[INDEX] == pytest.approx(1e-5)
    assert obs.slip_pos_m[MIDDLE] == 0.0 and obs.slip_pos_m[THUMB_FE] == 0.0
    layer.update(obs, True, "force", DT)
    # A law that regulates force gets the raise on the index reference: 1000 N/m * 2e-5 m.
    assert obs.slip_force_n.tolist() == pytest.approx([0.0, 0.02, 0.0])
    assert not obs.slip_pos_m.any()


def _grasp_obs() -> Observation:
    obs = Observation()
    obs.time_s = 2.0
    obs.drive_pos[:] = [0.0080, 0.0080, 0.0020, 0.05, 0.0]
    obs.drive_ref[:] = [0.0080, 0.0080, 0.0020, 0.05, 0.0]
    obs.drive_max[:] = [0.025, 0.025, 0.025, 1.0, 0.025]
    obs.force_n[:] = [1.0, 0.5, 0.5]
    obs.force_ref_n[:] = [1.0, 0.5, 0.5]
    obs.drive_active[:] = [True, True, True, True, False]
    obs.sensed_active[:] = [True, True, True]
    obs.tip_to_drive[:] = [7.0, 7.0, 7.0]
    obs.tip_pos_palm_m[:] = [[0.04, 0.018, -0.05], [0.07, 0.027, -0.08], [0.07, 0.009, -0.08]]
    return obs


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_the_slip_layer_reaches_every_law_where_it_takes_it(name: str) -> None:
    """e_s enters each law as its slip_input says: a position error on the tightened drives,
    or a raise of the tightened fingertips' force references (the same as asking for it)."""
    cls = CONTROLLERS[name]
    e_s = 0.001
    if cls.slip_input == "position":
        plain, slipped = cls(), cls()
        a, b = _grasp_obs(), _grasp_obs()
        b.slip_pos_m[INDEX] = e_s
        ta = plain.step(a, DT).drive_target.copy()
        tb = slipped.step(b, DT).drive_target.copy()
        assert tb[INDEX] - ta[INDEX] == pytest.approx(e_s, abs=1e-12)
        others = [d for d in range(5) if d != INDEX]
        assert tb[others] == pytest.approx(ta[others], abs=1e-12)
    else:
        # A 1 N raise on the index, held for 2.5 s (the hybrid law ramps its references
        # over 2 s): the law drives the index harder than without it.
        assert cls.slip_input == "force"
        plain, raised = cls(), cls()
        for i in range(5000):
            a, b = _grasp_obs(), _grasp_obs()
            a.time_s = b.time_s = 2.0 + i * DT
            b.slip_force_n[1] = 1000.0 * e_s
            ta = plain.step(a, DT).drive_target.copy()
            tb = raised.step(b, DT).drive_target.copy()
        # The reading stays at the reference, so the raised law keeps closing the index.
        assert tb[INDEX] > ta[INDEX] + 1e-4


def test_force_integral_holds_or_runs_once_a_slip_has_been_answered() -> None:
    obs = _obs()
    held = ParallelController(ParallelParams(integral_on_slip="hold"))
    run = ParallelController(ParallelParams(integral_on_slip="run"))
    for c in (held, run):
        for _ in range(10):
            c.step(obs, DT)
    before = held.force_integral.copy()
    assert before[1] != 0.0  # the index has a force error, so it was integrating
    obs.slip_pos_m[INDEX] = 0.001  # slip prevention has tightened the index
    for c in (held, run):
        for _ in range(50):
            c.step(obs, DT)
    # This project's default: the force loop does not integrate the tightening away.
    assert held.force_integral == before
    # Seed 000 (Fig. 10): the loop keeps regulating.
    assert run.force_integral[1] > before[1]


def test_force_loop_correction_saturates_and_stops_integrating() -> None:
    p = ParallelParams(kfp_m_per_n=0.0, kfi_m_per_ns=1.0, xfs_max_m=0.001)
    c = ParallelController(p)
    obs = _obs()
    for _ in range(4000):  # 2 s of 0.1 N error would wind the integral to 0.2 N s
        c.step(obs, DT)
    # The integral stops within one step (k_fi e_f dt = 5e-5 m) of the limit, not at 0.2 N s.
    assert 0.001 - 5e-5 - 1e-12 <= c.x_fs[0] <= 0.001
    assert c.force_integral[0] <= 0.001 + 1e-9


def test_pd_baseline_tracks_reference_plus_squeeze() -> None:
    p = PdParams(kp_n_per_m=1e5, kd_ns_per_m=0.0, closure_offset_m=0.001)
    cmd = PdController(p).step(_obs(), DT)
    # The squeeze (grip_squeeze 1) is where the drive stops short: the grip's tension J^T f_d
    # = 6.0 * 0.5 = 3 N over k_p, 3e-5 m (no compliance and no encoder range in _obs).
    # 0.1 + 1.0 + 1e5 * (0.011 + 0.001 + 3e-5 - 0.010) = 204.1 N, no force feedback term.
    assert cmd.drive_force[INDEX] == pytest.approx(204.1)
    # Without the squeeze, the planned position and the offset alone: 201.1 N.
    bare = PdController(dataclasses.replace(p, grip_squeeze=0.0)).step(_obs(), DT)
    assert bare.drive_force[INDEX] == pytest.approx(201.1)


def test_slip_detector_fires_on_a_force_drop_and_not_on_noise() -> None:
    det = SlipDetector(SlipParams(arm_s=0.3), DT)
    rng = np.random.default_rng(1)
    active = np.array([True, True, False])
    fired = False
    for _ in range(2000):
        f = 1.0 + 0.005 * rng.standard_normal(3)
        fired |= bool(det.update(f, active).any())
    assert not fired
    hits = []
    for k in range(200):
        f = np.full(3, 1.0 - min(k, 20) * 0.02)  # a 0.4 N drop over 10 ms
        hits.append(bool(det.update(f, active)[1]))
    assert any(hits)
    assert not det.update(np.full(3, 0.6), np.zeros(3, dtype=bool))[2]


def test_slip_detector_ignores_the_contact_transient_until_armed() -> None:
    det = SlipDetector(SlipParams(arm_s=0.3), DT)
    active = np.array([True, True, False])
    fired = []
    for k in range(400):  # fingers close: force rises from 0 to 1 N over 20 ms, 0.2 s in all
        f = np.full(3, min(k, 40) * 0.025)
        fired.append(bool(det.update(f, active).any()))
    assert not any(fired)


def test_slip_detector_stays_armed_when_a_slip_unloads_a_fingertip() -> None:
    det = SlipDetector(SlipParams(arm_s=0.3), DT)
    active = np.array([True, True, False])
    for _ in range(1000):  # 0.5 s of a steady grasp arms it
        det.update(np.full(3, 0.5), active)
    assert det.armed
    hits = []
    for k in range(100):  # the index is pushed off: 0.5 N to 0 in 10 ms
        f = np.array([0.5, max(0.5 - k * 0.025, 0.0), 0.5])
        hits.append(bool(det.update(f, active)[1]))
    assert any(hits)
    assert det.armed


def test_param_specs_carry_units_and_ranges_and_reject_bad_values() -> None:
    infos = {i.name: i for i in param_infos(ParallelParams)}
    assert infos["kp_n_per_m"].unit == "N/m"
    assert infos["kp_n_per_m"].default == 2.1e5
    with pytest.raises(ParamError, match=r"kp_n_per_m: 2e\+06 is out of range; allowed \["):
        replace_params(ParallelParams(), {"kp_n_per_m": 2e6})
    with pytest.raises(ParamError, match="not a finite number"):
        replace_params(ParallelParams(), {"kfp_m_per_n": float("nan")})
    with pytest.raises(ParamError, match="unknown parameter; known: kp_n_per_m"):
        replace_params(ParallelParams(), {"gain": 1.0})


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_state_has_no_side_effects_on_the_grasp(name: str) -> None:
    """A law's readout, asked every tick (the dashboard does), changes nothing it does."""
    import pickle

    from grasplab.app.rig import Rig, build_controller
    from grasplab.sim.scene import SceneConfig
    from grasplab.sim.world import World

    runs = []
    for ask in (False, True):
        rig = Rig(World.build(SceneConfig("cup", "tri")), build_controller(name))
        forces = []
        for _ in range(1600):  # 0.8 s: closing, and the grasp forming
            rig.tick()
            if ask:
                before = pickle.dumps(vars(rig.controller))
                rig.controller.state()
                assert pickle.dumps(vars(rig.controller)) == before, "state() changed the law"
            forces.append(rig.cmd.drive_force.copy())
        runs.append(np.array(forces))
    assert np.array_equal(runs[0], runs[1])


def test_laws_declare_what_they_offer_on_their_class() -> None:
    from grasplab.controllers.interface import Law

    for name, law in CONTROLLERS.items():
        assert issubclass(law, Law) and law.name == name
        assert law.slip_input in ("position", "force")
        # A law hands over exactly when it has its own handover().
        assert law.hands_over == ("handover" in vars(law)), name
        ctrl = law()
        for action in law.actions:
            ctrl.act(action)  # accepted
        with pytest.raises(ValueError, match=f"not an action of {name}"):
            ctrl.act("no-such-action")
        if not law.uses_pose_model:
            with pytest.raises(ValueError, match="uses no pose model"):
                ctrl.set_pose_model(None)
    assert CONTROLLERS["hybrid"].actions == ("release",)
    assert CONTROLLERS["pd"].hands_over is False and CONTROLLERS["parallel"].hands_over
