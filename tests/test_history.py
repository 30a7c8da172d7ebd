"""Scrub and fork (issue 24 item 4): the history keeps the last minute's poses and checkpoints;
"continue from here" restores a kept moment exactly, and a session with a drag, a scrub, a
fork and a law switch replays headless bit for bit."""

from __future__ import annotations

import json
from collections.abc import Iterator

import numpy as np
import pytest

from grasplab.app.live.engine import ConflictError, Engine
from grasplab.app.live.history import FRAME_TICKS
from grasplab.app.live.session import Session, replay
from grasplab.app.viewer.scrub import Scrub
from grasplab.client import Lab, LabError
from grasplab.core.params import ParamError

DT = 0.0005


@pytest.fixture
def engine() -> Iterator[Engine]:
    e = Engine()
    e.start()
    e.set_run(paused=True)
    e.step(round(1.5 / DT))  # released and held
    if e.session().ticks % FRAME_TICKS:
        e.step(-e.session().ticks % FRAME_TICKS)  # at a frame: the history holds this moment
    yield e
    e.stop()


def _object(engine: Engine) -> np.ndarray:
    return np.asarray(engine.snapshot().object_pos_m)


def _disturb(engine: Engine) -> np.ndarray:
    """The same disturbance each time: a push, a drag and its release, a gain change; the
    recorded rows of its 1.2 s."""
    engine.set_recording(True)
    engine.perturb("push", distance_m=0.01, speed_mps=0.04)
    engine.step(400)
    engine.drag(tuple(_object(engine) + np.array([0.0, 0.0, 0.02])), max_force_n=2.0)
    engine.step(300)
    engine.release_drag()
    engine.set_params({"kfp_m_per_n": 0.0007})
    engine.step(1700)
    rows = engine.recorded()
    engine.set_recording(False)
    return rows


def test_a_fork_goes_on_exactly_as_the_run_did_from_that_moment(engine: Engine) -> None:
    """The control run: the same disturbance from the forked moment gives the same rows, bit
    for bit, as it gave the first time: the state was restored whole (MuJoCo's and the law's,
    the filters', the noise generator's)."""
    here = engine.session().ticks
    t_here = engine.snapshot().time_s
    first = _disturb(engine)
    frame = engine.fork(tick=here)
    snap = engine.snapshot()
    assert frame.tick == here and snap.time_s == pytest.approx(t_here, abs=1e-12)
    assert snap.events[-1].kind == "fork" and f"tick {here}" in snap.events[-1].message
    assert snap.settings.params["kfp_m_per_n"] != 0.0007  # the gains of that moment, too
    again = _disturb(engine)
    assert len(first) == 2400 and np.array_equal(first, again)


def test_a_session_with_a_drag_a_scrub_a_fork_and_a_law_switch_replays(engine: Engine) -> None:
    start = _object(engine)
    for k in range(4):  # the user's point moving, as the gizmo's updates come
        engine.drag(tuple(start + np.array([0.003 * k, 0.0, 0.006 * k])), max_force_n=3.0)
        engine.step(80)
    engine.release_drag()
    engine.set_controller("hybrid")  # hands over without a reset: the history stays
    engine.step(600)
    # The scrub: the view looks 0.4 s back; the frame it shows is what the fork continues.
    scrub = Scrub()
    scrub.set(0.4)
    drawn, until_s = scrub.view(engine, engine.snapshot())
    frame = scrub.frame(engine, engine.snapshot())
    assert frame is not None and until_s == frame.time_s
    assert np.array_equal(drawn.body_pos, frame.body_pos) and drawn.contacts is frame.contacts
    engine.fork(time_s=frame.time_s)
    assert np.array_equal(engine.snapshot().body_pos, frame.body_pos)  # the scrubbed pose
    engine.set_recording(True)
    engine.drag(tuple(start + np.array([0.0, 0.004, 0.01])), max_force_n=3.0)
    engine.step(500)
    engine.set_controller("parallel")
    engine.step(500)
    live = engine.recorded()
    session = Session.from_dict(json.loads(engine.session().to_json()))  # as a file holds it
    kinds = [c.kind for _, c in session.commands]
    assert {"set_drag", "fork", "set_controller"} <= set(kinds)
    result = replay(session)
    assert result.errors == []
    assert len(live) == 1000 and np.array_equal(result.rows[-len(live) :], live)
    end = engine.session()  # nothing ran since
    assert end.ticks == session.ticks


def test_a_fork_outside_the_history_is_refused_and_changes_nothing(engine: Engine) -> None:
    ep, t = engine.snapshot().episode, engine.snapshot().time_s
    with pytest.raises(ConflictError, match=r"not a frame of the history; allowed: multiples"):
        engine.fork(tick=engine.session().ticks + 1)
    with pytest.raises(ConflictError, match=r"outside the history; allowed: .* to .* s"):
        engine.fork(time_s=t + 5.0)
    with pytest.raises(ParamError, match="exactly one of tick and time_s"):
        engine.fork()
    assert (engine.snapshot().episode, engine.snapshot().time_s) == (ep, t)
    engine.reset()  # a new episode: the past is another run's
    with pytest.raises(ConflictError, match="history is empty"):
        engine.fork(time_s=0.0)


def test_history_and_fork_over_http(lab: Lab) -> None:
    lab.set_run(paused=True)
    try:
        h = lab.history()
        assert h["frames"] == len(h["ticks"]) == len(h["time_s"]) and h["frames"] > 2
        assert h["frame_period_s"] == pytest.approx(FRAME_TICKS * DT)
        back = h["time_s"][-3]
        f = lab.history(time_s=back)["frame"]
        assert f["time_s"] == back and f["tick"] == h["ticks"][-3]
        names = [b["name"] for b in f["bodies"]]
        assert "object" in names and all(len(b["wxyz"]) == 4 for b in f["bodies"])
        episode = lab.state()["episode"]
        out = lab.fork(time_s=back)
        assert out["forked_from"] == {"tick": f["tick"], "time_s": back}
        assert out["episode"] == episode + 1 and out["time_s"] == pytest.approx(back)
        with pytest.raises(LabError) as e:
            lab.fork(tick=1)
        assert e.value.status == 409 and "not a frame of the history" in str(e.value)
        with pytest.raises(LabError) as e:
            lab.request("POST", "/api/run/forks", json={"tick": 40, "time_s": 1.0})
        assert e.value.status == 422
    finally:
        lab.set_run(paused=False)
