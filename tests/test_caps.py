"""The silicone caps over the sensed pads (sim.fingers._cap_xml) and the FSRs under them
(sim.tick.sense_hand, sim.sensors.fsr_area_weight, sim.caps.touch_places)."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pytest

from grasplab.app.batch.protocol import build_rig
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.core.fixedmath import acos
from grasplab.core.signals import Observation
from grasplab.sim.hand import SENSED, HandParams
from grasplab.sim.scene import SceneConfig
from grasplab.sim.sensors import (
    FSR_ACTIVE_RADIUS_M,
    TABLE1_RMSE_V,
    FsrParams,
    fsr_area_weight,
)
from grasplab.sim.tick import (
    CAP_CONTACT,
    CAP_FSR,
    CAP_NORMAL,
    CAP_PRESS,
    CAP_STRIDE,
    CAPS,
    TIP_STRIDE,
    TIPS,
)
from grasplab.sim.variability import DEFAULT, draw
from grasplab.sim.world import World

QUIET = FsrParams(noise_v=0.0)  # no voltage noise, no offset: the reading is the model's


def _pressed(world: World, finger: str, joint: str, force_n: float) -> float:
    """Press finger's cap with force_n along the cap joint's own axis (object away, hand
    open, every drive off) and return the joint's deflection once it has settled, m."""
    m, d = world.model, world.data
    axis = d.joint(f"{finger}_cap_{joint}").xaxis.copy()
    body = m.body(f"{finger}_cap").id
    for _ in range(600):  # 0.3 s: the cap's mode (about 370 Hz) settles in a few ms
        d.xfrc_applied[body, :3] = force_n * axis
        world.step()
    return float(d.joint(f"{finger}_cap_{joint}").qpos[0])


@pytest.mark.parametrize("finger", SENSED)
def test_a_cap_deflects_by_its_declared_stiffness_normal_and_across(finger: str) -> None:
    hand = HandParams()
    world = World.build(SceneConfig("cup", "tri", start="free", hand=hand), QUIET)
    # The finger leans on its extension stop, so the load is the cap's alone.
    push = 2.0
    normal = _pressed(world, finger, "n", push)
    assert normal == pytest.approx(push / hand.cap_normal_n_per_m, rel=0.03)
    world.reset()
    k_t = hand.cap_normal_n_per_m * hand.cap_shear_ratio
    across = _pressed(world, finger, "t2", 0.5)
    assert across == pytest.approx(0.5 / k_t, rel=0.03)


def test_the_fsr_reads_the_caps_spring_force_through_eq11() -> None:
    world = World.build(SceneConfig("cup", "tri", start="free"), QUIET)
    obs = Observation()
    push = 3.0
    _pressed(world, "index", "n", push)
    for _ in range(400):  # the cap's 20 ms lag, ten times over
        world.sense(obs)
    # Read back through eq. 11 and the controller's calibration: the force on the cap.
    assert obs.force_n[1] == pytest.approx(push, rel=0.03)
    assert obs.force_n[0] == 0.0 and obs.force_n[2] == 0.0  # the other caps bear nothing


def _read_at(world: World, distance_m: float, press_m: float) -> float:
    """The index FSR's settled reading for a contact distance_m from its centre with the cap
    pressed press_m (sensordata written by hand: the sensor model alone)."""
    sd = world.data.sensordata
    o = CAPS + 1 * CAP_STRIDE
    centre = sd[o + CAP_FSR : o + CAP_FSR + 3].copy()
    sd[TIPS + 1 * TIP_STRIDE] = 1.0  # the index pad in contact
    sd[o + CAP_CONTACT : o + CAP_CONTACT + 3] = centre + np.array([distance_m, 0.0, 0.0])
    sd[o + CAP_NORMAL : o + CAP_NORMAL + 3] = -world.data.joint("index_cap_n").xaxis  # outward
    sd[o + CAP_PRESS : o + CAP_PRESS + 3] = (press_m, 0.0, 0.0)  # pressed in, not sheared
    obs = Observation()
    for _ in range(1000):  # the cap's 20 ms lag, 25 times over: settled to 1e-10
        world.sense(obs)
    return float(obs.force_n[1])


