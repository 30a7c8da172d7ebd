"""The hand-object contacts (sim.contacts) against the physics worked out by hand: a held cup's
contact forces carry its weight, each force is MuJoCo's own, a push drives the contacts onto
their friction cones, and reading them leaves the trajectory bit for bit as it was."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasplab.app.rig import Rig, build_controller
from grasplab.sim.contacts import ContactReader
from grasplab.sim.perturb import Perturbation, ProbePush
from grasplab.sim.scene import SceneConfig
from grasplab.sim.tally import TRUE_SLIP_SPEED_MPS
from grasplab.sim.world import World

HOLD_S = 1.5  # the scene lets go of the cup at about 1 s: half a second of a free hold
PUSH_ONSET_S = 1.5


def _held_cup(pushes: list[Perturbation] | None = None) -> Rig:
    rig = Rig(World.build(SceneConfig("cup", "tri")), build_controller("parallel"))
    if pushes:
        rig.after_release(pushes)
    return rig


def _tick_for(rig: Rig, seconds: float) -> None:
    for _ in range(round(seconds / rig.world.dt)):
        rig.tick()


@pytest.fixture(scope="module")
def held() -> Rig:
    rig = _held_cup()
    _tick_for(rig, HOLD_S)
    assert rig.world.released and rig.recorder.m.outcome not in ("dropped", "crushed")
    return rig


def test_a_held_cups_contact_forces_carry_its_weight(held: Rig) -> None:
    """Released and still, the cup (with its wall plates) is held by the pads alone: the
    forces the hand exerts on it sum to m g upward, nothing sideways."""
    w = held.world
    c = ContactReader(w.model).read(w.data)
    assert sorted(c.hand_body) == ["index_cap", "middle_cap", "thumb_cap"]
    assert sorted(c.object_body) == ["wall_index", "wall_middle", "wall_thumb"]
    total = (c.normal * c.normal_n[:, None] + c.tangential_n).sum(axis=0)
    weight = float(w.model.body_subtreemass[w.object_body_id]) * 9.81
    assert total[2] == pytest.approx(weight, rel=0.01)
    assert np.abs(total[:2]).max() < 0.01 * weight
    assert np.allclose(np.linalg.norm(c.normal, axis=1), 1.0)
    # The normals point from the hand into the object: towards the cup's axis.
    axis = w.data.xpos[w.object_body_id]
    inward = np.sum(c.normal[:, :2] * (axis[:2] - c.pos_m[:, :2]), axis=1)
    assert (inward > 0.0).all()


def test_each_contact_is_mujocos_own_force_and_its_cone_use(held: Rig) -> None:
    """Each row is mj_contactForce's force rotated out of the contact frame, and its cone use
    is |f_t| / (mu f_n) worked from that force; a stick grasp sits inside its cones."""
    m, d = held.world.model, held.world.data
    c = ContactReader(m).read(d)
    f6 = np.zeros(6)
    for k in range(len(c)):
        i = next(
            j for j in range(d.ncon) if np.array_equal(d.contact[j].pos, c.pos_m[k])
        )  # the same MuJoCo contact
        mujoco.mj_contactForce(m, d, i, f6)
        frame = d.contact[i].frame.reshape(3, 3)
        hand_is_geom1 = m.body(m.geom_bodyid[d.contact[i].geom1]).name == c.hand_body[k]
        sign = 1.0 if hand_is_geom1 else -1.0
        assert c.normal_n[k] == pytest.approx(f6[0], rel=1e-12)
        assert np.allclose(c.tangential_n[k], sign * (f6[1] * frame[1] + f6[2] * frame[2]))
        mu = d.contact[i].friction[0]
        assert c.mu[k] == mu
        assert c.cone_use[k] == pytest.approx(np.hypot(f6[1], f6[2]) / (mu * f6[0]))
    assert ((c.cone_use >= 0.0) & (c.cone_use <= 1.0 + 1e-6)).all()
    assert not c.sliding.any()  # held still: creeping far below the true-slip speed
    assert c.sliding_mps.max() < TRUE_SLIP_SPEED_MPS


def test_the_sliding_speed_and_forces_agree_with_the_pads_contact_sensors(held: Rig) -> None:
    """The world's ground truth (MuJoCo's contact sensors on the pads, reduced to the
    strongest contact) reads the same pad loads and slip speeds as the contact list."""
    w = held.world
    c = ContactReader(w.model).read(w.data)
    truth = held.truth
    for k in range(3):
        (row,) = np.flatnonzero(c.tip == k)
        assert c.normal_n[row] == pytest.approx(truth.normal_n[k], rel=1e-9)
        assert np.linalg.norm(c.tangential_n[row]) == pytest.approx(truth.tangential_n[k], rel=1e-9)
        assert c.sliding_mps[row] == pytest.approx(truth.slip_speed_mps[k], rel=1e-6, abs=1e-9)
    assert c.tip_cone_use() == tuple(float(c.cone_use[c.tip == k][0]) for k in range(3))


def test_a_push_drives_the_contacts_onto_their_cones_before_the_detector_reports() -> None:
    """Seed 000's probe push: the pads' cone use climbs to 1 (they slide) and it gets there
    no later than the slip detector's first report."""
    rig = _held_cup([ProbePush(onset_s=PUSH_ONSET_S)])
    reader = ContactReader(rig.world.model)
    times, use, slide, detected = [], [], [], []
    for _ in range(round(2.2 / rig.world.dt)):
        rig.tick()
        if rig.world.tick_count % 10 == 0:  # the engine's snapshot rate (5 ms chunks)
            c = reader.read(rig.world.data)
            times.append(rig.world.time_s)
            use.append(max(c.tip_cone_use()))
            slide.append(bool(c.sliding.any()))
            detected.append(bool(rig.obs.slip.any()))
    t, u = np.array(times), np.array(use)
    assert rig.release_s is not None
    before = u[(t > rig.release_s + 0.1) & (t < PUSH_ONSET_S + rig.release_delay_s)]
    assert before.max() < 0.95  # held: inside the cones
    on_cone = np.flatnonzero(u >= 0.99)
    assert len(on_cone), "the push never brought a contact onto its cone"
    assert any(np.array(slide)[on_cone])
    first_report = np.flatnonzero(detected)
    if len(first_report):
        assert t[on_cone[0]] <= t[first_report[0]]


def test_reading_the_contacts_leaves_the_trajectory_bit_for_bit() -> None:
    """The same trial with the contacts read after every 5 ms chunk and without: the same
    state at the end, to the last bit."""
    runs = []
    for read in (False, True):
        rig = _held_cup([ProbePush(onset_s=1.2)])
        reader = ContactReader(rig.world.model)
        for i in range(round(1.6 / rig.world.dt)):
            rig.tick()
            if read and i % 10 == 9:
                reader.read(rig.world.data)
        d = rig.world.data
        runs.append((d.qpos.copy(), d.qvel.copy(), d.act.copy(), rig.obs.force_n.copy()))
    for a, b in zip(*runs, strict=True):
        assert np.array_equal(a, b)
