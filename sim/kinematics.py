"""The hand's unstated kinematics fitted to seed 000 Table 3: where the fingers stopped on the
four objects gives the pulley radii and the tendon's slack (`grasplab calibrate` runs it).

Seed 000 eq. 9 with q0 = 0, behind a slack s: x_s = s + (r1 + c r2) q1 on the free closure
path. The touch angles q1 come from the hand's geometry alone (sim.planner: the cup's pinch,
the cylinders placed where the cup sat), so the slider positions are linear in the three
unknowns, s, k_f = r1 (1 + c r2/r1) of the index and middle, and k_t, the thumb's: one least
squares, no iteration. Table 3's positions are where the drives stopped with the grasp's force
on: past the touch by the travel the force costs, delta (measured on the PD's hold of the cup,
app.cli.calibrate), so the fit's constant is s + delta.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from grasplab.sim.hand import HandParams

# Seed 000 Table 3, "actual" slider positions (mm, means of ten grasps) where the fingers
# stopped on the object: the cup and the 8 cm cylinder under the PD on the cup's positions
# (16.8 / 16.8 / 9.3 mm asked, more than where the 8 cm one stops them), the 3.4 and 2 cm
# cylinders under the learned CPG (the PD's positions do not reach them).
TABLE3_STOPS_MM: dict[str, dict[str, float]] = {
    "cylinder80": {"index": 15.4, "middle": 16.1, "thumb": 9.1},
    "cup": {"index": 16.7, "middle": 16.7, "thumb": 9.4},
    "cylinder34": {"index": 18.4, "middle": 18.4, "thumb": 14.8},
    "cylinder20": {"index": 20.2, "middle": 20.0, "thumb": 17.7},
}
FITTED_FINGERS = ("index", "thumb")  # the middle shares the index's curl: a check, not data


@dataclass(frozen=True)
class KinematicsFit:
    """The least-squares fit of Table 3's stops.

    Attributes:
        offset_m: s + delta, the slider position at q1 = 0 of the stopped fingers, m.
        finger_m_per_rad: k_f = r1 + c r2 of the index and middle, m/rad.
        thumb_m_per_rad: k_t, the thumb's, m/rad.
        rows: (object, finger, the fit's position, Table 3's), mm, middle included.
    """

    offset_m: float
    finger_m_per_rad: float
    thumb_m_per_rad: float
    rows: tuple[tuple[str, str, float, float], ...]

    def pulley_r1_m(self, hand: HandParams) -> float:
        """r1 of the fingers, r2 / r1 kept as the hand has it."""
        ratio = hand.pulley_pip_m / hand.pulley_mcp_m
        return self.finger_m_per_rad / (1.0 + ratio * hand.pip_curl_ratio)

    @property
    def thumb_pulley_scale(self) -> float:
        return self.thumb_m_per_rad / self.finger_m_per_rad

    def slack_m(self, delta_m: float) -> float:
        """The tendon's slack, given how far past the touch the stopped drives sit."""
        return self.offset_m - delta_m


def touch_angles(hand: HandParams) -> dict[str, dict[str, float]]:
    """The MCP angle at which each finger touches each Table 3 object (tri-digital), rad:
    the plans' curls (the cup's pinch, the cylinders placed where the cup sits: their
    ObjectSpec.placed_like; the index's curl is the first of index and middle to touch)."""
    from grasplab.sim.plans import plan_grasp

    out = {}
    for name in TABLE3_STOPS_MM:
        plan = plan_grasp(name, "tri", hand)
        curl = plan.finger_curl_rad
        out[name] = {"index": curl, "middle": curl, "thumb": plan.thumb_curl_rad}
    return out


def fit_table3(hand: HandParams) -> KinematicsFit:
    """Fit x = s + k q (k per finger kind, s shared) to Table 3's stops, index and thumb."""
    q = touch_angles(hand)
    data = [(o, f) for o in TABLE3_STOPS_MM for f in FITTED_FINGERS]
    a = np.zeros((len(data), 3))
    b = np.zeros(len(data))
    for i, (o, f) in enumerate(data):
        a[i, 0] = 1.0
        a[i, 1 if f != "thumb" else 2] = q[o][f]
        b[i] = TABLE3_STOPS_MM[o][f] / 1000.0
    (s, k_f, k_t), *_ = np.linalg.lstsq(a, b, rcond=None)
    rows = tuple(
        (o, f, 1000.0 * (s + (k_t if f == "thumb" else k_f) * q[o][f]), mm)
        for o, stops in TABLE3_STOPS_MM.items()
        for f, mm in stops.items()
    )
    return KinematicsFit(float(s), float(k_f), float(k_t), rows)
