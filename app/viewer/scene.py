"""The viser viewer: the 3D scene built once from the model, poses streamed from snapshots.

One publisher thread reads the engine's snapshots (never MjData) and writes viser handles
inside server.atomic(): poses at about 40 Hz, plots at 10 Hz, GUI values at 5 Hz.
"""

from __future__ import annotations

import logging
import threading
import time
from concurrent.futures import Executor
from dataclasses import dataclass

import numpy as np
import viser

from grasplab.app.batch.compare import ComparisonJobs
from grasplab.app.batch.learning_jobs import LearningJobs
from grasplab.app.live.engine import Engine, Snapshot
from grasplab.app.viewer.charts import PlotSet, load_tab_icons
from grasplab.app.viewer.contacts import ContactOverlay, ContactView
from grasplab.app.viewer.ghost import GhostView
from grasplab.app.viewer.meshes import geom_mesh as _mesh
from grasplab.app.viewer.panels import Panel
from grasplab.app.viewer.scrub import Scrub
from grasplab.app.viewer.tactile import TactileOverlay, TactileView

log = logging.getLogger("grasplab.viewer")

POSE_HZ = 40.0
PLOT_HZ = 10.0
GUI_HZ = 5.0
POSE_EPS_M = 2e-5  # smaller moves than this are not sent to the viewers
POSE_EPS_QUAT = 1e-4
OBJECT_OPACITY_WITH_CONTACTS = 0.5
OBJECT_OPACITY_WITH_TACTILE = 0.3
COLOR_NO_CONTACT = (200, 170, 150)
COLOR_CONTACT = (60, 180, 75)
COLOR_SLIPPING = (230, 60, 40)
COLOR_FAILED = (200, 30, 30)
TIP_NAMES = ("thumb", "index", "middle")


@dataclass
class _SceneHandles:
    bodies: dict[int, viser.FrameHandle]
    pads: list[viser.MeshHandle]
    object_mesh: viser.MeshHandle | None
    object_meshes: list[viser.MeshHandle]  # the object's and its wall plates'
    object_label: viser.LabelHandle
    contacts: ContactOverlay
    scene_version: int


