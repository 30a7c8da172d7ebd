"""The simulated hand: underactuated closure, the probe, determinism, faults, bad input."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.core.params import ParamError
from grasplab.sim.perturb import ProbePush
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import DivergenceError, World


def test_hand_has_11_dof_and_5_actuated_drives() -> None:
    w = World.build(SceneConfig("highlighter", "bi"))
    m = w.model
    hinges = [
        m.joint(i).name for i in range(m.njnt) if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE
    ]
    hand = [n for n in hinges if n != "wrist"]
    assert len(hand) == 11
    assert [m.actuator(i).name for i in range(5)] == [
        "motor_index",
        "motor_middle",
        "motor_thumb_fe",
        "motor_thumb_aa",
        "motor_ring_little",
    ]


def test_free_finger_closes_along_its_underactuated_path() -> None:
    w = World.build(SceneConfig("cup", "tri", offset_m=(0.4, 0.0, 0.0)))  # object out of reach
    m, d = w.model, w.data
    h = w.cfg.hand
    target = h.tendon_slack_m + 0.008  # 8 mm past the slack
    for _ in range(3000):
        x = d.joint("slider_index").qpos[0]
        d.ctrl[0] = 3e4 * (target - x) - 300 * d.joint("slider_index").qvel[0]
        mujoco.mj_step(m, d)
    q1, q2 = d.joint("index_mcp").qpos[0], d.joint("index_pip").qpos[0]
    c = w.cfg.hand.pip_curl_ratio
    assert q1 > 0.3
    assert q2 == pytest.approx(c * q1, abs=0.05)
    # Seed 000 eq. 9 behind the slack: x_s = slack + r1 q1 + r2 q2 (plus the small cable
    # stretch).
    assert h.slider_m("index", q1, q2) == pytest.approx(d.joint("slider_index").qpos[0], abs=3e-4)


def test_a_slack_tendon_leaves_the_finger_open() -> None:
    """Within its slack (sim.hand, hand.tendon_slack) the slider moves and the finger does
    not: the tendon takes up only past it."""
    w = World.build(SceneConfig("cup", "tri", offset_m=(0.4, 0.0, 0.0)))
    m, d = w.model, w.data
    inside = 0.8 * w.cfg.hand.tendon_slack_m
    for _ in range(3000):
        x = d.joint("slider_index").qpos[0]
        d.ctrl[0] = 3e4 * (inside + 0.002 - x) - 300 * d.joint("slider_index").qvel[0]
        mujoco.mj_step(m, d)
        if x >= inside:
            break
    assert d.joint("slider_index").qpos[0] >= inside
    assert abs(d.joint("index_mcp").qpos[0]) < 1e-3


def test_probe_follows_its_stroke_where_nothing_resists() -> None:
    """The arm (sim.perturb.ProbeArm) tracks its commanded stroke through its spring-damper:
    a push that starts 5 cm short of the cup, watched over its first second in the air."""
    w = World.build(SceneConfig("cup", "tri"))
    push = ProbePush(onset_s=0.05, distance_m=0.01, speed_mps=0.04, gap_m=0.05)
    w.add_perturbation(push)
    seen = []
    while w.time_s < push.onset_s + 1.0:
        w.step()
        seen.append((w.time_s, w.probe_travel_m, w.data.body("probe").xpos.copy()))
    arm = w.cfg.probe
    # Ramp tracking of a critically damped spring lags by 2 zeta v / omega.
    lag = 2 * arm.damping_ratio * 0.04 / (arm.stiffness_n_per_m / arm.mass_kg) ** 0.5
    mid = next(s for s in seen if abs(s[0] - (push.onset_s + 0.5)) < 1e-6)
    assert mid[1] == pytest.approx(0.02 - lag, abs=1e-4)  # 0.5 s at 4 cm/s
    start = next(s for s in seen if s[0] > push.onset_s)[2]
    end = seen[-1][2]
    assert w.probe_force_max_n < 2.5  # nothing in the way: the damper's k_v v and the start
    assert end[2] - start[2] == pytest.approx(-(0.04 - lag), abs=2e-4)  # down
    assert abs(end[0] - start[0]) < 1e-6 and abs(end[1] - start[1]) < 1e-6


def test_the_probe_stalls_against_a_held_object_at_its_force_limit() -> None:
    """Against an object the scene holds, the arm stops at its force limit short of its
    stroke, instead of imposing the 1 cm whatever resists."""
    spec = TrialSpec(
        object="cup", grasp="tri", start="fixed", pushes=1, variability="none", duration_s=3.5
    )
    weak = run_trial(dataclasses.replace(spec, probe_force_limit_n=2.0)).metrics
    strong = run_trial(spec).metrics
    assert weak.probe_peak_force_n == pytest.approx(2.0, abs=1e-6)
    assert weak.probe_travel_m < 0.012 / 2  # the stroke is 2 mm of gap and 1 cm of push
    assert strong.probe_peak_force_n > 2.0 and strong.probe_travel_m > weak.probe_travel_m


def test_same_seed_same_result_bit_for_bit() -> None:
    spec = TrialSpec(object="highlighter", grasp="bi", pushes=0, duration_s=1.5, seed=3)
    a = run_trial(spec, record=True)
    b = run_trial(spec, record=True)
    assert a.series is not None and b.series is not None
    for k in a.series:
        assert np.array_equal(a.series[k], b.series[k]), k
    c = run_trial(
        TrialSpec(object="highlighter", grasp="bi", pushes=0, duration_s=1.5, seed=4), record=True
    )
    assert c.series is not None
    assert not np.array_equal(a.series["force_thumb_n"], c.series["force_thumb_n"])


def test_fingers_reach_the_force_references_before_release() -> None:
    r = run_trial(
        TrialSpec(object="egg", grasp="tri", pushes=0, duration_s=1.2, seed=0), record=True
    )
    assert r.series is not None
    i = int(0.95 / 0.0005)
    for k, f in enumerate(("thumb", "index", "middle")):
        ref = r.force_ref_n[k]
        assert r.series[f"force_{f}_n"][i - 200 : i].mean() == pytest.approx(ref, abs=0.15)


def test_divergence_is_detected_not_reported_as_numbers() -> None:
    w = World.build(SceneConfig("cup", "tri"))
    w.data.qvel[:] = np.nan
    with pytest.raises(DivergenceError, match="NaN"):
        w.check_divergence()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--object", "banana"], "--object: invalid choice: 'banana'"),
        (["--grasp", "claw"], "--grasp: invalid choice"),
        (["--controller", "magic"], "--controller: invalid choice"),
        (["--speed", "nan"], "speed: nan is not a finite number; allowed [0.001, 0.2] m/s"),
        (["--distance", "1"], "distance: 1 is out of range; allowed [0, 0.05] m"),
        (["--pushes", "-1"], "pushes: -1 is out of range"),
        (["--force-ref", "1,2"], "is not 3 numbers; allowed: 3 numbers, each in [0, 20] N"),
        (["--param", "gain=1"], "param: unknown 'gain' for parallel; known: kp_n_per_m"),
        (["--param", "kfp_m_per_n"], "param: 'kfp_m_per_n' is not NAME=VALUE"),
        (
            ["--param", "kfp_m_per_n=0.5"],
            "param kfp_m_per_n: 0.5 is out of range; allowed [0, 0.02] m/N",
        ),
        (["--param", "kd_ns_per_m=nan"], "param kd_ns_per_m: nan is not a finite number"),
        (["--param", "kd_ns_per_m=fast"], "param kd_ns_per_m: 'fast' is not a number"),
        (["--param", "slip.watch=thumb"], "slip.watch: unknown 'thumb'; allowed: index, grasp"),
        (["--param", "slip.rate_mps=-1"], "slip.rate_mps: -1 is out of range"),
        (["--preset", "seed999"], "preset: unknown 'seed999'; allowed: seed000"),
        (
            ["--preset", "seed000", "--controller", "pd"],
            "controller: 'pd', but preset 'seed000' configures 'parallel'",
        ),
        (["--preset", "seed001", "--param", "kfp_m_per_n=nan"], "param kfp_m_per_n: nan"),
        (["--variability", "some"], "--variability: invalid choice: 'some'"),
        (["--offset", "1,2"], "is not 3 numbers; allowed: 3 numbers, each in [-0.06, 0.06] m"),
    ],
)
def test_bad_input_is_one_line_exit_2_no_traceback(args: list[str], needle: str) -> None:
    p = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "trial", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 2
    assert needle in p.stderr
    assert "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_trial_json_reports_an_unperturbed_hold() -> None:
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "grasplab.app.cli",
            "trial",
            "--object",
            "highlighter",
            "--grasp",
            "bi",
            "--pushes",
            "0",
            "--duration",
            "1.3",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    # No push: the highlighter stays held, nothing slips, no slip is detected.
    assert d["outcome"] == "held" and d["failure_reason"] == ""
    assert 0.0 <= d["slip_distance_m"] < 0.001
    assert d["slip_detected_s"] is None and d["true_slip_onset_s"] is None
    assert d["slip_events"] == 0
    # The bidigital grasp: the middle finger carries no reference; the force loop tracks.
    assert d["force_ref_n"][2] == 0.0 and d["force_ref_n"][0] > 0.0
    assert 0.0 <= d["mean_force_error_n"] < 0.5 * d["force_ref_n"][0]
    assert d["peak_force_n"] > d["force_ref_n"][0]
    assert d["spec"]["object"] == "highlighter" and d["spec"]["grasp"] == "bi"
    assert d["spec"]["pushes"] == 0 and d["spec"]["controller"] == "parallel"
    assert d["law_state"]["x_fs_m"][2] == 0.0  # the middle finger is out of the grasp
    assert d["release_s"] == pytest.approx(1.0)


def test_spec_validation_names_the_field() -> None:
    with pytest.raises(ParamError, match="direction: unknown 'sideways'; allowed: down"):
        TrialSpec(direction="sideways").validate()


def test_a_sensor_out_of_place_fails_the_build_not_the_readings() -> None:
    from grasplab.sim.mjcf import scene_xml
    from grasplab.sim.plans import plan_grasp
    from grasplab.sim.scene import SceneConfig, SceneError
    from grasplab.sim.sensordata import check_sensor_layout
    from grasplab.sim.world import World

    cfg = SceneConfig("cup", "tri")
    world = World.build(cfg)  # the shipped layout, the cup's wall plates included
    check_sensor_layout(world.model, len(world.wall_axes))
    # One more sensor ahead of the pads' contacts shifts everything the tick reads.
    xml = scene_xml(cfg, plan_grasp("cup", "tri", cfg.hand)).replace(
        "<sensor>", '<sensor>\n    <jointpos joint="thumb_aa"/>', 1
    )
    with pytest.raises(SceneError, match="sensordata layout: sensor 11 starts at 11"):
        check_sensor_layout(mujoco.MjModel.from_xml_string(xml), 0)
