"""The hand's contacts with the object, read from MjData after a step: where each lies, its
normal and tangential force, how much of its friction cone it uses and how fast it slides."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from grasplab.core.jit import kernel
from grasplab.sim.hand import SENSED
from grasplab.sim.tally import TRUE_SLIP_SPEED_MPS


@dataclass(frozen=True)
class Contacts:
    """The hand-object contacts at one instant, one row per contact (n of them).

    The forces are those the hand exerts on the object, in the world frame; the normal points
    from the hand into the object.

    Attributes:
        hand_body, object_body: the two bodies of each contact (names).
        tip: which sensed fingertip's pad touches (an index of sim.hand.SENSED), -1 for
            another part of the hand.
        pos_m: the contact point, world, m (n x 3).
        normal: the unit contact normal, world (n x 3).
        normal_n: f_n, the normal force, N (n).
        tangential_n: f_t, the tangential force, world, N (n x 3).
        mu: the contact's sliding friction coefficient (MjContact.friction[0]).
        cone_use: |f_t| / (mu f_n): 0 sticking without load, 1 on the friction cone; 0 where
            f_n <= 0.
        sliding_mps: the speed of the object's surface across the hand's at the point, m/s.
    """

    hand_body: tuple[str, ...]
    object_body: tuple[str, ...]
    tip: np.ndarray
    pos_m: np.ndarray
    normal: np.ndarray
    normal_n: np.ndarray
    tangential_n: np.ndarray
    mu: np.ndarray
    cone_use: np.ndarray
    sliding_mps: np.ndarray

    def __len__(self) -> int:
        return len(self.tip)

    @property
    def sliding(self) -> np.ndarray:
        """Each contact sliding faster than the tally's true-slip speed (sim.tally)."""
        return self.sliding_mps > TRUE_SLIP_SPEED_MPS

    def tip_cone_use(self) -> tuple[float, float, float]:
        """Per sensed fingertip (thumb, index, middle), the most cone use of its contacts
        (0 without one)."""
        out = [0.0, 0.0, 0.0]
        for k, u in zip(self.tip.tolist(), self.cone_use.tolist(), strict=True):
            if k >= 0 and u > out[k]:
                out[k] = u
        return out[0], out[1], out[2]

    def rows(self) -> list[dict[str, object]]:
        """One JSON-ready dict per contact (what /api/state lists)."""
        return [
            {
                "hand_body": self.hand_body[i],
                "object_body": self.object_body[i],
                "fingertip": SENSED[k] if (k := int(self.tip[i])) >= 0 else None,
                "pos_m": self.pos_m[i].tolist(),
                "normal": self.normal[i].tolist(),
                "normal_n": float(self.normal_n[i]),
                "tangential_n": self.tangential_n[i].tolist(),
                "tangential_mag_n": float(np.linalg.norm(self.tangential_n[i])),
                "mu": float(self.mu[i]),
                "cone_use": float(self.cone_use[i]),
                "sliding_mps": float(self.sliding_mps[i]),
                "sliding": bool(self.sliding_mps[i] > TRUE_SLIP_SPEED_MPS),
            }
            for i in range(len(self))
        ]


NO_CONTACTS = Contacts(
    (),
    (),
    np.zeros(0, dtype=int),
    np.zeros((0, 3)),
    np.zeros((0, 3)),
    np.zeros(0),
    np.zeros((0, 3)),
    np.zeros(0),
    np.zeros(0),
    np.zeros(0),
)


