"""The cup's giving wall (sim.objects.Wall, sim.surfaces.wall_xml): plates on sprung slides
where the sensed pads meet it, and "crushed" judged by how far a plate is pressed in."""

from __future__ import annotations

import mujoco
import pytest

from grasplab.app.batch.protocol import build_rig
from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.sim.hand import SENSED
from grasplab.sim.objects import CUP_CRUSH_DEFLECTION, CUP_WALL_STIFFNESS, OBJECTS
from grasplab.sim.scene import SceneConfig
from grasplab.sim.tick import TIP_STRIDE, TIPS, WALL
from grasplab.sim.world import World

# Seed 000's published law holding the cup at rest (issue 21's hold).
HOLD = {"object": "cup", "grasp": "tri", "preset": "seed000", "pushes": 0, "slip": False}


def _held_cup(**fields: object) -> World:
    """The seed000 hold of the cup, run to 2.5 s (1 s past the release), no variability."""
    spec = TrialSpec(**{**HOLD, **fields}, variability="none", duration_s=2.5)  # type: ignore[arg-type]
    rig, _, _ = build_rig(spec)
    while rig.world.time_s < 2.5:
        rig.tick()
    return rig.world


def test_a_plate_is_pressed_in_by_its_pads_force_over_the_walls_stiffness() -> None:
    world = _held_cup()
    sd = world.sensordata
    for k, f in enumerate(SENSED):
        force = float(sd[TIPS + k * TIP_STRIDE + 1])  # the pad's true normal force
        assert force > 0.2, f"{f} does not press the cup"
        # The plate's spring carries the pad's load (its slide is along the contact's
        # normal where the plan touches): x = F / k, within the contact's drift off it.
        assert float(sd[WALL + k]) == pytest.approx(force / CUP_WALL_STIFFNESS, rel=0.1), f


def test_a_stiffer_wall_gives_less_under_the_same_grip() -> None:
    soft = _held_cup(wall_stiffness_n_per_m=200.0).sensordata[WALL : WALL + 3].copy()
    stiff = _held_cup(wall_stiffness_n_per_m=1000.0).sensordata[WALL : WALL + 3].copy()
    assert all(s > 2.0 * h for s, h in zip(soft, stiff, strict=True))


def test_the_sensed_pads_meet_the_walls_plates_not_the_rigid_body() -> None:
    world = _held_cup()
    m, d = world.model, world.data
    pads = {m.geom(f"{f}_pad").id: f for f in SENSED}
    met: set[tuple[str, str]] = set()
    for c in d.contact[: d.ncon]:
        for pad, other in ((c.geom1, c.geom2), (c.geom2, c.geom1)):
            if pad in pads:
                met.add((pads[pad], mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, other)))
    assert met == {(f, f"wall_{f}_geom") for f in SENSED}


def test_the_cup_is_crushed_by_its_walls_deflection_not_a_force() -> None:
    assert OBJECTS["cup"].crush_force_n is None
    held = run_trial(TrialSpec(**HOLD, variability="none"))  # type: ignore[arg-type]
    assert held.metrics.outcome == "held"
    assert 0.0 < held.metrics.peak_wall_deflection_m < CUP_CRUSH_DEFLECTION
    # The same grip on a wall that creases at a third of what it is pressed in.
    shallow = held.metrics.peak_wall_deflection_m / 3.0
    spec = TrialSpec(**HOLD, variability="none", crush_deflection_m=shallow)  # type: ignore[arg-type]
    crushed = run_trial(spec)
    assert crushed.metrics.outcome == "crushed"
    assert "wall pressed in" in crushed.metrics.failure_reason


def test_a_rigid_object_has_no_plates_and_keeps_its_crush_force() -> None:
    world = World.build(SceneConfig("egg", "tri", start="fixed"))
    assert world.wall_axes == {}
    assert not any(
        mujoco.mj_id2name(world.model, mujoco.mjtObj.mjOBJ_BODY, b).startswith("wall_")
        for b in range(world.model.nbody)
    )
    assert OBJECTS["egg"].crush_force_n is not None
