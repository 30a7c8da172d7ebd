"""The viewer's scene across a scene change: the hand's nodes are kept, the object's made
anew, and nothing of the old object is left in the scene."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from grasplab.app.live.engine import Engine
from grasplab.app.viewer.scene import Viewer
from tests.conftest import free_port


@pytest.fixture
def viewer() -> Iterator[Viewer]:
    e = Engine()
    e.start()
    e.set_run(paused=True)
    v = Viewer(e, port=free_port())
    yield v
    v.stop()
    e.stop()


def test_a_scene_change_keeps_the_hands_nodes_and_replaces_the_objects(viewer: Viewer) -> None:
    before = dict(viewer._nodes)
    pads = list(viewer._scene.pads)
    old_object = viewer._scene.object_mesh
    viewer.engine.set_scene("egg", "tri")
    viewer._publish_poses(viewer.engine.snapshot())
    after = viewer._nodes
    hand = [p for p in before if p.startswith("/world/") and "/object/" not in p]
    kept = [p for p in hand if p in after and after[p][1] is before[p][1]]
    assert len(kept) >= 0.8 * len(hand), "the hand's meshes were sent again"
    assert viewer._scene.pads == pads  # the same pad handles, recoloured live
    assert viewer._scene.object_mesh is not None and viewer._scene.object_mesh is not old_object
    gone = [p for p in before if p not in after]
    scene_nodes = viewer.server.scene._handle_from_node_name  # viser's own registry
    assert not [p for p in gone if p in scene_nodes], "nodes of the old scene left behind"
