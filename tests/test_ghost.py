"""The A/B comparison's ghost: both trials' body poses from the same seeded start, and their
replay in the 3D view (a real viser server over a live engine's scene) as two translucent
hands and objects, made once per comparison shown and moved by pose alone."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from grasplab.app.batch.compare import comparison, run_pair, summary
from grasplab.app.batch.poses import PoseTrack
from grasplab.app.live.engine import Engine
from grasplab.app.viewer.abcharts import AB_CHARTS, chart_data, metrics_table
from grasplab.app.viewer.ghost import OPACITY, GhostView
from grasplab.app.viewer.scene import Viewer
from tests.conftest import free_port
from tests.test_compare import PUSHED

# seed000 against the lab's parallel gains with slip prevention off: B lets the cup go.
B_CONFIG = {"preset": "lab-parallel", "controller": "parallel", "slip": False}


@pytest.fixture(scope="module")
def pair() -> tuple[dict, tuple[PoseTrack, PoseTrack]]:
    c = comparison(PUSHED, B_CONFIG)
    results, tracks = run_pair(c)
    return summary(c, results), tracks


def test_both_trials_poses_start_alike_and_part_after_the_push(
    pair: tuple[dict, tuple[PoseTrack, PoseTrack]],
) -> None:
    result, (a, b) = pair
    assert a.bodies == b.bodies and a.bodies[a.object_body] == "object"
    assert {"palm", "thumb_cap", "index_cap", "probe"} <= set(a.bodies)
    n = len(a.time_s)
    assert n == 151 and a.pos_m.shape == (n, len(a.bodies), 3) and a.quat.shape[2] == 4
    assert a.time_s[0] == 0.0 and a.time_s[1] == pytest.approx(0.02)  # 50 Hz from the start
    assert a.hz == 50.0
    np.testing.assert_array_equal(a.pos_m[0], b.pos_m[0])  # the same seeded start
    np.testing.assert_array_equal(a.quat[0], b.quat[0])
    np.testing.assert_allclose(np.linalg.norm(a.quat, axis=2), 1.0, atol=1e-9)
    push_s = result["a"]["events"][0]["onset_s"]
    assert push_s == result["b"]["events"][0]["onset_s"]  # the same push
    o = a.object_body
    apart_mm = 1e3 * np.linalg.norm(a.pos_m[:, o] - b.pos_m[:, o], axis=1)
    before, after = apart_mm[a.time_s < push_s], apart_mm[a.time_s > push_s + 0.5]
    assert before.max() < 1.0  # the laws differ; held, the cups stay within a millimetre
    assert after.min() > 20.0  # after the push B's cup is gone from A's
    assert (result["a"]["metrics"]["outcome"], result["b"]["metrics"]["outcome"]) == (
        "held",
        "dropped",
    )


def test_the_charts_and_table_show_a_b_and_their_difference(
    pair: tuple[dict, tuple[PoseTrack, PoseTrack]],
) -> None:
    result, _ = pair
    t, va, vb, diff = chart_data(AB_CHARTS[0], result)
    assert len(t) == len(va) == 300 and t[0] < 0.01  # 3 s at 100 Hz
    # B - A as the comparison's result has it (app.batch.compare.difference), in mm.
    np.testing.assert_allclose(
        diff, 1e3 * np.array(result["difference"]["object_slip_m"]), atol=1e-4
    )
    assert vb[-1] - va[-1] > 100.0  # B's cup slid away (mm)
    table = metrics_table(result)
    assert "| outcome | held | dropped | |" in table
    ea, eb = result["a"]["events"][0], result["b"]["events"][0]
    latency = (
        f"| detection latency (ms) | {ea['latency_s'] * 1e3:.1f} | {eb['latency_s'] * 1e3:.1f}"
    )
    assert latency in table
    assert "| time to recover (ms) |" in table and "| peak force (N) |" in table


@pytest.fixture(scope="module")
def viewer() -> Iterator[Viewer]:
    """A viewer of a live engine's scene (the engine not stepping: the ghost needs none)."""
    v = Viewer(Engine(), port=free_port())
    yield v
    v.stop()


def test_showing_a_comparison_builds_its_ghosts_once_and_replays_them_by_pose(
    viewer: Viewer, pair: tuple[dict, tuple[PoseTrack, PoseTrack]]
) -> None:
    result, (a, b) = pair
    ghost: GhostView = viewer.ghost
    live = list(viewer._scene.bodies.values())
    assert viewer.contact_view.shown and all(f.visible for f in live)
    ghost.show_result(7, ("seed000, slip on", "lab-parallel, slip off"), result, (a, b))
    ghost.publish()
    assert ghost.builds == 1
    assert [len(ghost.frames[s]) for s in ("a", "b")] == [len(a.bodies)] * 2
    assert all(m.opacity == OPACITY for m in ghost.meshes)
    blue, orange = (
        next(m for m in ghost.meshes if m.name.startswith(f"/ghost/{s}/index_cap")) for s in "ab"
    )
    assert blue.color[2] > blue.color[0] + 100 and orange.color[0] > orange.color[2] + 100
    # What both trials hold still alike (the forearm, the palm) is drawn once, in grey.
    assert any(m.name.startswith("/ghost/a/palm/") for m in ghost.meshes)
    assert not any(m.name.startswith("/ghost/b/palm/") for m in ghost.meshes)
    assert not any(m.name.startswith("/ghost/b/forearm/") for m in ghost.meshes)
    assert any(m.name.startswith("/ghost/b/object/") for m in ghost.meshes)
    # The live hand and its contact arrows are hidden while the ghosts replay.
    assert not any(f.visible for f in live) and not viewer.contact_view.shown
    o = a.object_body
    ghost.seek(2.9)  # after B's drop
    for _ in range(3):
        ghost.publish()
    assert ghost.builds == 1  # frames moved, no node made again
    k = a.frame_at(2.9)
    np.testing.assert_allclose(ghost.frames["a"][o].position, a.pos_m[k, o])
    np.testing.assert_allclose(ghost.frames["b"][o].position, b.pos_m[k, o])
    np.testing.assert_allclose(ghost.frames["b"][o].wxyz, b.quat[k, o])
    ghost.seek(1e9)
    assert ghost.t_s == a.duration_s  # the slider's end: the trials' end
    ghost.play(True)  # from the end: from the start again
    ghost.publish()
    assert ghost.playing and ghost.t_s < 0.5
    ghost.hide()
    ghost.publish()
    assert ghost.frames == {} and ghost.meshes == []
    assert all(f.visible for f in live) and viewer.contact_view.shown
