"""The A/B ghost: a finished comparison's two trials replayed together over the scene as
translucent hands and objects (A blue, B orange), the live hand hidden meanwhile."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser

from grasplab.app.batch.compare import ComparisonJob, ComparisonJobs
from grasplab.app.batch.poses import PoseTrack
from grasplab.app.viewer.contacts import ContactView
from grasplab.app.viewer.meshes import geom_mesh

SIDES = ("a", "b")
# A blue, B orange; grey for a body at the same pose in both throughout (the forearm and
# palm, the probe): two tints over one another blend to a skin tone that reads as the live hand.
TINTS = {"a": (40, 110, 235), "b": (245, 130, 20), "both": (150, 150, 160)}
# A body whose poses differ by less than this over the whole trial is shared (the palm
# gives by micrometres under other forces; 0.2 mm and 0.2 degree the view cannot show).
SAME_M, SAME_QUAT = 2e-4, 2e-3
TINT = 0.85  # of the tint in a ghost geom's colour: the model's colours still tell parts apart
OPACITY = 0.5
SENT_EPS_M = 2e-5  # a body that moved less than this is not sent again (as the live scene)
SENT_EPS_QUAT = 1e-4


@dataclass(frozen=True)
class Shown:
    """The comparison the ghost shows: its id, labels, result and both pose tracks."""

    job_id: int
    labels: tuple[str, str]
    result: dict[str, Any]
    tracks: tuple[PoseTrack, PoseTrack]

    @property
    def duration_s(self) -> float:
        return min(t.duration_s for t in self.tracks)


def ghost_color(rgba: tuple[float, ...], side: str) -> tuple[int, int, int]:
    tint = TINTS[side]
    r, g, b = (
        round((1.0 - TINT) * 255 * c + TINT * t) for c, t in zip(rgba[:3], tint, strict=True)
    )
    return r, g, b


def shared_bodies(a: PoseTrack, b: PoseTrack) -> np.ndarray:
    """Per body, whether A and B hold it at the same pose over the whole trial."""
    n = min(len(a.time_s), len(b.time_s))
    dp = np.abs(a.pos_m[:n] - b.pos_m[:n]).max(axis=(0, 2))
    dq = np.abs(a.quat[:n] - b.quat[:n]).max(axis=(0, 2))
    return np.asarray((dp < SAME_M) & (dq < SAME_QUAT))


class GhostView:
    """What the ghost shows, shared by every browser (the scene is): the panels' Compare
    sections set it (show, hide, seek, play), the viewer's publisher thread draws it
    (publish), so scene nodes are written from one thread only.

    Args:
        server: the viewer's viser server (its scene, its atomic()).
        comparisons: the lab's comparisons (None: nothing to show).
        live_frames: the live scene's body frames, hidden while a comparison is shown (three
            overlapping hands read as none: the ghosts replay the same scene from its start).
        contact_view: the live contacts' drawing, switched off meanwhile for the same reason
            and back on after.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        comparisons: ComparisonJobs | None,
        live_frames: Callable[[], Iterable[viser.FrameHandle]],
        contact_view: ContactView,
    ) -> None:
        self.server = server
        self.scene = server.scene
        self.comparisons = comparisons
        self._live_frames = live_frames
        self._contact_view = contact_view
        self._lock = threading.Lock()
        self.shown: Shown | None = None
        self.version = 0  # bumps when what is shown changes: the panels redraw its charts
        self.t_s = 0.0
        self.playing = False
        self.speed = 1.0
        self._last = time.perf_counter()
        self._contacts_were_shown = False
        # The publisher thread's own: what the nodes show now.
        self._built: Shown | None = None
        self.frames: dict[str, list[viser.FrameHandle]] = {}
        self.meshes: list[viser.MeshHandle] = []
        self._sent: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.builds = 0  # node sets made: one per comparison shown
        self.frame_shown = -1

    # --- what the panels set (any thread) --------------------------------------------------

    def finished(self) -> list[ComparisonJob]:
        """The comparisons that can be shown: done, with both trials' poses."""
        if self.comparisons is None:
            return []
        return [j for j in self.comparisons.list() if j.poses is not None and j.result]

    def show(self, job_id: int) -> None:
        """Show comparison job_id from its start, paused.

        Raises:
            KeyError: no such comparison, or it has no poses (not done, or diverged).
        """
        job = next((j for j in self.finished() if j.id == job_id), None)
        if job is None or job.poses is None or job.result is None:
            raise KeyError(f"comparison {job_id}: not finished with poses")
        assert job.comparison is not None
        self.show_result(job_id, job.comparison.labels, job.result, job.poses)

    def show_result(
        self,
        job_id: int,
        labels: tuple[str, str],
        result: dict[str, Any],
        tracks: tuple[PoseTrack, PoseTrack],
    ) -> None:
        with self._lock:
            if self.shown is None:
                self._contacts_were_shown = self._contact_view.shown
                if self._contacts_were_shown:
                    self._contact_view.set(shown=False)
            self.shown = Shown(job_id, labels, result, tracks)
            self.t_s, self.playing = 0.0, False
            self.version += 1

    def hide(self) -> None:
        with self._lock:
            if self.shown is None:
                return
            self.shown, self.playing = None, False
            if self._contacts_were_shown:
                self._contact_view.set(shown=True)
            self.version += 1

    def seek(self, t_s: float) -> None:
        """Go to t_s of the trials (paused: a user who scrubs looks at one moment)."""
        with self._lock:
            end = self.shown.duration_s if self.shown is not None else 0.0
            self.t_s, self.playing = min(max(0.0, float(t_s)), end), False

    def play(self, playing: bool) -> None:
        with self._lock:
            if self.shown is None:
                return
            if playing and self.t_s >= self.shown.duration_s:
                self.t_s = 0.0  # from the start again
            self.playing = playing
            self._last = time.perf_counter()

    def set_speed(self, speed: float) -> None:
        with self._lock:
            self.speed = float(speed)

    # --- the publisher thread ----------------------------------------------------------------

    def publish(self) -> None:
        """Advance the playback and draw it (the viewer's publisher thread, each frame)."""
        now = time.perf_counter()
        with self._lock:
            shown = self.shown
            if shown is not None and self.playing:
                self.t_s += (now - self._last) * self.speed
                if self.t_s >= shown.duration_s:
                    self.t_s, self.playing = shown.duration_s, False
            self._last = now
            t_s = self.t_s
        if shown is None and self._built is None:
            return
        with self.server.atomic():
            if shown is not self._built:
                self._remove()
                if shown is not None:
                    self._build(shown)
                self._built = shown
                self._show_live(shown is None)
            elif shown is not None:
                self._show_live(False)  # a scene change made new live frames
            if shown is not None:
                self._pose(shown, t_s)

    def _build(self, shown: Shown) -> None:
        shared = shared_bodies(*shown.tracks)
        for side, track in zip(SIDES, shown.tracks, strict=True):
            frames = []
            for i, body in enumerate(track.bodies):
                frames.append(
                    self.scene.add_frame(
                        f"/ghost/{side}/{body}",
                        show_axes=False,
                        position=track.pos_m[0, i],
                        wxyz=track.quat[0, i],
                    )
                )
            for g in track.geoms:
                mesh = geom_mesh(g.type, g.size)
                if mesh is None or (side == "b" and shared[g.body]):
                    continue  # a shared body drawn once, with A's
                tint = "both" if shared[g.body] else side
                self.meshes.append(
                    self.scene.add_mesh_simple(
                        f"/ghost/{side}/{track.bodies[g.body]}/{g.name}",
                        vertices=mesh.vertices.astype(np.float32),
                        faces=mesh.faces.astype(np.uint32),
                        color=ghost_color(g.rgba, tint),
                        opacity=OPACITY,
                        position=np.array(g.pos_m),
                        wxyz=np.array(g.quat),
                        cast_shadow=False,
                    )
                )
            self.frames[side] = frames
            self._sent[side] = (track.pos_m[0].copy(), track.quat[0].copy())
        self.frame_shown = 0
        self.builds += 1

    def _remove(self) -> None:
        for mesh in self.meshes:
            mesh.remove()
        for frames in self.frames.values():
            for frame in frames:
                frame.remove()
        self.meshes, self.frames, self._sent = [], {}, {}
        self.frame_shown = -1

    def _pose(self, shown: Shown, t_s: float) -> None:
        """Each ghost body at its pose at t_s: only those that moved since last sent."""
        for side, track in zip(SIDES, shown.tracks, strict=True):
            k = track.frame_at(t_s)
            pos, quat = track.pos_m[k], track.quat[k]
            sent_pos, sent_quat = self._sent[side]
            moved = (np.abs(pos - sent_pos).max(axis=1) > SENT_EPS_M) | (
                np.abs(quat - sent_quat).max(axis=1) > SENT_EPS_QUAT
            )
            for i in np.flatnonzero(moved):
                frame = self.frames[side][i]
                frame.position, frame.wxyz = pos[i], quat[i]
                sent_pos[i], sent_quat[i] = pos[i], quat[i]
            if side == "a":
                self.frame_shown = k

    def _show_live(self, visible: bool) -> None:
        for frame in self._live_frames():
            if frame.visible != visible:
                frame.visible = visible
