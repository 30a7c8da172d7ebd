"""Seed 003's finger-base force sensors (sim.sensors.FORCE_SENSORS "base-ft")."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import Rig
from grasplab.controllers import make_controller
from grasplab.core.params import ParamError
from grasplab.sim.scene import SceneConfig, SceneError
from grasplab.sim.sensors import BaseFtParams
from grasplab.sim.world import World

FINGERS = ("thumb", "index", "middle")


def _in_subtree(m: mujoco.MjModel, body: int, root: int) -> bool:
    while body != 0:
        if body == root:
            return True
        body = int(m.body_parentid[body])
    return False


def _contact_load(w: World, finger: str) -> np.ndarray:
    """The sum of the contact forces on a finger (every phalanx and its cap), world axes."""
    m, d = w.model, w.data
    root = m.body(f"{finger}_prox").id
    total, f6 = np.zeros(3), np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        on1 = _in_subtree(m, int(m.geom_bodyid[c.geom1]), root)
        on2 = _in_subtree(m, int(m.geom_bodyid[c.geom2]), root)
        if on1 == on2:
            continue
        mujoco.mj_contactForce(m, d, i, f6)
        world = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2, from geom1
        total += world if on2 else -world
    return total


def test_the_base_sensor_carries_the_contact_forces_on_its_finger() -> None:
    """Pressed on the fixed cup, each base reads the finger's contacts (the palm holds the
    finger against them: the same force, opposite), and its reading settles on that load."""
    cfg = SceneConfig("cup", "tri", start="fixed", force_sensor="base-ft")
    w = World.build(cfg, seed=0, ft=BaseFtParams(noise_n=0.0))
    rig = Rig(w, make_controller("pd"), force_ref_n=(2.0, 1.0, 1.0))
    for _ in range(round(2.0 / w.dt)):
        rig.tick()
    for k, f in enumerate(FINGERS):
        load, contacts = w.base_force_truth(k), _contact_load(w, f)
        assert np.linalg.norm(contacts) > 0.5, f  # it presses
        assert np.allclose(load, -contacts, atol=0.01), (f, load, contacts)
        assert rig.obs.force_n[k] == pytest.approx(np.linalg.norm(load), abs=0.02), f


def test_the_base_sensor_reads_nothing_in_free_space_at_rest() -> None:
    """The tare takes out the finger's weight: closed on air and still, each base reads
    under a tenth of that weight, and the reading is zero. (While the finger accelerates, its
    inertia loads the base: a real sensor there reads it too.)"""
    cfg = SceneConfig("orange", "tri", start="free", force_sensor="base-ft")
    w = World.build(cfg, seed=0, ft=BaseFtParams(noise_n=0.0))
    rig = Rig(w, make_controller("pd"))
    for _ in range(round(1.5 / w.dt)):
        rig.tick()
    m = w.model
    for k, f in enumerate(FINGERS):
        weight = float(m.body_subtreemass[m.body(f"{f}_prox").id] * 9.81)
        assert np.linalg.norm(w.base_force_truth(k)) < 0.1 * weight, f
    assert (rig.obs.force_n == 0.0).all()


def test_only_base_ft_scenes_carry_the_base_sensors() -> None:
    plain = World.build(SceneConfig("cup", "tri"))
    based = World.build(SceneConfig("cup", "tri", force_sensor="base-ft"))
    assert based.model.nsensordata == plain.model.nsensordata + 3 * len(FINGERS)
    with pytest.raises(SceneError, match="force_sensor: unknown 'strain'; allowed: fsr, base-ft"):
        SceneConfig("cup", "tri", force_sensor="strain")
    with pytest.raises(ParamError, match="force_sensor: unknown 'strain'; allowed: fsr, base-ft"):
        TrialSpec(force_sensor="strain").validate()


def _finger_normals(w: World, finger: str) -> list[float]:
    """The normal force of each of a finger's contacts with the object (mj_contactForce)."""
    m, d = w.model, w.data
    root, obj = m.body(f"{finger}_prox").id, m.body("object").id
    out, f6 = [], np.zeros(6)
    for i in range(d.ncon):
        c = d.contact[i]
        b1, b2 = int(m.geom_bodyid[c.geom1]), int(m.geom_bodyid[c.geom2])
        if (_in_subtree(m, b1, root) and _in_subtree(m, b2, obj)) or (
            _in_subtree(m, b2, root) and _in_subtree(m, b1, obj)
        ):
            mujoco.mj_contactForce(m, d, i, f6)
            out.append(float(f6[0]))
    return out


def test_the_link_sensor_sums_the_normal_forces_of_every_link_of_a_finger() -> None:
    """Seed 002's tactile sum: in a power grasp the index touches the bottle with more than
    one link, and its reading is the sum of all their normal forces."""
    from grasplab.sim.sensors import LINK_CONTACTS, LINKS_FILTER_S

    cfg = SceneConfig("bottle", "power", start="fixed", force_sensor="links")
    w = World.build(cfg, seed=0)
    rig = Rig(w, make_controller("pd"), force_ref_n=(4.0, 2.0, 2.0))
    for _ in range(round((0.6 + 10 * LINKS_FILTER_S) / w.dt)):
        rig.tick()
    normals = _finger_normals(w, "index")
    assert 2 <= len(normals) <= LINK_CONTACTS, normals  # the wrap: phalanx and pad
    assert w.link_force_truth(1) == pytest.approx(sum(normals), rel=1e-9)
    assert w.link_force_truth(1) > max(normals)  # more than the strongest link alone
    for k, f in enumerate(FINGERS):
        total = sum(_finger_normals(w, f))
        assert rig.obs.force_n[k] == pytest.approx(total, rel=0.02, abs=0.02), f