class ContactReader:
    """Reads a model's hand-object contacts from its MjData; made once per model (the
    body tables), then called once per snapshot. Read only: it calls no mj_forward.

    Args:
        model: the scene; the hand is the tree rooted at the body "palm"'s root, the object
            the tree of the body "object" (its giving wall's plates included).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        m = model
        self.model = m
        root = m.body_rootid
        hand_root = root[m.body("palm").id]
        obj_root = root[m.body("object").id]
        body = m.geom_bodyid
        self._hand_geom = root[body] == hand_root
        self._object_geom = root[body] == obj_root
        self._body_names = tuple(m.body(b).name for b in range(m.nbody))
        self._geom_tip = np.full(m.ngeom, -1)
        for k, f in enumerate(SENSED):
            self._geom_tip[m.geom(f"{f}_pad").id] = k
        # Elliptic cones: the kernel reads each force from efc_force (contact_rows); pyramidal
        # ones go through mj_contactForce.
        self._elliptic = m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC

    def read(self, data: mujoco.MjData) -> Contacts:
        """The contacts of data's last step (MuJoCo's contacts and velocities of the state
        that step started from, consistent with each other)."""
        m, con = self.model, data.contact
        if self._elliptic:
            forces = _NO_FORCES  # the kernel reads them from efc_force
        else:
            forces = np.zeros((data.ncon, 3))
            f6 = np.zeros(6)
            for i in range(data.ncon):
                if con.efc_address[i] >= 0:
                    mujoco.mj_contactForce(m, data, i, f6)
                    forces[i] = f6[:3]
        rows = np.empty((data.ncon, N_COLUMNS))
        # The contact fields are strided views of MuJoCo's contact structs, contiguous only
        # at ncon <= 1; copied, they meet the kernel as one type at any ncon (0 included: the
        # engine's warm-up loads it before the clock starts, where no contact is yet).
        c = np.ascontiguousarray
        n = contact_rows(
            c(con.geom),
            c(con.efc_address),
            c(con.dim),
            c(con.frame),
            c(con.friction),
            c(con.pos),
            data.efc_force,
            forces,
            data.cvel,
            data.subtree_com,
            m.body_rootid,
            m.geom_bodyid,
            self._hand_geom,
            self._object_geom,
            rows,
        )
        if n == 0:
            return NO_CONTACTS
        rows = rows[:n]
        hand_g, obj_g = rows[:, 0].astype(int), rows[:, 1].astype(int)
        names, body = self._body_names, m.geom_bodyid
        return Contacts(
            hand_body=tuple(names[b] for b in body[hand_g].tolist()),
            object_body=tuple(names[b] for b in body[obj_g].tolist()),
            tip=self._geom_tip[hand_g],
            pos_m=rows[:, 2:5],
            normal=rows[:, 5:8],
            normal_n=rows[:, 8],
            tangential_n=rows[:, 9:12],
            mu=rows[:, 12],
            cone_use=rows[:, 13],
            sliding_mps=rows[:, 14],
        )


# contact_rows' columns: hand geom, object geom, point (3), normal (3), f_n, f_t (3), mu, cone
# use, sliding speed.
N_COLUMNS = 15
_NO_FORCES = np.zeros((0, 3))


@kernel
def contact_rows(
    geom: np.ndarray,
    adr: np.ndarray,
    dim: np.ndarray,
    frame: np.ndarray,
    friction: np.ndarray,
    pos: np.ndarray,
    efc_force: np.ndarray,
    forces: np.ndarray,
    cvel: np.ndarray,
    com: np.ndarray,
    rootid: np.ndarray,
    bodyid: np.ndarray,
    hand_geom: np.ndarray,
    object_geom: np.ndarray,
    out: np.ndarray,
) -> int:
    """The active hand-object contacts into out's rows (N_COLUMNS); returns how many.

    The force is MuJoCo's (f_n, f_t1, f_t2) in the contact frame (rows: normal, t1, t2):
    with elliptic cones efc_force's rows at the contact's address, what mj_contactForce
    copies out (engine_support.c); else forces' row (mj_contactForce's). MuJoCo's force is
    geom1's on geom2 along a normal from geom1 to geom2: flipped where the object is geom1,
    so that it is the hand's on the object. The sliding speed is |v_t| of the object's
    velocity relative to the hand's at the point: a body's velocity at p is v + w x (p - c)
    with MjData.cvel's (w, v) at its tree's centre of mass c = subtree_com[rootid] (what
    mj_objectVelocity shifts from), across the normal.
    """
    n = 0
    for i in range(geom.shape[0]):
        g1, g2 = geom[i, 0], geom[i, 1]
        if adr[i] < 0:
            continue  # not in the solver: no force
        if hand_geom[g1] and object_geom[g2]:
            sign, hand, obj = 1.0, g1, g2
        elif object_geom[g1] and hand_geom[g2]:
            sign, hand, obj = -1.0, g2, g1
        else:
            continue
        if forces.shape[0]:
            f_n, f1, f2 = forces[i, 0], forces[i, 1], forces[i, 2]
        else:
            a = adr[i]
            f_n = efc_force[a]
            f1 = efc_force[a + 1] if dim[i] >= 3 else 0.0
            f2 = efc_force[a + 2] if dim[i] >= 3 else 0.0
        r = out[n]
        r[0], r[1] = hand, obj
        mag_t = 0.0
        for k in range(3):
            r[2 + k] = pos[i, k]
            r[5 + k] = sign * frame[i, k]
            r[9 + k] = sign * (f1 * frame[i, 3 + k] + f2 * frame[i, 6 + k])
            mag_t += r[9 + k] ** 2
        mag_t = math.sqrt(mag_t)
        mu = friction[i, 0]
        r[8], r[12] = f_n, mu
        r[13] = mag_t / (mu * f_n) if mu * f_n > 0.0 else 0.0
        # the object's velocity at the point minus the hand's
        bo, bh = bodyid[obj], bodyid[hand]
        co, ch = com[rootid[bo]], com[rootid[bh]]
        rel = np.empty(3)
        for k in range(3):
            k1, k2 = (k + 1) % 3, (k + 2) % 3
            wo = cvel[bo, k1] * (pos[i, k2] - co[k2]) - cvel[bo, k2] * (pos[i, k1] - co[k1])
            wh = cvel[bh, k1] * (pos[i, k2] - ch[k2]) - cvel[bh, k2] * (pos[i, k1] - ch[k1])
            rel[k] = cvel[bo, 3 + k] + wo - cvel[bh, 3 + k] - wh
        along = rel[0] * r[5] + rel[1] * r[6] + rel[2] * r[7]
        speed = 0.0
        for k in range(3):
            speed += (rel[k] - along * r[5 + k]) ** 2
        r[14] = math.sqrt(speed)
        n += 1
    return n
