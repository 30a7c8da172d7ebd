"""What the hand knows of its own build, for the laws: its geometry, and the model terms at
slider level (gravity T_g, spring T_e and the tip-force map J^T f_a of seed 000 eq. 10) from
its kinematic model."""

from __future__ import annotations

import mujoco
import numpy as np

from grasplab.core.signals import (
    INDEX,
    MIDDLE,
    N_DOA,
    N_SENSED,
    RING_LITTLE,
    THUMB_AA,
    THUMB_FE,
    HandGeometry,
    Observation,
)
from grasplab.sim.hand import DRIVE_FINGERS, FINGER_NAMES, SENSED, HandParams
from grasplab.sim.tick import model_terms

# The drive of each entry of DRIVE_FINGERS, in the drives' order (the thumb's A/A has none).
_FLEXION_DOAS = (INDEX, MIDDLE, THUMB_FE, RING_LITTLE)


def hand_geometry(hand: HandParams) -> HandGeometry:
    """The hand's build as its laws know it (controllers.interface.HandGeometry)."""
    middle = next(f for f in hand.fingers if f.name == "middle")
    index = next(f for f in hand.fingers if f.name == "index")
    # The thumb's MCP sits the metacarpal below its A/A hinge.
    thumb_z = hand.thumb.base_m[2] - hand.thumb_metacarpal_m
    pad = hand.pad_radius_ratio
    return HandGeometry(
        middle_base_xz_m=(middle.base_m[0], middle.base_m[2]),
        thumb_base_xz_m=(hand.thumb.base_m[0], thumb_z),
        pad_radius_m=(hand.thumb.radius_m * pad, index.radius_m * pad, middle.radius_m * pad),
        tendon_slack_m=hand.tendon_slack_m,
    )


def finger_joints(m: mujoco.MjModel) -> dict[str, tuple[int, int]]:
    """Each finger's MCP and PIP joint ids (sim.hand.FINGER_NAMES)."""
    return {f: (m.joint(f"{f}_mcp").id, m.joint(f"{f}_pip").id) for f in FINGER_NAMES}


class ModelTerms:
    """The model terms of one world's hand, filled into observations.

    Args:
        model, data: the world's.
        hand: the hand's parameters.
        tip_sites: site ids of the sensed pads (thumb, index, middle).
        drive_range: each drive's range (World.drive_range).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        hand: HandParams,
        tip_sites: np.ndarray,
        drive_range: tuple[np.ndarray, np.ndarray],
    ) -> None:
        self.model, self.data, self.hand = model, data, hand
        m = model
        fingers = finger_joints(m)
        self._finger_dofs = {f: [int(m.jnt_dofadr[j]) for j in js] for f, js in fingers.items()}
        self._finger_qadr = {f: [int(m.jnt_qposadr[j]) for j in js] for f, js in fingers.items()}
        self._finger_k = {f: m.jnt_stiffness[list(js)].copy() for f, js in fingers.items()}
        self._r = {f: np.array(hand.pulleys(f)) for f in FINGER_NAMES}
        self._tip_sites = tip_sites
        self._palm_body = m.body("palm").id
        self._jacs = np.zeros((N_SENSED, 3, m.nv))  # each pad site's translational Jacobian
        self._lo, self._hi = drive_range
        self._geometry = hand_geometry(hand)
        self._constants_in: Observation | None = None  # the observation that has them
        self._maps()

    def _maps(self) -> None:
        """Constant maps from joint space to slider level: with x_s = slack + r1 q1 + r2 q2
        (eq. 9), a joint torque tau maps to the slider force (r . tau) / (r . r), r the
        finger's pulleys."""
        m = self.model
        r = {f: v / float(v @ v) for f, v in self._r.items()}
        self._w_bias = np.zeros((N_DOA, m.nv))  # qfrc_bias -> T_g per drive
        self._w_spring = np.zeros((N_DOA, m.nq))  # qpos - qpos_spring -> T_e per drive
        for drive, doa in zip(DRIVE_FINGERS, _FLEXION_DOAS, strict=True):
            for f in DRIVE_FINGERS[drive]:
                self._w_bias[doa, self._finger_dofs[f]] += r[f]
                self._w_spring[doa, self._finger_qadr[f]] += r[f] * self._finger_k[f]
        self._w_tip = np.zeros((N_SENSED, m.nv))  # dof weights of each sensed finger
        for k, f in enumerate(SENSED):
            self._w_tip[k, self._finger_dofs[f]] = r[f]

    def fill(self, obs: Observation) -> None:
        """Gravity T_g and spring T_e at slider level, and the tip-force-to-slider map
        (the J^T f_a term of seed 000 eq. 10), from the hand's kinematic model."""
        m, d = self.model, self.data
        for k, site in enumerate(self._tip_sites):
            mujoco.mj_jacSite(m, d, self._jacs[k], None, site)
        model_terms(
            obs.floats,
            self._w_bias,
            d.qfrc_bias,
            self._w_spring,
            d.qpos,
            m.qpos_spring,
            self._jacs,
            self._w_tip,
            self._tip_sites,
            d.site_xmat,
            d.site_xpos,
            self._palm_body,
            d.xmat,
            d.xpos,
        )
        if obs is not self._constants_in:  # what the hand knows of its build: once
            self._constants(obs)

    def _constants(self, obs: Observation) -> None:
        """The drives' ranges, compliance and stiction and the hand's geometry into obs."""
        obs.drive_min[:] = self._lo
        obs.drive_max[:] = self._hi
        obs.hand = self._geometry
        hand = self.hand
        obs.drive_compliance_m_per_n[:] = 1.0 / hand.cable_stiffness_n_per_m
        obs.drive_compliance_m_per_n[THUMB_AA] = 0.0
        obs.drive_stiction[:] = hand.friction.static_n
        obs.drive_stiction[THUMB_AA] = hand.friction.aa_static_nm
        self._constants_in = obs