class Viewer:
    """The viser server of the live lab.

    Args:
        engine: the live engine (read through its snapshots, driven through its commands).
        host, port: where viser listens (loopback by default).
        token: if set, GUI controls stay disabled until a client enters it.
    """

    def __init__(
        self,
        engine: Engine,
        host: str = "127.0.0.1",
        port: int = 8080,
        token: str | None = None,
        learning: LearningJobs | None = None,
        export: Executor | None = None,
        comparisons: ComparisonJobs | None = None,
    ) -> None:
        self.engine = engine
        self.learning = learning
        self.export = export  # where the Record folder's MCAP download is made
        self.token = token
        self.server = viser.ViserServer(host=host, port=port, label="grasplab", verbose=False)
        self.port = self.server.get_port()
        self.server.initial_camera.position = (0.28, -0.28, 0.45)
        self.server.initial_camera.look_at = (0.03, 0.05, 0.31)
        self._panels: dict[int, Panel] = {}
        self._panels_lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.frames_published = 0
        self.plots = PlotSet(engine)
        load_tab_icons()
        self._frames: dict[str, viser.FrameHandle] = {}
        self._nodes: dict[str, tuple[object, viser.MeshHandle]] = {}
        self._overlay: tuple[viser.LabelHandle, ContactOverlay] | None = None
        self.contact_view = ContactView()  # the panels' contact controls set it
        self.scrub = Scrub()  # the panels' history slider sets it
        self.tactile_view = TactileView()  # and their tactile controls this
        self._tactile: TactileOverlay | None = None
        snap = engine.snapshot()
        self._scene = self._build_scene(snap)
        self._sent_pos = snap.body_pos.copy()
        self._sent_quat = snap.body_quat.copy()
        # A finished A/B comparison replayed as two ghosts (app.viewer.ghost).
        live = lambda: self._scene.bodies.values()  # noqa: E731
        self.ghost = GhostView(self.server, comparisons, live, self.contact_view)
        self.server.on_client_connect(self._on_connect)
        self.server.on_client_disconnect(self._on_disconnect)

    # --- scene -----------------------------------------------------------------------------

    def _build_scene(self, snap: Snapshot) -> _SceneHandles:
        """Scene nodes for every visible body, made when a scene (object) version first needs
        them: a node whose body, geometry, colour and placement are unchanged is kept, so a
        scene change sends only the new object's nodes (a full rebuild held the GIL for a
        quarter of a second, long enough for the engine to drop ticks)."""
        model = snap.model
        scene = self.server.scene
        if not self._nodes:
            scene.reset()
            scene.set_up_direction("+z")
            scene.add_grid("/floor", width=0.6, height=0.6, cell_size=0.02, section_size=0.1)
        old_frames, old_nodes = self._frames, self._nodes
        self._frames, self._nodes = {}, {}
        bodies: dict[int, viser.FrameHandle] = {}
        pads: list[viser.MeshHandle] = []
        object_mesh = None
        object_meshes: list[viser.MeshHandle] = []
        obj_id = snap.object_body_id
        for g in range(model.ngeom):
            b = int(model.geom_bodyid[g])
            if b == 0 or model.geom_group[g] >= 3:
                continue  # the floor plane, and the slider and cable internals
            geom_type, size = int(model.geom_type[g]), tuple(float(x) for x in model.geom_size[g])
            if _mesh(geom_type, size) is None:
                continue
            body = f"/world/{model.body(b).name}"
            if b not in bodies:
                frame = old_frames.pop(body, None) or scene.add_frame(body, show_axes=False)
                frame.position, frame.wxyz = snap.body_pos[b], snap.body_quat[b]
                bodies[b] = self._frames[body] = frame
            path = f"{body}/{model.geom(g).name or f'geom{g}'}"
            rgba = model.geom_rgba[g]
            color = (int(255 * rgba[0]), int(255 * rgba[1]), int(255 * rgba[2]))
            key = (geom_type, size, tuple(model.geom_pos[g]), tuple(model.geom_quat[g]))
            kept = old_nodes.pop(path, None)
            if kept is not None and kept[0] == key:
                handle = kept[1]
                if handle.color != color:
                    handle.color = color
            else:
                if kept is not None:
                    kept[1].remove()
                mesh = _mesh(geom_type, size)
                assert mesh is not None
                handle = scene.add_mesh_simple(
                    path,
                    vertices=mesh.vertices.astype(np.float32),
                    faces=mesh.faces.astype(np.uint32),
                    color=color,
                    position=model.geom_pos[g],
                    wxyz=model.geom_quat[g],
                )
            self._nodes[path] = (key, handle)
            if path.endswith("_pad") and path.split("/")[-1][:-4] in TIP_NAMES:
                pads.append(handle)
            if b == obj_id:
                object_mesh = handle
            if model.body_rootid[b] == model.body_rootid[obj_id]:
                object_meshes.append(handle)
        for _, handle in old_nodes.values():  # what the new scene does not have
            handle.remove()
        for frame in old_frames.values():
            frame.remove()
        pads.sort(key=lambda h: TIP_NAMES.index(h.name.split("/")[-1][:-4]))
        if self._overlay is None:
            status = scene.add_label(
                f"/world/{model.body(obj_id).name}/status", "", position=(0.0, 0.0, 0.06)
            )
            self._overlay = (status, ContactOverlay(scene))
            self._tactile = TactileOverlay(scene, model)  # on the pads' frames: every scene's
        label, contacts = self._overlay
        label.visible = False
        version = snap.settings.scene_version
        return _SceneHandles(bodies, pads, object_mesh, object_meshes, label, contacts, version)

    def _publish_poses(self, snap: Snapshot) -> None:
        sc = self._scene
        if snap.settings.scene_version != sc.scene_version:
            self._scene = sc = self._build_scene(snap)
            self._sent_pos = snap.body_pos.copy()
            self._sent_quat = snap.body_quat.copy()
        # Only the bodies that moved: a held grasp keeps most of the hand still, and each
        # handle update costs tens of microseconds of Python under the GIL.
        moved = (np.abs(snap.body_pos - self._sent_pos).max(axis=1) > POSE_EPS_M) | (
            np.abs(snap.body_quat - self._sent_quat).max(axis=1) > POSE_EPS_QUAT
        )
        with self.server.atomic():
            for b, frame in sc.bodies.items():
                if moved[b]:
                    frame.position = snap.body_pos[b]
                    frame.wxyz = snap.body_quat[b]
                    self._sent_pos[b] = snap.body_pos[b]
                    self._sent_quat[b] = snap.body_quat[b]
            for k, pad in enumerate(sc.pads):
                if snap.tip_slipping[k] and snap.tip_contact[k]:
                    color = COLOR_SLIPPING
                elif snap.tip_contact[k]:
                    color = COLOR_CONTACT
                else:
                    color = COLOR_NO_CONTACT
                if pad.color != color:
                    pad.color = color
            sc.contacts.publish(snap.contacts, self.contact_view)
            if self._tactile is not None:
                self._tactile.publish(snap.taxels_n, self.tactile_view)
            # See-through while the contacts are drawn: they lie between the pads and it; the
            # taxels' patches face it, and read through it only when it is fainter still.
            opacity = OBJECT_OPACITY_WITH_CONTACTS if self.contact_view.shown else None
            opacity = OBJECT_OPACITY_WITH_TACTILE if self.tactile_view.shown else opacity
            for mesh in sc.object_meshes:
                if mesh.opacity != opacity:
                    mesh.opacity = opacity
            failed = snap.outcome in ("dropped", "crushed")
            if sc.object_mesh is not None and failed != sc.object_label.visible:
                sc.object_label.text = snap.outcome.upper()
                sc.object_label.visible = failed
                sc.object_mesh.color = COLOR_FAILED if failed else (230, 140, 50)
        self.frames_published += 1

    # --- clients ---------------------------------------------------------------------------

    def _on_connect(self, client: viser.ClientHandle) -> None:
        panel = Panel(
            client,
            self.engine,
            token=self.token,
            learning=self.learning,
            export=self.export,
            contact_view=self.contact_view,
            scrub=self.scrub,
            tactile_view=self.tactile_view,
            ghost=self.ghost,
        )
        with self._panels_lock:
            # The tab may have closed while its panel was being built (connect and
            # disconnect callbacks run as separate tasks): keep panels of live clients only.
            if client.client_id in self.server.get_clients():
                self._panels[client.client_id] = panel

    def _on_disconnect(self, client: viser.ClientHandle) -> None:
        with self._panels_lock:
            self._panels.pop(client.client_id, None)

    def panels(self) -> list[Panel]:
        with self._panels_lock:
            return list(self._panels.values())

    # --- the publisher thread --------------------------------------------------------------

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="grasplab-viewer", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        self.server.stop()

    def _run(self) -> None:
        period = 1.0 / POSE_HZ
        next_plot = next_gui = 0.0
        next_frame = time.perf_counter()
        while not self._stop.is_set():
            now = time.perf_counter()
            try:
                snap = self.engine.snapshot()
                if not self._panels:  # nobody watching
                    time.sleep(period)
                    continue
                drawn, until_s = self.scrub.view(self.engine, snap)  # a kept frame, scrubbed
                self._publish_poses(drawn)
                self.ghost.publish()
                if now >= next_plot:
                    next_plot = now + 1.0 / PLOT_HZ
                    # drawn: the charts' taxel image shows the scrubbed frame's too
                    self.plots.update([p.plots for p in self.panels()], drawn, until_s)
                if now >= next_gui:
                    next_gui = now + 1.0 / GUI_HZ
                    for panel in self.panels():
                        panel.sync(snap)
            except Exception:  # a viewer hiccup must not end the publisher
                log.exception("viewer update failed")
            next_frame += period
            delay = next_frame - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:
                next_frame = time.perf_counter()
