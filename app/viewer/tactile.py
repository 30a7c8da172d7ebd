"""The tactile pads in view: each sensed pad's 12 taxels (sim.tactile) as a heat patch on the pad
in the 3D view, and as a 3 x 4 heat image per fingertip in the chart panel, on one colour
scale from 0 N to its full scale. Drawing only observes the snapshot: no engine command."""

from __future__ import annotations

import threading
from dataclasses import dataclass

import mujoco
import numpy as np
import trimesh
import viser

from grasplab.core.params import param, switch
from grasplab.sim.hand import SENSED
from grasplab.sim.tactile import COLS, ROWS, TactileReader


@dataclass(frozen=True)
class TactileViewControls:
    """How the taxels are drawn (a view setting of the viewer, shared by every browser)."""

    shown: bool = switch(True, doc="draw each pad's taxels as a heat patch", label="Tactile pads")
    # The live lab's default grip holds the cup with 1.2 N at the thumb and 0.6 N at each
    # finger, each in one taxel: 2 N puts them at 0.6 and 0.3 of the scale.
    full_scale_n: float = param(
        2.0,
        lo=0.5,
        hi=20.0,
        unit="N",
        doc="the taxel force drawn at the top of the colour scale",
        label="Tactile full scale",
    )


class TactileView:
    """The taxel drawing's current settings: written by any panel, read by the publisher."""

    def __init__(self) -> None:
        d = TactileViewControls()
        self._lock = threading.Lock()
        self.shown = d.shown
        self.full_scale_n = d.full_scale_n
        self.version = 0

    def set(self, *, shown: bool | None = None, full_scale_n: float | None = None) -> None:
        with self._lock:
            if shown is not None:
                self.shown = bool(shown)
            if full_scale_n is not None:
                self.full_scale_n = float(full_scale_n)
            self.version += 1


# The heat scale, 0 to full scale (a sequential map apart from the contacts' green-to-red cone
# use): unloaded navy, through purple and orange, to pale yellow at full scale and above.
HEAT_STOPS = np.array(
    [[40, 45, 95], [125, 40, 130], [215, 65, 80], [245, 145, 35], [250, 235, 110]], dtype=float
)
HEAT_STEPS = 20  # a taxel's colour changes, and is sent, when its force moves a step


def heat_colors(force_n: np.ndarray, full_scale_n: float) -> np.ndarray:
    """RGB (uint8, shape of force_n plus 3) on the heat scale, in HEAT_STEPS steps."""
    u = np.clip(np.asarray(force_n, dtype=float) / full_scale_n, 0.0, 1.0)
    u = (u * HEAT_STEPS).round() / HEAT_STEPS * (len(HEAT_STOPS) - 1)
    lo = np.minimum(np.floor(u).astype(int), len(HEAT_STOPS) - 2)
    frac = (u - lo)[..., None]
    return (HEAT_STOPS[lo] + (HEAT_STOPS[lo + 1] - HEAT_STOPS[lo]) * frac).round().astype(np.uint8)


PATCH_LIFT_M = 0.0005  # the tiles stand this far out of the pad, so that it does not hide them
PATCH_THICKNESS_M = 0.001
PATCH_FILL = 0.88  # of a taxel's pitch: the gaps show the grid


