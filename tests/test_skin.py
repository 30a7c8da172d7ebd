"""Soft objects that conform (sim.objects.Skin, sim.surfaces.skin_xml): under each sensed pad a
bed of sprung tiles, so the contact patch grows with the force, and each pad's truth is the
sum of its contacts with the tiles."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from grasplab.app.batch.protocol import build_rig
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.sim.hand import SENSED
from grasplab.sim.surfaces import SKIN_TILE_M
from grasplab.sim.world import World

INDEX = SENSED.index("index")


def _hold(refs: tuple[float, float, float], soft_model: str = "skin") -> World:
    """The parallel law holding the fixed sponge at the references, 2 s."""
    spec = TrialSpec(
        object="sponge",
        grasp="tri",
        start="fixed",
        pushes=0,
        slip=False,
        variability="none",
        duration_s=2.0,
        force_ref_n=refs,
        soft_model=soft_model,
    )
    rig, _, _ = build_rig(spec)
    while rig.world.time_s < 2.0:
        rig.tick()
    return rig.world


def _pad_contacts(world: World, finger: int) -> list[float]:
    """The normal forces of a sensed pad's contacts, N."""
    m, d = world.model, world.data
    pad = m.geom(f"{SENSED[finger]}_pad").id
    out = []
    for i in range(d.ncon):
        if pad in (d.contact[i].geom1, d.contact[i].geom2):
            f6 = np.zeros(6)
            mujoco.mj_contactForce(m, d, i, f6)
            out.append(float(f6[0]))
    return out


@pytest.mark.slow
def test_a_soft_objects_contact_patch_grows_with_the_force() -> None:
    light, firm = _hold((0.2, 0.1, 0.1)), _hold((2.0, 1.0, 1.0))
    f_light, f_firm = light.truth().normal_n[INDEX], firm.truth().normal_n[INDEX]
    a_light, a_firm = light.contact_patch_m2(INDEX), firm.contact_patch_m2(INDEX)
    assert f_firm > 4.0 * f_light > 0.2  # the grip did press harder
    assert a_light >= 2 * SKIN_TILE_M**2  # more than one tile even when light
    assert a_firm > 1.3 * a_light  # and the patch spread as the force rose
    # The pad's truth is its whole load: the sum over its contacts with the tiles.
    contacts = _pad_contacts(firm, INDEX)
    assert len(contacts) > 2
    assert f_firm == pytest.approx(sum(contacts), rel=0.02)


@pytest.mark.slow
def test_the_compliant_build_keeps_one_contact_whose_patch_does_not_spread() -> None:
    world = _hold((2.0, 1.0, 1.0), soft_model="contact")
    assert world.contact_patch_m2(INDEX) == 0.0  # no skin: no patch to measure
    assert 1 <= len(_pad_contacts(world, INDEX)) <= 2  # one primitive contact (a box face: 2)
