"""3-vector arithmetic in plain floats, for the planner, the probe and the grasp-quality check.

numpy's @, dot and linalg.norm run on the CPU's BLAS kernel, whose last digits differ between
machines (OpenBLAS's Haswell, Sandybridge and Prescott kernels on one machine), and a solver
or a chaotic push amplifies them; these sums run in one order, without fused multiply-adds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

Vec3 = tuple[float, float, float]
Vec = Sequence[float] | np.ndarray  # a 3-vector, or MuJoCo's 9 numbers of a rotation


def dot(a: Vec, b: Vec) -> float:
    return float(a[0]) * float(b[0]) + float(a[1]) * float(b[1]) + float(a[2]) * float(b[2])


def norm(v: Vec) -> float:
    return math.sqrt(dot(v, v))


def rotate(xmat: Vec, v: Vec) -> Vec3:
    """R v for MuJoCo's row-major 3x3 xmat."""
    return (dot(xmat[0:3], v), dot(xmat[3:6], v), dot(xmat[6:9], v))


def rotate_back(xmat: Vec, v: Vec) -> Vec3:
    """R^T v for MuJoCo's row-major 3x3 xmat."""
    return (dot(xmat[0::3], v), dot(xmat[1::3], v), dot(xmat[2::3], v))


def add(a: Vec, b: Vec) -> Vec3:
    return (float(a[0]) + float(b[0]), float(a[1]) + float(b[1]), float(a[2]) + float(b[2]))


def sub(a: Vec, b: Vec) -> Vec3:
    return (float(a[0]) - float(b[0]), float(a[1]) - float(b[1]), float(a[2]) - float(b[2]))


def scale(v: Vec, k: float) -> Vec3:
    return (float(v[0]) * k, float(v[1]) * k, float(v[2]) * k)


def cross(a: Vec, b: Vec) -> Vec3:
    a0, a1, a2 = float(a[0]), float(a[1]), float(a[2])
    b0, b1, b2 = float(b[0]), float(b[1]), float(b[2])
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


def unit(v: Vec) -> Vec3:
    return scale(v, 1.0 / norm(v))
