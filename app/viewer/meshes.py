"""MuJoCo's primitive geoms as triangle meshes, for the live scene and the A/B ghost."""

from __future__ import annotations

import functools

import mujoco
import numpy as np
import trimesh

CAPSULE_COUNT = (16, 8)


@functools.cache
def geom_mesh(geom_type: int, size: tuple[float, ...]) -> trimesh.Trimesh | None:
    """A MuJoCo primitive as a triangle mesh in the geom's frame (axis along z), made once per
    shape (the hand's are the same in every scene)."""
    t = mujoco.mjtGeom
    if geom_type == t.mjGEOM_BOX:
        return trimesh.creation.box(extents=2.0 * np.array(size))
    if geom_type == t.mjGEOM_SPHERE:
        return trimesh.creation.icosphere(subdivisions=2, radius=float(size[0]))
    if geom_type == t.mjGEOM_ELLIPSOID:
        m = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        m.apply_scale(np.array(size))
        return m
    if geom_type == t.mjGEOM_CYLINDER:
        return trimesh.creation.cylinder(radius=float(size[0]), height=2.0 * float(size[1]))
    if geom_type == t.mjGEOM_CAPSULE:
        # 16 segments round, 8 along each cap: trimesh's default 32 x 32 sends 16 times the
        # triangles (2 MB of scene for a 9 mm finger) to every browser that connects.
        h, r = 2.0 * float(size[1]), float(size[0])
        return trimesh.creation.capsule(height=h, radius=r, count=CAPSULE_COUNT)
    return None
