"""The live engine in-process: commands, pause and step, divergence recovery, telemetry ring.

Each test has an engine of its own, paused, and advances it by exact steps (unpaced while
paused): what it checks happens at a known simulated time, not after a sleep."""

from __future__ import annotations

import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

from grasplab.app.live.commands import from_dict
from grasplab.app.live.controls import COMMAND_TIMEOUT_S
from grasplab.app.live.engine import ConflictError, Engine
from grasplab.app.live.telemetry import Telemetry
from grasplab.app.rig import Rig
from grasplab.controllers.parallel import ParallelParams
from grasplab.core.params import ParamError

DT = 0.0005
CHECK_TICKS = 20  # the world checks for divergence every 10 ms


@pytest.fixture
def engine() -> Iterator[Engine]:
    e = Engine()
    e.start()
    e.set_run(paused=True)
    yield e
    e.stop()


def _advance(engine: Engine, seconds: float) -> float:
    """Step the paused engine by a simulated time; the time afterwards."""
    return engine.step(round(seconds / DT))


def _wait(pred: object, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not pred():  # type: ignore[operator]
        assert time.monotonic() < deadline, "condition not met in time"
        time.sleep(0.01)


def _nan_velocity(rig: Rig) -> None:
    rig.world.data.qvel[:] = float("nan")


def test_divergence_resets_to_the_initial_scene_and_is_reported(engine: Engine) -> None:
    _advance(engine, 1.2)
    ep = engine.snapshot().episode
    engine.inject(_nan_velocity)
    engine.step(CHECK_TICKS)
    snap = engine.snapshot()
    assert snap.episode == ep + 1 and snap.events[-1].kind == "diverged"
    assert "bad velocity" in snap.events[-1].message
    assert snap.time_s < 0.01 and not snap.released  # back at the start, hand closing again
    assert _advance(engine, 0.05) == pytest.approx(snap.time_s + 0.05)  # and running on


def test_diverging_again_at_once_restores_default_gains(engine: Engine) -> None:
    engine.set_params({"kp_n_per_m": 5e5})
    _advance(engine, 1.2)
    ep = engine.snapshot().episode
    engine.inject(_nan_velocity)
    engine.step(CHECK_TICKS)
    assert engine.snapshot().episode == ep + 1
    assert engine.snapshot().settings.params["kp_n_per_m"] == 5e5  # first time: gains kept
    engine.inject(_nan_velocity)
    engine.step(CHECK_TICKS)
    assert engine.snapshot().episode == ep + 2
    snap = engine.snapshot()
    assert snap.settings.params["kp_n_per_m"] == ParallelParams().kp_n_per_m
    assert "gains back to default" in snap.events[-1].message


def test_a_failing_command_fails_alone(engine: Engine) -> None:
    def boom(_: Rig) -> None:
        raise RuntimeError("bad command")

    with pytest.raises(RuntimeError, match="bad command"):
        engine.inject(boom)
    with pytest.raises(ParamError, match=r"kd_ns_per_m: -1 is out of range"):
        engine.set_params({"kd_ns_per_m": -1})
    t = engine.snapshot().time_s
    assert engine.step(1) == pytest.approx(t + DT)  # the engine goes on
    engine.set_run(paused=False)
    _wait(lambda: engine.snapshot().time_s > t + 0.01)  # and runs on its own


def test_paused_engine_applies_commands_and_steps_exactly(engine: Engine) -> None:
    t0 = engine.snapshot().time_s
    engine.set_force_refs((1.0, 0.5, 0.5))
    assert engine.snapshot().force_ref_n == (1.0, 0.5, 0.5)  # applied while paused
    assert engine.snapshot().time_s == t0
    assert engine.step(3) == pytest.approx(t0 + 3 * 0.0005)
    engine.set_run(paused=False)
    with pytest.raises(ConflictError):
        engine.step(1)


def test_a_long_pause_keeps_the_law_state_history(engine: Engine) -> None:
    _advance(engine, 1.5)
    t_before, _ = engine.law_trace("x_fs_m", 60.0)
    time.sleep(0.5)  # paused: snapshots go on at 100 Hz, at the same simulated instant
    t_after, _ = engine.law_trace("x_fs_m", 60.0)
    assert len(t_after) == len(t_before) and bool(np.all(np.diff(t_after) > 0))


def test_telemetry_ring_keeps_the_newest_rows_in_order() -> None:
    tel = Telemetry(("time_s", "x"), capacity=10)
    for start in range(0, 25, 5):
        t = np.arange(start, start + 5, dtype=float)
        tel.append(np.column_stack((t, 2 * t)))
    rows = tel.rows()
    assert rows[:, 0].tolist() == list(range(15, 25))
    assert tel.since(19.0)[:, 0].tolist() == [20, 21, 22, 23, 24]
    assert tel.since(14.0, every=3)[:, 0].tolist() == [15, 18, 21, 24]
    assert tel.since(-1.0, max_rows=2)[:, 0].tolist() == [23, 24]
    tel.clear()
    assert len(tel.rows()) == 0


def test_switching_laws_hands_over_without_a_jump_or_resets_and_says_which(
    engine: Engine,
) -> None:
    _advance(engine, 1.5)
    ep = engine.snapshot().episode
    assert engine.set_controller("pd") == "reset"  # PD cannot take over a live grasp
    snap = engine.snapshot()
    assert snap.episode == ep + 1 and "grasp reset" in snap.events[-1].message
    _advance(engine, 1.5)
    before = np.array(engine.snapshot().drive_target)
    assert engine.set_controller("parallel") == "handed over"
    engine.step(1)
    after = np.array(engine.snapshot().drive_target)
    snap = engine.snapshot()
    assert snap.episode == ep + 1 and "without a jump" in snap.events[-1].message
    # No jump: the slider targets move by less than one encoder count (25 mm / 255).
    assert np.abs(after - before).max() < 0.025 / 255


def test_concurrent_gain_changes_both_land(engine: Engine) -> None:
    engine.set_params({}, replace=True)
    t1 = threading.Thread(target=engine.set_params, args=({"kp_n_per_m": 5e5},))
    t2 = threading.Thread(target=engine.set_params, args=({"kd_ns_per_m": 5e3},))
    t1.start()
    t2.start()
    t1.join()
    t2.join()
    params = engine.snapshot().settings.params
    assert (params["kp_n_per_m"], params["kd_ns_per_m"]) == (5e5, 5e3)


def test_resuming_cancels_owed_steps_and_the_stepper_returns(engine: Engine) -> None:
    t0 = engine.snapshot().time_s
    stepper = threading.Thread(target=engine.step, args=(20000,))
    stepper.start()
    _wait(lambda: engine.snapshot().time_s > t0)  # the steps are under way
    engine.set_run(paused=False)
    stepper.join(timeout=COMMAND_TIMEOUT_S / 2)
    assert not stepper.is_alive()  # released, not left waiting for 20000 ticks


def test_telemetry_after_a_reset_holds_only_the_new_episode(engine: Engine) -> None:
    for k in range(5):
        _advance(engine, 0.02 * (k + 1))
        engine.reset()
    _advance(engine, 0.2)
    t = engine.telemetry.rows()[:, 0]
    assert len(t) == 400 and t[0] == DT and bool(np.all(np.diff(t) > 0))


def _tightened(rig: Rig) -> None:
    rig.slip.e_s = 0.003  # as after a slip answered at full strength


def test_a_preset_loaded_after_a_slip_takes_over_without_a_jump(engine: Engine) -> None:
    _advance(engine, 1.5)
    while not engine.snapshot().released:
        assert _advance(engine, 0.1) < 6.0, "the grasp never formed"
    engine.inject(_tightened)
    _advance(engine, 0.3)
    before = np.array(engine.snapshot().drive_target)
    assert engine.snapshot().slip_integral_m == 0.003
    for name in ("seed001-baseline", "seed000"):
        assert engine.apply_preset(name) == "handed over"
        snap = engine.snapshot()
        # e_s starts afresh under the new settings; the new law keeps the tightened targets.
        assert snap.slip_integral_m == 0.0 and snap.settings.preset == name
        assert np.abs(np.array(snap.drive_target) - before)[[0, 1, 2]].max() < 2e-4
    assert engine.snapshot().outcome == "held"


def test_a_command_that_changes_nothing_is_not_logged(engine: Engine) -> None:
    """The session log grows with what changed, not with how often a client sends a value
    back (a 30-minute soak with a gain rewritten 5 times a second grew it by 0.17 MB/min)."""
    kd = engine.snapshot().settings.params["kd_ns_per_m"]
    n = len(engine.lab.log)
    engine.set_params({"kd_ns_per_m": kd})
    engine.set_slip_params({})
    assert len(engine.lab.log) == n
    engine.set_params({"kd_ns_per_m": float(kd) + 1.0})  # type: ignore[arg-type]
    assert len(engine.lab.log) == n + 1 and engine.lab.log[-1][1].kind == "set_params"


def test_concurrent_partial_grips_both_land_and_replay(engine: Engine) -> None:
    """Two partial grip changes at once: each is merged with the references running when
    the engine applies it, so neither overwrites the other with a stale copy."""
    before = engine.snapshot().settings.force_ref_n
    t1 = threading.Thread(target=engine.set_grip, kwargs={"thumb_n": 2.5})
    t2 = threading.Thread(target=engine.set_grip, kwargs={"middle_n": 1.75})
    t1.start()
    t2.start()
    t1.join()
    t2.join()
    refs = engine.snapshot().settings.force_ref_n
    assert (refs[0], refs[1], refs[2]) == (2.5, before[1], 1.75)
    logged = [cmd for _, cmd in engine.session().commands if cmd.kind == "set_grip"]
    asked = {k for cmd in logged for k, v in cmd.to_dict().items() if v not in (None, False)}
    assert asked == {"kind", "thumb_n", "middle_n"}  # logged as asked, to be merged on replay
    assert [from_dict(cmd.to_dict()) for cmd in logged] == logged


def test_a_bad_grip_names_its_field_and_changes_nothing(engine: Engine) -> None:
    before = engine.snapshot().settings.force_ref_n
    with pytest.raises(ParamError, match=r"index_n: -1 is out of range; allowed \[0, 20\] N"):
        engine.set_grip(index_n=-1.0)
    assert engine.snapshot().settings.force_ref_n == before
