"""Seed 001 sec. II-D on plain numbers: the pose features G of the stable-pose GMM and the
pose-quality indexes eta_B (eq. 10) and eta_C (eq. 11)."""

from __future__ import annotations

import math
from collections.abc import Sequence

from grasplab.controllers.hierarchical.grip import FINGERS, centroid, object_angle
from grasplab.core.signals import INDEX, MIDDLE, N_SENSED, THUMB_AA, THUMB_FE, HandGeometry

ENCODER_COUNTS = 255


def edge_lengths(tips: Sequence[Sequence[float]]) -> tuple[float, float, float]:
    """L of sec. II-D: thumb-index, thumb-middle, index-middle distances, m."""
    return (math.dist(tips[0], tips[1]), math.dist(tips[0], tips[2]), math.dist(tips[1], tips[2]))


def bounds_penalty(pos: Sequence[float], lo: Sequence[float], hi: Sequence[float]) -> float:
    """Eq. 10, eta_B = sum_i 1 / (Theta_i - Theta_min,i) + 1 / (Theta_max,i - Theta_i), on
    each drive's position as a fraction of its range: sliders (m) and thumb A/A (rad) then
    weigh alike, and a drive at mid range adds 4. A drive at a bound counts as half an
    encoder count inside it (the index is infinite at the bound itself)."""
    eps = 0.5 / ENCODER_COUNTS
    total = 0.0
    for x, a, b in zip(pos, lo, hi, strict=True):
        s = min(max((x - a) / (b - a), eps), 1.0 - eps)
        total += 1.0 / s + 1.0 / (1.0 - s)
    return total


def contact_penalty(offsets_m: Sequence[float]) -> float:
    """Eq. 11: eta_C = sqrt(d_th^2 + d_ind^2 + d_mid^2), m."""
    return math.sqrt(sum(d * d for d in offsets_m))


def _angle(u: Sequence[float], v: Sequence[float]) -> float:
    nu = math.sqrt(sum(a * a for a in u))
    nv = math.sqrt(sum(b * b for b in v))
    if nu == 0.0 or nv == 0.0:
        return 0.0
    c = sum(a * b for a, b in zip(u, v, strict=True)) / (nu * nv)
    return math.acos(min(1.0, max(-1.0, c)))


def contact_offsets(
    tips: Sequence[Sequence[float]],
    normals: Sequence[Sequence[float]],
    active: Sequence[bool],
    pad_radius_m: Sequence[float],
) -> list[float]:
    """d_i of eq. 11, estimated from kinematics: the hand senses force, not where on the pad
    it acts. In a pinch the contact normal lies along the grasp axis (thumb toward the
    fingers, each finger toward the thumb); the pad's outward normal at its centre, turned
    theta_i away from it, puts the contact r_pad theta_i of arc from the centre."""
    fingers = [tips[k] for k in FINGERS if active[k]]
    out = []
    for k in range(N_SENSED):
        if not active[k]:
            continue
        if k == 0:
            toward = [c - t for c, t in zip(centroid(fingers), tips[0], strict=True)]
        else:
            toward = [t - f for t, f in zip(tips[0], tips[k], strict=True)]
        out.append(pad_radius_m[k] * _angle(normals[k], toward))
    return out


def pose_features(
    drive_pos: Sequence[float], tips: Sequence[Sequence[float]], hand: HandGeometry
) -> dict[str, float]:
    """G = <Theta_np, alpha_o, L> of sec. II-D for a tri-digital grasp, by feature name
    (controllers.posegmm). This hand's only non-proximal joint is thumb A/A; the flexion
    sliders join it, as their positions are the rest of the pose the GMM should learn."""
    c = centroid(tips)
    lengths = edge_lengths(tips)
    return {
        "drive_index": drive_pos[INDEX],
        "drive_middle": drive_pos[MIDDLE],
        "drive_thumb_fe": drive_pos[THUMB_FE],
        "drive_thumb_aa": drive_pos[THUMB_AA],
        "alpha_o": object_angle(c[0], c[2], hand.middle_base_xz_m, hand.thumb_base_xz_m),
        "edge_thumb_index": lengths[0],
        "edge_thumb_middle": lengths[1],
        "edge_index_middle": lengths[2],
    }
