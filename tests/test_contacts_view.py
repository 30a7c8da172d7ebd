"""The contacts where a user sees them: the live engine's snapshot and contact ring, the 3D
view's arrows (their toggle and scale), and /api/state."""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np
import pytest

from grasplab.app.live.engine import Engine
from grasplab.app.live.telemetry import CONTACT_COLUMNS
from grasplab.app.viewer.contacts import cone_use_colors
from grasplab.app.viewer.scene import Viewer
from grasplab.client import Lab
from tests.conftest import free_port, wait_for

CONTACT_FIELDS = {
    "hand_body",
    "object_body",
    "fingertip",
    "pos_m",
    "normal",
    "normal_n",
    "tangential_n",
    "tangential_mag_n",
    "mu",
    "cone_use",
    "sliding_mps",
    "sliding",
}


@pytest.fixture(scope="module")
def held_viewer() -> Iterator[Viewer]:
    """A live engine holding the cup, paused after its release, and a viewer of it."""
    e = Engine()
    e.start()
    deadline = time.monotonic() + 60.0
    while not (e.snapshot().released and e.snapshot().time_s > 1.5):
        assert time.monotonic() < deadline, "the engine never released the cup"
        time.sleep(0.05)
    e.set_run(paused=True)
    v = Viewer(e, port=free_port())
    yield v
    v.stop()
    e.stop()


def test_the_view_draws_every_contacts_forces_to_scale_in_its_cone_colour(
    held_viewer: Viewer,
) -> None:
    v = held_viewer
    snap = v.engine.snapshot()
    c = snap.contacts
    assert len(c) == 3
    v._publish_poses(snap)
    overlay = v._scene.contacts
    assert overlay.normal.visible and overlay.tangential.visible
    normal = np.asarray(overlay.normal.points)
    assert normal.shape == (3, 2, 3)
    assert np.allclose(normal[:, 0], c.pos_m, atol=1e-6)  # each arrow starts at its point
    # ... and points away from the object (the force the pad receives)
    assert (np.sum((normal[:, 1] - normal[:, 0]) * c.normal, axis=1) < 0.0).all()
    scale = v.contact_view.force_scale_mm_per_n * 1e-3
    lengths = np.linalg.norm(normal[:, 1] - normal[:, 0], axis=1)
    assert np.allclose(lengths, scale * c.normal_n, rtol=1e-5)
    tangential = np.asarray(overlay.tangential.points)
    t_len = np.linalg.norm(tangential[:, 1] - tangential[:, 0], axis=1)
    assert np.allclose(t_len, scale * np.linalg.norm(c.tangential_n, axis=1), rtol=1e-4)
    assert np.array_equal(np.asarray(overlay.normal.colors), cone_use_colors(c.cone_use))

    sent = overlay.updates
    v._publish_poses(snap)  # paused: nothing changed, nothing sent
    assert overlay.updates == sent

    v.contact_view.set(force_scale_mm_per_n=2 * v.contact_view.force_scale_mm_per_n)
    v._publish_poses(snap)
    doubled = np.asarray(overlay.normal.points)
    assert np.allclose(np.linalg.norm(doubled[:, 1] - doubled[:, 0], axis=1), 2 * lengths)
    v.contact_view.set(shown=False)
    v._publish_poses(snap)
    assert not overlay.normal.visible and not overlay.tangential.visible
    v.contact_view.set(shown=True, force_scale_mm_per_n=scale * 1e3)
    v._publish_poses(snap)
    assert overlay.normal.visible


def test_cone_use_colours_run_from_green_through_yellow_to_red() -> None:
    green, yellow, red = [40, 180, 60], [235, 200, 40], [220, 30, 30]
    colors = cone_use_colors(np.array([0.0, 0.5, 1.0, 3.0, -1.0]))
    assert colors.tolist() == [green, yellow, red, red, green]


def test_the_contact_ring_holds_each_tips_cone_use_beside_the_slip_signal(
    held_viewer: Viewer,
) -> None:
    e = held_viewer.engine
    rows = e.contact_telemetry.rows()
    assert e.contact_telemetry.columns == CONTACT_COLUMNS
    assert len(rows) > 50 and np.all(np.diff(rows[:, 0]) > 0)  # one row per instant
    snap = e.snapshot()
    last = rows[-1]
    assert last[0] == snap.time_s
    assert tuple(last[1:4]) == snap.tip_cone_use
    assert tuple(last[4:7]) == tuple(float(s) for s in snap.slip_signal)
    held = rows[rows[:, 0] > 1.2]
    assert ((held[:, 1:4] > 0.0) & (held[:, 1:4] <= 1.0 + 1e-6)).all()


def test_api_state_lists_the_contacts(lab: Lab) -> None:
    s = wait_for(lab, lambda s: s["grasp"]["released"] and len(s["contacts"]) == 3, 60.0)
    for c in s["contacts"]:
        assert set(c) == CONTACT_FIELDS
        assert c["fingertip"] in ("thumb", "index", "middle")
        assert c["normal_n"] > 0.0 and 0.0 <= c["cone_use"] <= 1.0 + 1e-6
        assert c["cone_use"] == pytest.approx(
            c["tangential_mag_n"] / (c["mu"] * c["normal_n"]), rel=1e-9
        )
        assert np.linalg.norm(c["normal"]) == pytest.approx(1.0)
        assert len(c["pos_m"]) == 3 and len(c["tangential_n"]) == 3
    for tip in s["fingertips"]:
        mine = [c["cone_use"] for c in s["contacts"] if c["fingertip"] == tip["name"]]
        assert tip["cone_use"] == max(mine)
