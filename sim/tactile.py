"""The tactile pads: 12 taxels (4 along, 3 across) on each sensed distal pad, each the normal
force of the hand-object contacts inside its patch of the pad's surface."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from grasplab.sim.contacts import Contacts
from grasplab.sim.hand import SENSED

# Ground truth for the researcher, as seed 001's iCub fingertips (12 taxels each) show where a
# load lies on the tip; the hand's own force sensing stays the FSRs' (sim.sensing), and the
# slip detector reads those.
#
# A touch grid computed from the contacts, not MuJoCo sensors: MuJoCo's touch sensor sums the
# normal force of contacts whose ray along the normal meets a site's volume, and the pads are
# capsules, so flat sites on the round tip either overlap (a contact read twice) or leave gaps
# (a contact read by none); MuJoCo 4.1's tactile sensor needs a mesh whose recentring and plate
# axes would have to be matched to each pad. Binning each contact by where it lies on the
# capsule's surface gives the same quantity (f_n of the contacts in a taxel: MuJoCo's own
# contact forces, sim.contacts) on patches that tile the pad exactly. It reads MjData after a
# step and adds nothing to the model: trajectories and the tick's cost are those without it
# (36 acc-stage sensors would be evaluated every 0.5 ms step for a view read at 100 Hz).

ROWS, COLS = 4, 3  # along the pad (base to tip) and across it; 12 taxels, as the iCub's
N_TAXELS = ROWS * COLS
# Where the grid lies on a pad (a capsule along its cap body's +x, the palmar face at -z): from
# GRID_START of the straight part along the palmar midline, round the tip's cap to GRID_TIP_RAD
# from the palmar face, and GRID_ACROSS_RAD either side of the midline. It covers where the
# catalogue's grasps touch (the thumb's highlighter pinch at 0.52 of its pad's length, the
# index's egg pinch 0.9 rad round its tip).
GRID_START = 0.4
GRID_TIP_RAD = math.radians(80.0)
GRID_ACROSS_RAD = math.radians(60.0)


@dataclass(frozen=True)
class PadGrid:
    """One pad's taxel grid, in its cap body's frame.

    Attributes:
        body: the cap body's id (the pad geom's body).
        start_m: where the capsule's straight part starts along the body's x, m.
        length_m: the straight part's length, m.
        radius_m: the capsule's radius, m.
    """

    body: int
    start_m: float
    length_m: float
    radius_m: float

    @property
    def arc_m(self) -> tuple[float, float]:
        """The grid's span along the palmar midline, from the straight part's start, m."""
        return GRID_START * self.length_m, self.length_m + self.radius_m * GRID_TIP_RAD

    def taxel(self, local_m: Sequence[float]) -> int:
        """The taxel (row * COLS + col) under a point in the cap body's frame, -1 if none."""
        x, y, z = float(local_m[0]) - self.start_m, float(local_m[1]), float(local_m[2])
        across = math.atan2(y, -z)  # round the pad's axis from the palmar face
        if x <= self.length_m:
            s = x
        else:  # on the tip's cap: the arc from the straight part's end
            s = self.length_m + self.radius_m * math.atan2(x - self.length_m, math.hypot(y, z))
        s0, s1 = self.arc_m
        row = math.floor((s - s0) / (s1 - s0) * ROWS)
        col = math.floor((across + GRID_ACROSS_RAD) / (2.0 * GRID_ACROSS_RAD) * COLS)
        if not (0 <= row < ROWS and 0 <= col < COLS):
            return -1
        return row * COLS + col

    def patches(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Each taxel's centre on the pad's surface (N_TAXELS x 3), its orientation (wxyz,
        local z the outward normal, x along the pad) and its size (along, across), in the
        cap body's frame: what the 3D view draws."""
        s0, s1 = self.arc_m
        ds = (s1 - s0) / ROWS
        dphi = 2.0 * GRID_ACROSS_RAD / COLS
        pos = np.zeros((N_TAXELS, 3))
        quat = np.zeros((N_TAXELS, 4))
        size = np.zeros((N_TAXELS, 2))
        r, length = self.radius_m, self.length_m
        for row in range(ROWS):
            s = s0 + (row + 0.5) * ds
            psi = max(s - length, 0.0) / r  # turned round the tip
            for col in range(COLS):
                phi = -GRID_ACROSS_RAD + (col + 0.5) * dphi
                n = np.array(
                    [math.sin(psi), math.cos(psi) * math.sin(phi), -math.cos(psi) * math.cos(phi)]
                )
                along = np.array(
                    [math.cos(psi), -math.sin(psi) * math.sin(phi), math.sin(psi) * math.cos(phi)]
                )
                k = row * COLS + col
                pos[k] = (self.start_m + min(s, length), 0.0, 0.0) + r * n
                rot = np.column_stack([along, np.cross(n, along), n])
                mujoco.mju_mat2Quat(quat[k], rot.flatten())
                size[k] = (ds, r * math.cos(psi) * dphi)
        return pos, quat, size


class TactileReader:
    """Reads the taxels of every sensed pad from the contacts of a step; made once per model.

    Args:
        model: the scene; each sensed pad a capsule geom `{finger}_pad` built along its
            body's +x (sim.fingers).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        grids = []
        for f in SENSED:
            g = model.geom(f"{f}_pad")
            half, r = float(g.size[1]), float(g.size[0])
            grids.append(PadGrid(int(g.bodyid[0]), float(g.pos[0]) - half, 2.0 * half, r))
        self.grids = tuple(grids)
        self._bodies = np.array([g.body for g in grids])

    def read(self, data: mujoco.MjData, contacts: Contacts) -> np.ndarray:
        """Each sensed pad's taxels (thumb, index, middle; N_TAXELS each, row * COLS + col),
        the normal force of the contacts on its pad inside each taxel's patch, N."""
        out = np.zeros((len(SENSED), N_TAXELS))
        on_pads = np.flatnonzero(contacts.tip >= 0)
        if not len(on_pads):
            return out
        # Plain floats: a few contacts a snapshot, where numpy's per-call cost would dominate.
        tips = contacts.tip[on_pads].tolist()
        points = contacts.pos_m[on_pads].tolist()
        forces = contacts.normal_n[on_pads].tolist()
        mats = data.xmat[self._bodies].tolist()  # each pad body's rotation, row-major 3 x 3
        origins = data.xpos[self._bodies].tolist()
        for k, p, f_n in zip(tips, points, forces, strict=True):
            rot, o = mats[k], origins[k]
            d = (p[0] - o[0], p[1] - o[1], p[2] - o[2])
            local = [rot[j] * d[0] + rot[3 + j] * d[1] + rot[6 + j] * d[2] for j in range(3)]
            taxel = self.grids[k].taxel(local)
            if taxel >= 0:
                out[k, taxel] += f_n
        return out
