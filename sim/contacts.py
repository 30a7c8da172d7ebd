"""The hand's contacts with the object, read from MjData after a step: where each lies, its
normal and tangential force, how much of its friction cone it uses and how fast it slides."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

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
        # MuJoCo's elliptic cones keep a contact's force in its efc_force rows as (f_n, f_t1,
        # f_t2, ...), the frame's axes: what mj_contactForce copies out (engine_support.c);
        # read here for all contacts at once. Pyramidal cones go through mj_contactForce.
        self._elliptic = m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC

    def read(self, data: mujoco.MjData) -> Contacts:
        """The contacts of data's last step (MuJoCo's contacts and velocities of the state
        that step started from, consistent with each other)."""
        m, con = self.model, data.contact
        if data.ncon == 0:
            return NO_CONTACTS
        geom = con.geom
        g1, g2 = geom[:, 0], geom[:, 1]
        adr = con.efc_address
        swap = self._object_geom[g1] & self._hand_geom[g2]  # the object is geom1
        keep = np.flatnonzero(((self._hand_geom[g1] & self._object_geom[g2]) | swap) & (adr >= 0))
        if len(keep) == 0:
            return NO_CONTACTS
        frame = con.frame[keep].reshape(-1, 3, 3)  # rows: normal, t1, t2 (world)
        local = self._local_forces(data, keep, adr[keep], con.dim[keep])
        # MuJoCo's force is geom1's on geom2 along a normal from geom1 to geom2: flip where
        # the object is geom1, so that it is the hand's on the object.
        sign = np.where(swap[keep], -1.0, 1.0)
        normal = frame[:, 0] * sign[:, None]
        f_t = np.einsum("ij,ijk->ik", local[:, 1:3], frame[:, 1:3]) * sign[:, None]
        f_n = local[:, 0]
        mu = con.friction[keep, 0].copy()
        mag_t = np.linalg.norm(f_t, axis=1)
        denom = mu * f_n
        cone_use = np.divide(mag_t, denom, out=np.zeros_like(mag_t), where=denom > 0.0)
        hand_g = np.where(swap[keep], g2[keep], g1[keep])
        obj_g = np.where(swap[keep], g1[keep], g2[keep])
        pos = con.pos[keep].copy()
        slide = self._sliding_speed(data, m.geom_bodyid[hand_g], m.geom_bodyid[obj_g], pos, normal)
        names = self._body_names
        return Contacts(
            hand_body=tuple(names[b] for b in m.geom_bodyid[hand_g]),
            object_body=tuple(names[b] for b in m.geom_bodyid[obj_g]),
            tip=self._geom_tip[hand_g],
            pos_m=pos,
            normal=normal,
            normal_n=f_n,
            tangential_n=f_t,
            mu=mu,
            cone_use=cone_use,
            sliding_mps=slide,
        )

    def _local_forces(
        self, data: mujoco.MjData, keep: np.ndarray, adr: np.ndarray, dim: np.ndarray
    ) -> np.ndarray:
        """(f_n, f_t1, f_t2) of each kept contact in its own frame."""
        out = np.zeros((len(keep), 3))
        if self._elliptic:
            efc = data.efc_force
            out[:, 0] = efc[adr]
            wide = dim >= 3  # a frictionless (condim 1) contact has no tangential rows
            out[wide, 1] = efc[adr[wide] + 1]
            out[wide, 2] = efc[adr[wide] + 2]
            return out
        f6 = np.zeros(6)
        for j, i in enumerate(keep.tolist()):
            mujoco.mj_contactForce(self.model, data, i, f6)
            out[j] = f6[:3]
        return out

    def _sliding_speed(
        self,
        data: mujoco.MjData,
        hand_b: np.ndarray,
        obj_b: np.ndarray,
        pos: np.ndarray,
        normal: np.ndarray,
    ) -> np.ndarray:
        """|v_t|: the object's velocity relative to the hand's at the point, across the
        normal. A body's velocity at p is v + w x (p - c), with MjData.cvel's (w, v) at its
        tree's centre of mass c = subtree_com[rootid] (what mj_objectVelocity shifts from,
        engine_support.c), for all contacts at once."""
        cvel, com, root = data.cvel, data.subtree_com, self.model.body_rootid

        def at(b: np.ndarray) -> np.ndarray:
            return cvel[b, 3:] + _cross(cvel[b, :3], pos - com[root[b]])

        rel = at(obj_b) - at(hand_b)
        rel -= np.sum(rel * normal, axis=1)[:, None] * normal
        return np.linalg.norm(rel, axis=1)


_I, _J = np.array([1, 2, 0]), np.array([2, 0, 1])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b of n x 3 arrays (numpy.cross costs ten times as much on a few rows)."""
    return a[:, _I] * b[:, _J] - a[:, _J] * b[:, _I]
