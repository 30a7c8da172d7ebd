"""The tactile pads: each sensed pad's 12 taxels read the normal force of the contacts in their
patch and nothing elsewhere, leave the trajectory alone, and reach the live snapshot, the
contact ring, the 3D view, the chart panel's image and /api/state."""

from __future__ import annotations

import time
from collections.abc import Iterator

import httpx
import numpy as np
import pytest

from grasplab.app.live.engine import Engine
from grasplab.app.live.lab import LiveLab
from grasplab.app.live.telemetry import CONTACT_COLUMNS
from grasplab.app.viewer.scene import Viewer
from grasplab.app.viewer.scrub import Scrub
from grasplab.app.viewer.tactile import heat_colors, tactile_image
from grasplab.client import Lab
from grasplab.sim.contacts import ContactReader
from grasplab.sim.hand import SENSED
from grasplab.sim.tactile import COLS, N_TAXELS, ROWS, TactileReader
from tests.conftest import Served, free_port, wait_for


def _held(obj: str, grasp: str, seconds: float = 1.5) -> LiveLab:
    lab = LiveLab(obj, grasp, "parallel", True, 0, None)
    for _ in range(int(seconds / lab.rig.world.dt)):
        lab.tick()
    assert lab.rig.world.released
    return lab


@pytest.fixture(scope="module")
def cup() -> LiveLab:
    """The cup held in a tri-digital grasp, let go by the scene."""
    return _held("cup", "tri")


def _nearest_taxel(reader: TactileReader, k: int, local: np.ndarray) -> int:
    pos, _, _ = reader.grids[k].patches()
    return int(np.argmin(np.linalg.norm(pos - local, axis=1)))


def test_a_held_cups_pads_read_their_contact_in_the_taxel_under_it_and_zero_elsewhere(
    cup: LiveLab,
) -> None:
    w = cup.rig.world
    contacts = ContactReader(w.model).read(w.data)
    reader = TactileReader(w.model)
    taxels = reader.read(w.data, contacts)
    assert taxels.shape == (3, N_TAXELS)
    for k, f in enumerate(SENSED):
        mine = np.flatnonzero(contacts.tip == k)
        assert len(mine) == 1, f  # one contact per pad on the cup
        i = int(mine[0])
        body = reader.grids[k].body
        rot = w.data.xmat[body].reshape(3, 3)
        local = rot.T @ (contacts.pos_m[i] - w.data.xpos[body])
        lit = np.flatnonzero(taxels[k])
        # The whole load in the one taxel whose patch lies under the contact point...
        assert lit.tolist() == [_nearest_taxel(reader, k, local)], (f, taxels[k])
        assert taxels[k, lit[0]] == pytest.approx(contacts.normal_n[i], rel=1e-12)
        assert taxels[k, lit[0]] > 0.3
        # ... on the pad's midline (the middle column) near its tip (the cup's rim).
        assert lit[0] % COLS == 1 and lit[0] // COLS >= ROWS // 2


def test_a_free_pad_reads_zeros_and_a_grasp_elsewhere_lights_other_taxels() -> None:
    lab = _held("egg", "bi")
    w = lab.rig.world
    contacts = ContactReader(w.model).read(w.data)
    taxels = TactileReader(w.model).read(w.data, contacts)
    thumb, index, middle = taxels
    assert not middle.any()  # a bi-digital grasp: the middle finger's pad is free
    # The egg's pinch: the thumb's contact low on its pad, the index's round its tip.
    assert np.flatnonzero(thumb).tolist() == [1] and np.flatnonzero(index).tolist() == [10]
    assert thumb.sum() == pytest.approx(contacts.normal_n[contacts.tip == 0].sum())


def test_reading_the_taxels_leaves_the_trajectory_bit_for_bit() -> None:
    a = LiveLab("cup", "tri", "parallel", True, 0, None)
    b = LiveLab("cup", "tri", "parallel", True, 0, None)
    contacts, reader = ContactReader(a.rig.world.model), TactileReader(a.rig.world.model)
    for i in range(1200):
        a.tick()
        b.tick()
        if i % 20 == 0:
            reader.read(a.rig.world.data, contacts.read(a.rig.world.data))
    assert np.array_equal(a.rig.world.data.qpos, b.rig.world.data.qpos)
    assert np.array_equal(a.rig.world.data.sensordata, b.rig.world.data.sensordata)


def test_the_heat_scale_runs_from_navy_to_yellow_at_full_scale() -> None:
    colors = heat_colors(np.array([0.0, 1.0, 2.0, 5.0, -1.0]), 2.0)
    navy, yellow = [40, 45, 95], [250, 235, 110]
    assert colors[[0, 4]].tolist() == [navy, navy]
    assert colors[[2, 3]].tolist() == [yellow, yellow]
    assert colors[1].tolist() == [215, 65, 80]  # the scale's middle


def test_the_chart_panels_image_puts_each_tips_row_on_top() -> None:
    taxels = np.zeros((3, N_TAXELS))
    taxels[1, (ROWS - 1) * COLS + 1] = 2.0  # the index's tip, middle column
    img = tactile_image(taxels, 2.0)
    yellow = np.all(img == heat_colors(np.array(2.0), 2.0), axis=2)
    ys, xs = np.nonzero(yellow[: img.shape[0] - 10])  # above the scale's bar
    assert ys.max() < img.shape[0] // 3  # the top row
    assert img.shape[1] / 3 < xs.mean() < 2 * img.shape[1] / 3  # the middle grid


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