class TactileOverlay:
    """One batched mesh per sensed pad, its 12 thin tiles made once as a child of the pad's
    body frame (so they move with it); a publish sends their colours only when a taxel's
    step on the heat scale changed."""

    def __init__(self, scene: viser.SceneApi, model: mujoco.MjModel) -> None:
        box = trimesh.creation.box(extents=(1.0, 1.0, 1.0))
        self.patches: list[viser.BatchedMeshHandle] = []
        for grid in TactileReader(model).grids:
            pos, quat, size = grid.patches()
            normal = np.stack([q_rotate(q, (0.0, 0.0, 1.0)) for q in quat])
            scales = np.column_stack([size * PATCH_FILL, np.full(len(size), PATCH_THICKNESS_M)])
            self.patches.append(
                scene.add_batched_meshes_simple(
                    f"/world/{model.body(grid.body).name}/tactile",
                    vertices=box.vertices.astype(np.float32),
                    faces=box.faces.astype(np.uint32),
                    batched_wxyzs=quat.astype(np.float32),
                    batched_positions=(pos + PATCH_LIFT_M * normal).astype(np.float32),
                    batched_scales=scales.astype(np.float32),
                    batched_colors=heat_colors(np.zeros(len(pos)), 1.0),
                    lod="off",
                    material="toon3",  # flat bands: the scale's colours, not the light's
                    cast_shadow=False,
                    receive_shadow=False,
                    visible=False,
                )
            )
        self._sent: np.ndarray | None = None
        self.updates = 0  # how many publishes sent something

    def publish(self, taxels_n: np.ndarray, view: TactileView) -> None:
        """Show the taxels (inside the caller's server.atomic())."""
        if not view.shown:
            if self._sent is not None:
                for h in self.patches:
                    h.visible = False
                self._sent = None
                self.updates += 1
            return
        colors = heat_colors(taxels_n, view.full_scale_n)
        if self._sent is not None and np.array_equal(colors, self._sent):
            return
        for k, h in enumerate(self.patches):
            if self._sent is None or not np.array_equal(colors[k], self._sent[k]):
                h.batched_colors = colors[k]
            if self._sent is None:  # hidden until now
                h.visible = True
        self._sent = colors
        self.updates += 1


def q_rotate(wxyz: np.ndarray, v: tuple[float, float, float]) -> np.ndarray:
    """v turned by the unit quaternion wxyz."""
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, dtype=float), np.asarray(wxyz, dtype=float))
    return out


IMAGE_CELL_PX = 24  # one taxel's square in the chart panel's image
IMAGE_GAP_PX = 2
IMAGE_SPACING_PX = 40  # between the fingertips' grids


def tactile_image(taxels_n: np.ndarray, full_scale_n: float) -> np.ndarray:
    """The three fingertips' 3 x 4 heat grids side by side (thumb, index, middle), each with its
    tip at the top and its base at the bottom, over the colour scale's bar: RGB uint8."""
    cell, gap, space = IMAGE_CELL_PX, IMAGE_GAP_PX, IMAGE_SPACING_PX
    grid_w, grid_h = COLS * cell + (COLS - 1) * gap, ROWS * cell + (ROWS - 1) * gap
    n = len(taxels_n)
    width = n * grid_w + (n - 1) * space
    bar_h = 8
    img = np.full((grid_h + 2 * gap + bar_h, width, 3), 255, dtype=np.uint8)
    colors = heat_colors(taxels_n, full_scale_n)
    for k in range(n):
        x0 = k * (grid_w + space)
        for row in range(ROWS):
            y = (ROWS - 1 - row) * (cell + gap)  # the tip's row on top
            for col in range(COLS):
                x = x0 + col * (cell + gap)
                img[y : y + cell, x : x + cell] = colors[k, row * COLS + col]
    scale = heat_colors(np.linspace(0.0, full_scale_n, width), full_scale_n)
    img[grid_h + 2 * gap :, :] = scale[None, :, :]
    return img


def image_caption(full_scale_n: float) -> str:
    """What the image shows, and its scale."""
    return (
        f"Tactile pads ({' | '.join(SENSED)}, tip at the top): each taxel's normal force, "
        f"0 N (navy) to {full_scale_n:g} N (yellow) and above."
    )


class TactileImage:
    """One browser's tactile image in the chart panel (made inside the caller's container),
    sent again only when a taxel's colour or the scale changed."""

    def __init__(self, gui: viser.GuiApi, taxels_n: np.ndarray, view: TactileView) -> None:
        self._key = self._key_of(taxels_n, view)
        self.image = gui.add_image(
            tactile_image(taxels_n, view.full_scale_n), label=None, format="png"
        )
        self.caption = gui.add_markdown(image_caption(view.full_scale_n))
        self.updates = 0

    @staticmethod
    def _key_of(taxels_n: np.ndarray, view: TactileView) -> tuple[bytes, float, bool]:
        colors = heat_colors(taxels_n, view.full_scale_n)
        return colors.tobytes(), view.full_scale_n, view.shown

    def show(self, taxels_n: np.ndarray, view: TactileView) -> None:
        key = self._key_of(taxels_n, view)
        if key == self._key:
            return
        if key[1] != self._key[1]:
            self.caption.content = image_caption(view.full_scale_n)
        self.image.visible = self.caption.visible = view.shown
        if view.shown:
            self.image.image = tactile_image(taxels_n, view.full_scale_n)
        self._key = key
        self.updates += 1