@pytest.mark.parametrize("spread", [FSR_ACTIVE_RADIUS_M, 0.004, 0.008])
def test_a_contact_off_the_active_disc_is_read_by_its_share_on_it(spread: float) -> None:
    world = World.build(
        SceneConfig("cup", "tri"), FsrParams(noise_v=0.0, load_spread_radius_m=spread)
    )
    k = world.cfg.hand.cap_normal_n_per_m
    press = 2.0 / k  # 2 N on the cap
    centred = _read_at(world, 0.0, press)
    assert centred == pytest.approx(2.0, rel=0.01)
    readings = [_read_at(world, d * 1e-3, press) for d in (1.0, 3.0, 5.0, 7.0, 11.0)]
    assert all(a >= b - 1e-6 for a, b in itertools.pairwise(readings))  # falls off
    assert readings[-1] == 0.0  # past the spread and the disc: nothing reaches the FSR
    # Each reading is the share of the spread load on the disc, through eq. 11.
    for d, r in zip((1.0, 3.0, 5.0, 7.0), readings, strict=False):
        share = fsr_area_weight(d * 1e-3, FSR_ACTIVE_RADIUS_M, spread)
        expected = 2.0 * share if 2.0 * share >= QUIET.threshold_n else 0.0
        assert r == pytest.approx(expected, rel=0.01, abs=1e-6)


def test_the_area_weight_is_the_overlap_of_two_discs() -> None:
    r = FSR_ACTIVE_RADIUS_M
    # Equal discs: (2/pi)(acos u - u sqrt(1 - u^2)), u = d / 2r.
    for d in (0.0, 0.5e-3, 2e-3, 4e-3, 5e-3):
        u = d / (2 * r)
        by_hand = (2 / math.pi) * (math.acos(u) - u * math.sqrt(1 - u * u))
        assert fsr_area_weight(d, r, r) == pytest.approx(by_hand, abs=1e-7)
    assert fsr_area_weight(2 * r, r, r) == 0.0
    # A wider spread covers the disc whole until its edge reaches the disc's.
    assert fsr_area_weight(0.008 - r, r, 0.008) == pytest.approx(1.0)
    assert fsr_area_weight(0.008 + r, r, 0.008) == 0.0


def test_the_tick_acos_is_accurate_over_its_whole_range() -> None:
    xs = np.linspace(-1.0, 1.0, 20001)
    err = max(abs(acos(float(x)) - math.acos(float(x))) for x in xs)
    assert err < 3e-8


def test_each_fsr_sits_where_its_pad_first_touches_the_object() -> None:
    spec = TrialSpec(object="cup", grasp="tri", preset="seed000", variability="none", pushes=0)
    rig, _, pert = build_rig(spec)
    rig.after_release(pert)
    world = rig.world
    sd = world.data.sensordata
    first: dict[int, float] = {}
    while len(first) < 3 and world.time_s < 1.0:
        rig.tick()
        for k in range(3):
            o = CAPS + k * CAP_STRIDE
            if k not in first and sd[TIPS + k * TIP_STRIDE] > 0.0:
                gap = sd[o + CAP_CONTACT : o + CAP_CONTACT + 3] - sd[o + CAP_FSR : o + CAP_FSR + 3]
                first[k] = float(np.linalg.norm(gap))
    assert len(first) == 3, "a sensed pad never touched the cup"
    assert max(first.values()) < 1e-3, first  # within 1 mm of the FSR's centre


def test_a_trials_fsr_errors_have_table1s_rms() -> None:
    rng = np.random.default_rng(7)
    offsets = np.array([draw(DEFAULT, rng).fsr_offset_v for _ in range(4000)])
    rms = np.sqrt((offsets**2).mean(axis=0))
    assert rms == pytest.approx(np.array(TABLE1_RMSE_V), rel=0.05)


def test_the_caps_sit_on_the_sensed_pads_only() -> None:
    world = World.build(SceneConfig("cup", "power"), QUIET)
    m = world.model
    for f in ("thumb", "index", "middle", "ring", "little"):
        has_cap = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"{f}_cap") >= 0
        assert has_cap == (f in SENSED), f
