"""The contacts in the 3D view: at each hand-object contact the normal and tangential force its
pad receives as arrows to scale, coloured by friction-cone use from stick (green) to the cone
(red), and a marker where it slides. Drawing only observes the snapshot: no engine command."""

from __future__ import annotations

import threading
from dataclasses import dataclass

import numpy as np
import viser

from grasplab.core.params import param, switch
from grasplab.sim.contacts import Contacts


@dataclass(frozen=True)
class ContactViewControls:
    """How the contacts are drawn (a view setting of the viewer, shared by every browser)."""

    shown: bool = switch(
        True, doc="draw each hand-object contact's forces and cone use", label="Contacts"
    )
    force_scale_mm_per_n: float = param(
        30.0,
        lo=1.0,
        hi=100.0,
        unit="mm/N",
        doc="arrow length per newton of contact force",
        label="Force scale",
    )


class ContactView:
    """The contact drawing's current settings: written by any panel, read by the publisher."""

    def __init__(self) -> None:
        d = ContactViewControls()
        self._lock = threading.Lock()
        self.shown = d.shown
        self.force_scale_mm_per_n = d.force_scale_mm_per_n
        self.version = 0

    def set(self, *, shown: bool | None = None, force_scale_mm_per_n: float | None = None) -> None:
        with self._lock:
            if shown is not None:
                self.shown = bool(shown)
            if force_scale_mm_per_n is not None:
                self.force_scale_mm_per_n = float(force_scale_mm_per_n)
            self.version += 1


STICK_RGB = np.array([40.0, 180.0, 60.0])  # cone use 0
HALF_RGB = np.array([235.0, 200.0, 40.0])  # cone use 0.5
CONE_RGB = np.array([220.0, 30.0, 30.0])  # cone use 1: on the friction cone
SLIDING_RGB = (200, 0, 200)
SLIDING_MARKER_M = 0.006
SENT_EPS_M = 1e-4  # arrows that moved less than this are not sent again


def cone_use_colors(cone_use: np.ndarray) -> np.ndarray:
    """RGB (uint8, n x 3) for cone uses: green at 0, yellow at 0.5, red from 1 on, in steps of
    0.05 (a colour changes, and is sent, when the use moves a step)."""
    u = (np.clip(cone_use, 0.0, 1.0) * 20.0).round()[:, None] / 20.0
    low = STICK_RGB + (HALF_RGB - STICK_RGB) * (2.0 * u)
    high = HALF_RGB + (CONE_RGB - HALF_RGB) * (2.0 * u - 1.0)
    return np.where(u < 0.5, low, high).round().astype(np.uint8)


def arrow_points(contacts: Contacts, m_per_n: float) -> tuple[np.ndarray, np.ndarray]:
    """The normal and the tangential arrows (each n x 2 x 3, float32) from each contact point:
    the force the hand's part receives from the object. The normal one points out of the
    object through the pad: a grasp seen from the back of the hand shows it behind the pad
    (drawn into the object, it would be hidden there)."""
    p = contacts.pos_m
    normal_force = contacts.normal * contacts.normal_n[:, None]  # the hand's on the object
    normal = np.stack([p, p - m_per_n * normal_force], axis=1)
    tangential = np.stack([p, p - m_per_n * contacts.tangential_n], axis=1)
    return normal.astype(np.float32), tangential.astype(np.float32)


class ContactOverlay:
    """Three scene nodes made once: every contact's normal arrow, its tangential arrow (one
    batched node each) and the sliding contacts' markers (one point cloud). A publish sends
    their props only when what they show changed."""

    def __init__(self, scene: viser.SceneApi) -> None:
        none = np.zeros((1, 2, 3), dtype=np.float32)
        green = STICK_RGB[None].astype(np.uint8)
        self.normal = scene.add_arrows(
            "/contacts/normal",
            points=none,
            colors=green,
            shaft_radius=0.0016,
            head_radius=0.0035,
            head_length=0.005,
            visible=False,
        )
        self.tangential = scene.add_arrows(
            "/contacts/tangential",
            points=none,
            colors=green,
            shaft_radius=0.0011,
            head_radius=0.0026,
            head_length=0.004,
            visible=False,
        )
        self.sliding = scene.add_point_cloud(
            "/contacts/sliding",
            points=np.zeros((1, 3), dtype=np.float32),
            colors=SLIDING_RGB,
            point_size=SLIDING_MARKER_M,
            point_shape="circle",
            visible=False,
        )
        self._sent: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None
        self.updates = 0  # how many publishes sent something

    def publish(self, contacts: Contacts, view: ContactView) -> None:
        """Show the contacts (inside the caller's server.atomic())."""
        shown = view.shown and len(contacts) > 0
        if not shown:
            if self.normal.visible:
                self.normal.visible = self.tangential.visible = self.sliding.visible = False
                self._sent = None
                self.updates += 1
            return
        normal, tangential = arrow_points(contacts, view.force_scale_mm_per_n * 1e-3)
        colors = cone_use_colors(contacts.cone_use)
        sliding = contacts.pos_m[contacts.sliding].astype(np.float32)
        if self._unchanged(normal, tangential, colors, sliding):
            return
        self.normal.points, self.normal.colors = normal, colors
        self.tangential.points, self.tangential.colors = tangential, colors
        if len(sliding):
            self.sliding.points = sliding
        self.sliding.visible = bool(len(sliding))
        self.normal.visible = self.tangential.visible = True
        self._sent = (normal, tangential, colors, sliding)
        self.updates += 1

    def _unchanged(self, *now: np.ndarray) -> bool:
        if self._sent is None:
            return False
        for old, new in zip(self._sent, now, strict=True):
            if old.shape != new.shape:
                return False
        n_old, t_old, c_old, s_old = self._sent
        n, t, c, s = now
        eps = SENT_EPS_M
        return (
            np.array_equal(c_old, c)
            and float(np.abs(n_old - n).max(initial=0.0)) < eps
            and float(np.abs(t_old - t).max(initial=0.0)) < eps
            and float(np.abs(s_old - s).max(initial=0.0)) < eps
        )