def test_the_view_colours_each_pads_patch_by_its_taxels_and_hides_it_when_off(
    held_viewer: Viewer,
) -> None:
    v = held_viewer
    snap = v.engine.snapshot()
    assert (snap.taxels_n > 0).sum(axis=1).tolist() == [1, 1, 1]
    v._publish_poses(snap)
    overlay = v._tactile
    assert overlay is not None
    scale = v.tactile_view.full_scale_n
    for k, patch in enumerate(overlay.patches):
        assert patch.visible
        assert patch.name == f"/world/{SENSED[k]}_cap/tactile"  # moves with its pad
        assert np.array_equal(patch.batched_colors, heat_colors(snap.taxels_n[k], scale))
    sent = overlay.updates
    v._publish_poses(snap)  # paused: nothing changed, nothing sent
    assert overlay.updates == sent
    v.tactile_view.set(shown=False)
    v._publish_poses(snap)
    assert not any(p.visible for p in overlay.patches)
    v.tactile_view.set(shown=True, full_scale_n=2 * scale)
    v._publish_poses(snap)
    colors = heat_colors(snap.taxels_n[0], 2 * scale)
    assert overlay.patches[0].visible and np.array_equal(overlay.patches[0].batched_colors, colors)
    v.tactile_view.set(full_scale_n=scale)


def test_a_scrubbed_view_draws_the_taxels_of_the_frame_it_shows(held_viewer: Viewer) -> None:
    e = held_viewer.engine
    scrub = Scrub()
    scrub.set(0.5)
    drawn, until_s = scrub.view(e, e.snapshot())
    frame = scrub.frame(e, e.snapshot())
    assert frame is not None and until_s == frame.time_s < e.snapshot().time_s
    assert drawn.taxels_n is frame.taxels_n and drawn.contacts is frame.contacts
    assert (drawn.taxels_n > 0).sum(axis=1).tolist() == [1, 1, 1]  # a held cup: one each
    # The frame's taxels are the pads' then: the contact ring's row of that time agrees.
    rows = e.contact_telemetry.rows()
    row = rows[np.isclose(rows[:, 0], frame.time_s)]
    first = CONTACT_COLUMNS.index("taxel_thumb_0_n")
    if len(row):
        assert np.array_equal(drawn.taxels_n.ravel(), row[0, first : first + 3 * N_TAXELS])


def test_the_contact_ring_holds_each_pads_taxels(held_viewer: Viewer) -> None:
    e = held_viewer.engine
    rows = e.contact_telemetry.rows()
    first = CONTACT_COLUMNS.index("taxel_thumb_0_n")
    assert CONTACT_COLUMNS[first + 3 * N_TAXELS - 1] == f"taxel_middle_{N_TAXELS - 1}_n"
    snap = e.snapshot()
    assert rows[-1, 0] == snap.time_s
    assert np.array_equal(rows[-1, first : first + 3 * N_TAXELS], snap.taxels_n.ravel())


def test_api_state_carries_each_fingertips_taxels_in_newtons(lab: Lab) -> None:
    s = wait_for(lab, lambda s: s["grasp"]["released"] and len(s["contacts"]) == 3, 60.0)
    for tip in s["fingertips"]:
        taxels = tip["taxels_n"]
        assert len(taxels) == N_TAXELS and all(isinstance(x, float) for x in taxels)
        mine = [c["normal_n"] for c in s["contacts"] if c["fingertip"] == tip["name"]]
        assert sum(taxels) == pytest.approx(sum(mine), rel=1e-9)
        assert sum(x > 0.0 for x in taxels) == 1 and min(taxels) == 0.0


def test_the_contact_ring_is_served_with_the_taxels_as_json_and_csv(
    server: Served, lab: Lab
) -> None:
    s = wait_for(lab, lambda s: s["grasp"]["released"] and len(s["contacts"]) == 3, 60.0)
    with server.client() as http:
        _check_contact_ring(http, s["time_s"] - 0.2)
    ring = lab.contact_telemetry(since=s["time_s"] - 0.2)  # the client's method
    assert ring.columns == CONTACT_COLUMNS and len(ring) > 0
    assert (ring["taxel_thumb_7_n"] > 0).all()  # the cup's rim on the thumb's pad, row 2


def _check_contact_ring(http: httpx.Client, since_s: float) -> None:
    r = http.get("/api/telemetry/contacts", params={"since": since_s})
    r.raise_for_status()
    body = r.json()
    assert body["columns"] == list(CONTACT_COLUMNS)
    rows = np.array(body["rows"])
    assert len(rows) > 0 and (rows[:, 0] > since_s).all()
    first = CONTACT_COLUMNS.index("taxel_thumb_0_n")
    assert ((rows[:, first:] > 0).sum(axis=1) == 3).all()  # one taxel lit on each pad
    csv = http.get("/api/telemetry/contacts", params={"format": "csv", "since": since_s}).text
    assert csv.splitlines()[0].split(",") == list(CONTACT_COLUMNS)
