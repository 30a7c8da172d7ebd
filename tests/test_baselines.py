"""Baselines that hold, by physics: sticking joints, the sensor cap's lag, and trials that vary."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import Rig
from grasplab.controllers.threshold import ThresholdController, ThresholdParams
from grasplab.core.signals import INDEX, MIDDLE, THUMB_FE
from grasplab.sim.scene import SceneConfig
from grasplab.sim.sensors import FsrParams
from grasplab.sim.variability import DEFAULT, NONE, sources
from grasplab.sim.world import World


def _creep_rad_s(joint_xml: str) -> float:
    """Speed of a 2e-5 kg m^2 hinge with 0.01 N m of friction under a 5 mN m load."""
    xml = f"""<mujoco><option timestep="0.0005" integrator="implicitfast" gravity="0 0 0"/>
      <worldbody><body><joint type="hinge" armature="2e-5" frictionloss="0.01" {joint_xml}/>
      <geom type="sphere" size="0.001" mass="1e-6"/></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    d.qfrc_applied[0] = 0.005
    for _ in range(2000):
        mujoco.mj_step(m, d)
    return float(d.qvel[0])


def test_the_hands_joint_friction_sticks_where_mujocos_default_creeps() -> None:
    from grasplab.sim.fingers import stiction_xml
    from grasplab.sim.hand import HandParams

    # MuJoCo's default frictionloss lets a finger joint creep under half its friction level.
    assert _creep_rad_s("") > 0.1
    # The hand's joints stick: the stopped fingers cannot roll along the object.
    assert abs(_creep_rad_s(stiction_xml(HandParams()))) < 1e-4


@pytest.mark.slow
def test_a_stopped_threshold_grasp_keeps_its_sliders_and_its_grip_for_5_s() -> None:
    ctrl = ThresholdController()
    rig = Rig(World.build(SceneConfig("cup", "tri")), ctrl)
    rig.slip_enabled = False
    while rig.release_s is None or rig.world.time_s < rig.release_s + 0.5:
        rig.tick()
    assert all(s is not None for s in ctrl.stopped_s)
    drives = [INDEX, MIDDLE, THUMB_FE]
    start_pos = rig.obs.drive_pos[drives].copy()
    start_force = np.array(rig.truth.normal_n)
    t_end = rig.world.time_s + 5.0
    while rig.world.time_s < t_end:
        rig.tick()
    assert rig.recorder.m.outcome == "held", rig.recorder.m.failure_reason
    # Not backdrivable: each slider within one encoder count (0.1 mm) of where it stopped.
    assert np.abs(rig.obs.drive_pos[drives] - start_pos).max() <= 0.025 / 255 + 1e-9
    # And the fingers do not relax on the object: each normal force within 0.1 N.
    assert np.abs(np.array(rig.truth.normal_n) - start_force).max() < 0.1


def test_the_scene_lets_go_only_once_every_threshold_ramp_has_stopped() -> None:
    """The egg's index touches deep in its travel (about 20 mm, the slack included): while it
    still closes it reads a steady zero, and a release on steady forces alone dropped the egg
    (ThresholdController.grasp_formed)."""
    ctrl = ThresholdController()
    rig = Rig(World.build(SceneConfig("egg", "tri")), ctrl)
    rig.slip_enabled = False
    while rig.release_s is None:
        rig.tick()
        assert rig.world.time_s < 5.0
        if rig.release_s is None:
            assert not ctrl.grasp_formed or all(s is not None for s in ctrl.stopped_s)
    assert all(s is not None and s <= rig.release_s for s in ctrl.stopped_s)
    t_end = rig.world.time_s + 2.0
    while rig.world.time_s < t_end:
        rig.tick()
    assert rig.recorder.m.outcome == "held", rig.recorder.m.failure_reason


def _threshold_grip(lag_s: float) -> tuple[float, float]:
    """Thumb threshold and the thumb's true normal force 0.5 s after it stopped."""
    ctrl = ThresholdController(ThresholdParams(grip_n=2.0))
    world = World.build(SceneConfig("cup", "tri"), FsrParams(lag_s=lag_s, noise_v=0.0), seed=0)
    rig = Rig(world, ctrl)
    while ctrl.stopped_s[0] is None:
        rig.tick()
    t_stop = world.time_s
    while world.time_s < t_stop + 0.5:
        rig.tick()
    return ctrl.threshold_n[0], rig.truth.normal_n[0]


@pytest.mark.slow
def test_the_cap_lag_makes_the_threshold_baseline_overshoot() -> None:
    # Seed 001 Fig. 10: the baseline ends above its threshold, "probably due to a delay in
    # the tactile response". With the cap's 20 ms lag the reading reaches 2 N after the force
    # has (about 10 % over, through the silicone cap's compliance, which slows the force's
    # rise); without it the overshoot is the drive's tracking lag alone: the same 5 % line
    # separates the two.
    threshold, lagged = _threshold_grip(FsrParams().lag_s)
    _, prompt = _threshold_grip(1e-4)
    assert threshold == 2.0
    assert prompt < threshold * 1.05 < lagged


def test_every_variability_source_has_a_magnitude_and_a_reason() -> None:
    infos = sources()
    names = {i.name for i in infos}
    for wanted in ("placement_mm", "yaw_deg", "friction_rel", "mass_rel", "probe_offset_mm"):
        assert wanted in names
    assert {"probe_angle_deg", "fsr_error", "fsr_drift_v_per_s", "onset_s"} <= names
    for i in infos:
        assert isinstance(i.default, float) and i.default > 0.0 and len(i.doc) > 40, i.name
        assert getattr(NONE, i.name) == 0.0 and getattr(DEFAULT, i.name) == i.default


def test_variability_none_repeats_the_trial_and_default_varies_it_by_seed() -> None:
    base = {"object": "cup", "grasp": "tri", "pushes": 0, "duration_s": 1.3}
    none = [run_trial(TrialSpec(**base, seed=s, variability="none")) for s in (1, 2)]  # type: ignore[arg-type]
    v = none[0].variation
    assert v["friction_scale"] == 1.0 and v["mass_scale"] == 1.0
    assert [abs(x) for x in v["offset_m"]] == [0.0, 0.0, 0.0]  # type: ignore[attr-defined]
    assert none[0].metrics.outcome == none[1].metrics.outcome == "held"
    assert none[1].variation == v  # no draw: every seed's scene is the same
    again = run_trial(TrialSpec(**base, seed=1, variability="none"))  # type: ignore[arg-type]
    assert repr(again.metrics) == repr(none[0].metrics)  # the same trial, digit for digit
    some = [run_trial(TrialSpec(**base, seed=s)) for s in (1, 2)]  # type: ignore[arg-type]
    a, b = (r.variation for r in some)
    assert a["friction_scale"] != b["friction_scale"] and a["offset_m"] != b["offset_m"]
    assert abs(float(a["mass_scale"]) - 1.0) <= DEFAULT.mass_rel  # type: ignore[arg-type]


@pytest.mark.slow
def test_from_a_support_a_grasp_forms_or_fails_by_how_far_off_the_object_sits() -> None:
    spec = TrialSpec(object="cup", grasp="tri", start="support", pushes=0, duration_s=3.0)
    placed = run_trial(dataclasses.replace(spec, variability="none"))
    assert placed.metrics.outcome == "held", placed.metrics.failure_reason
    # 2.5 cm off toward the fingers' side: the pads close on air and the object falls when
    # the support drops away.
    missed = run_trial(dataclasses.replace(spec, variability="none", offset_m=(0.025, 0, 0)))
    assert missed.metrics.outcome in ("dropped", "unstable"), missed.metrics.failure_reason
