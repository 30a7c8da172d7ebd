"""Dragging the object (sim.drag, issue 24 item 3): a bounded spring pulls the held cup toward
the user's point, as logged engine commands that replay bit for bit; over HTTP too."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from grasplab.app.live.engine import Engine
from grasplab.app.live.session import replay
from grasplab.app.rig import Rig
from grasplab.client import Lab, LabError
from tests.conftest import wait_for

DT = 0.0005


@pytest.fixture
def engine() -> Iterator[Engine]:
    e = Engine()
    e.start()
    e.set_run(paused=True)
    e.step(round(1.5 / DT))  # released and held
    yield e
    e.stop()


def _object(engine: Engine) -> np.ndarray:
    return np.asarray(engine.snapshot().object_pos_m)


def test_a_drag_pulls_the_object_toward_the_point_with_at_most_its_force(engine: Engine) -> None:
    start = _object(engine)
    target = start + np.array([0.0, 0.0, 0.05])  # 5 cm up, out of the grasp
    forces: list[float] = []

    def record(rig: Rig) -> None:
        forces.append(float(np.linalg.norm(rig.world.drag_force_n)))

    engine.drag(tuple(target), stiffness_n_per_m=400.0, max_force_n=3.0)
    for _ in range(40):  # 0.4 s, the force read every 10 ms
        engine.step(20)
        engine.inject(record)
    moved = _object(engine) - start
    assert moved[2] > 0.005  # pulled up by more than 5 mm
    assert max(forces) <= 3.0 + 1e-9 and max(forces) > 2.9  # clipped at its bound, reached
    engine.release_drag()
    engine.step(20)
    engine.inject(record)
    assert forces[-1] == 0.0  # let go


def test_a_drag_of_no_force_changes_nothing(engine: Engine) -> None:
    """The control run: the same ticks with a drag whose force is bounded at 0 leave the
    object exactly where it goes without one (the spring, not the command, moves it)."""
    session0 = engine.session()
    engine.drag(tuple(_object(engine) + 0.05), max_force_n=0.0)
    engine.step(400)
    with_drag = _object(engine)
    plain = replay(session0)  # the same session up to the drag, then stepped as far
    lab = plain.lab
    for _ in range(400):
        lab.tick()
    assert np.array_equal(lab.rig.world.data.xpos[lab.rig.world.object_body_id], with_drag)


def test_a_session_with_drags_replays_bit_for_bit(engine: Engine) -> None:
    engine.set_recording(True)
    start = _object(engine)
    for k in range(5):  # the user's point moving in steps, as the gizmo's updates come
        engine.drag(tuple(start + np.array([0.004 * k, 0.0, 0.01 * k])), max_force_n=4.0)
        engine.step(60)
    engine.release_drag()
    engine.step(200)
    live = engine.recorded()
    session = engine.session()
    kinds = [c.kind for _, c in session.commands]
    assert kinds.count("set_drag") == 6
    result = replay(session)
    assert result.errors == []
    begin = len(result.rows) - len(live)
    assert len(live) > 400 and np.array_equal(result.rows[begin:], live)


@pytest.mark.slow
def test_drag_over_http_and_its_bad_input(lab: Lab) -> None:
    def drags() -> int:  # the shared server's session holds other tests' drags too
        return [c["kind"] for c in lab.session()["commands"]].count("set_drag")

    lab.reset()  # a held cup to drag (an earlier test's dropped one may have rolled away)
    before = wait_for(lab, lambda s: s["grasp"]["released"] and s["time_s"] > 1.5)["object_pos_m"]
    logged = drags()
    target = [before[0], before[1], before[2] + 0.05]
    d = lab.request("PUT", "/api/drag", json={"target_m": target, "max_force_n": 4.0})
    assert d["dragging"] is True and d["stiffness_n_per_m"] == 200.0
    with pytest.raises(LabError) as e:
        lab.request("PUT", "/api/drag", json={"target_m": [0, 0, 5]})
    assert e.value.status == 422 and "target_m" in e.value.problem["detail"]
    with pytest.raises(LabError) as e:
        lab.request("PUT", "/api/drag", json={"max_force_n": 1.0})
    assert e.value.status == 422 and "target_m: required" in e.value.problem["detail"]
    assert lab.request("DELETE", "/api/drag") == {"dragging": False}
    assert drags() == logged + 2  # the refused ones are not logged
