"""The object's surfaces as MJCF: its rigid geom, a giving wall's sprung plates
(sim.objects.Wall) and a soft skin's sprung tiles (sim.objects.Skin) where the sensed pads
meet it."""

from __future__ import annotations

import math
from collections.abc import Mapping

from grasplab.core.register import Uses, assumed, declare
from grasplab.sim import vec3
from grasplab.sim.hand import SENSED, WALL_CONAFFINITY
from grasplab.sim.objects import WALL_DAMPING_RATIO, WALL_MASS_KG, ObjectSpec
from grasplab.sim.scene import OBJ_CONAFFINITY, OBJ_CONTYPE, SceneError

# A rigid object's contacts (the cup, the egg, the cylinders): stiff, as DESIGN.md measured to
# hold a friction grasp; none of the papers gives the objects' or the caps' stiffness.
RIGID_CONTACT_S = declare(
    "scene.rigid_contact_timeconst",
    0.004,
    "s",
    assumed("DESIGN.md's setting measured to hold a friction grasp; the cup is not compliant"),
)
RIGID_CONTACT_DEPTH_M = declare(
    "scene.rigid_contact_width",
    0.001,
    "m",
    assumed("DESIGN.md's solimp width; the silicone caps' give is not given"),
)


def object_geom_xml(o: ObjectSpec, friction: float, mass_kg: float) -> str:
    size = " ".join(f"{s:.6g}" for s in o.size_m)
    condim = 6 if o.rolls else 4
    # The object's contact parameters rule its contacts (priority 2 over the pads' 1).
    solref, solimp = f"{RIGID_CONTACT_S:.6g} 1", f"0.95 0.99 {RIGID_CONTACT_DEPTH_M:.6g}"
    if o.compliance is not None:  # a soft object: contacts that yield over its depth
        tc, depth = o.compliance
        solref, solimp = f"{tc:.6g} 1", f"0.2 0.95 {depth:.6g}"
    return (
        f'<geom name="object_geom" type="{o.shape}" size="{size}" mass="{mass_kg:.6g}" '
        f'friction="{friction:.6g} 0.005 0.0001" condim="{condim}" priority="2" '
        f'contype="{OBJ_CONTYPE}" conaffinity="{OBJ_CONAFFINITY}" solref="{solref}" '
        f'solimp="{solimp}" rgba="0.9 0.55 0.2 1"/>'
    )


Axis = tuple[float, float, float]


def wall_xml(o: ObjectSpec, friction: float, walls: Mapping[str, Axis]) -> str:
    """A giving wall: where each sensed pad meets the object, a plate on a slide along the
    wall's inward normal (walls: the axis in the object's frame, sim.caps.touch_places),
    sprung by the wall's stiffness and damped at WALL_DAMPING_RATIO. Each plate is the
    object's own cylinder (the same surface, so the pad meets the wall's curvature), meets
    only its own pad (the pads carry WALL_CONAFFINITY; the others and the rigid body are
    excluded, wall_excludes_xml), and does not show (group 3). Pressed in: positive."""
    assert o.wall is not None
    k = o.wall.stiffness_n_per_m
    c = 2.0 * WALL_DAMPING_RATIO * math.sqrt(k * WALL_MASS_KG)
    size = " ".join(f"{x:.6g}" for x in o.size_m)
    solref, solimp = f"{RIGID_CONTACT_S:.6g} 1", f"0.95 0.99 {RIGID_CONTACT_DEPTH_M:.6g}"
    out = []
    for f, axis in walls.items():
        out.append(
            f"""
      <body name="wall_{f}">
        <inertial pos="0 0 0" mass="{WALL_MASS_KG:.6g}" diaginertia="1e-7 1e-7 1e-7"/>
        <joint name="wall_{f}" type="slide" axis="{_v3(axis)}" limited="false"
               stiffness="{k:.6g}" damping="{c:.6g}"/>
        <geom name="wall_{f}_geom" type="{o.shape}" size="{size}" mass="0"
              friction="{friction:.6g} 0.005 0.0001" condim="4" priority="2" contype="0"
              conaffinity="{WALL_CONAFFINITY}" solref="{solref}" solimp="{solimp}" group="3"
              rgba="0.9 0.55 0.2 0.3"/>
      </body>"""
        )
    return "".join(out)


def wall_excludes_xml(walls: Mapping[str, Axis]) -> str:
    """Each sensed pad meets its own plate only: not the object's rigid body, not the
    other plates."""
    pairs = [("object", f"{f}_cap") for f in walls]
    pairs += [(f"wall_{g}", f"{f}_cap") for g in walls for f in SENSED if f != g]
    lines = "".join(f'\n    <exclude body1="{a}" body2="{b}"/>' for a, b in pairs)
    return f"<contact>{lines}\n  </contact>"


# A soft object's skin (sim.objects.Skin): under each sensed pad a SKIN_TILES x SKIN_TILES
# bed of SKIN_TILE_M tiles on the surface, each on a slide along its inward normal sprung at
# E / h times its area, damped at WALL_DAMPING_RATIO, stopped at the skin's depth.
SKIN_TILES = 5
SKIN_TILE_M = declare(
    "object.skin_tile",
    0.004,
    "m",
    assumed(
        "the skin's resolution: 4 mm tiles, 5 x 5 under each pad (20 mm, wider than the "
        "pad's contact at the skin's depth), a quarter of a fingertip's width"
    ),
    uses=Uses(("octopus", "sponge"), when=("skin",)),
)
SKIN_TILE_MASS_KG = 5e-5  # foam a tile carries, and armature: omega dt about 0.3 at 20 N/m
SKIN_CONTACTS = 2 * SKIN_TILES * SKIN_TILES  # a box tile meets a capsule at up to 2 points
SkinPlace = tuple[tuple[float, float, float], tuple[float, float, float]]


def skin_tiles(o: ObjectSpec, place: SkinPlace) -> list[tuple[Axis, Axis]]:
    """The tiles of one pad's patch: (centre on the surface, outward normal), object frame.
    place: where the pad meets the surface and the outward normal there."""
    (p, n), s = place, SKIN_TILE_M
    e1 = vec3.unit(vec3.cross(n, (0.0, 0.0, 1.0)) if abs(n[2]) < 0.9 else (1.0, 0.0, 0.0))
    e2 = vec3.cross(n, e1)
    half = 0.5 * (SKIN_TILES - 1)
    out: list[tuple[Axis, Axis]] = []
    for i in range(SKIN_TILES):
        for j in range(SKIN_TILES):
            u, v = (i - half) * s, (j - half) * s
            q = vec3.add(p, vec3.add(vec3.scale(e1, u), vec3.scale(e2, v)))
            if o.shape == "sphere":  # onto the sphere, its normal radial
                normal = vec3.unit(q)
                out.append((vec3.scale(normal, o.size_m[0]), normal))
            elif o.shape == "box":  # on the face, inside its edges
                edge = [o.size_m[k] - 0.5 * s + 1e-9 for k in range(3)]
                if all(abs(q[k]) <= edge[k] for k in range(3) if not n[k]):
                    out.append((q, n))
            else:
                raise SceneError(f"object {o.name!r}: a skin on a {o.shape} is not built")
    return out


def skin_xml(o: ObjectSpec, friction: float, skins: Mapping[str, SkinPlace]) -> str:
    """Each sensed pad's tiles (skin_tiles) as bodies of the object; they meet only the pads
    (WALL_CONAFFINITY, the rigid body excluded from the pads: skin_excludes_xml)."""
    assert o.skin is not None
    s = SKIN_TILE_M
    k = o.skin.stiffness_n_per_m3 * s * s
    c = 2.0 * WALL_DAMPING_RATIO * math.sqrt(k * SKIN_TILE_MASS_KG)
    solref, solimp = f"{RIGID_CONTACT_S:.6g} 1", f"0.95 0.99 {RIGID_CONTACT_DEPTH_M:.6g}"
    out = []
    for f, place in skins.items():
        for i, (q, n) in enumerate(skin_tiles(o, place)):
            out.append(
                f"""
      <body name="skin_{f}_{i}" pos="{_v3(q)}" zaxis="{_v3(n)}">
        <inertial pos="0 0 0" mass="{SKIN_TILE_MASS_KG:.6g}" diaginertia="1e-9 1e-9 1e-9"/>
        <joint name="skin_{f}_{i}" type="slide" axis="0 0 -1" range="0 {o.skin.depth_m:.6g}"
               stiffness="{k:.6g}" damping="{c:.6g}"/>
        <geom type="box" size="{0.5 * s:.6g} {0.5 * s:.6g} {0.25 * s:.6g}"
              pos="0 0 {-0.25 * s:.6g}" mass="0" friction="{friction:.6g} 0.005 0.0001"
              condim="4" priority="2" contype="0" conaffinity="{WALL_CONAFFINITY}"
              solref="{solref}" solimp="{solimp}" rgba="0.9 0.55 0.2 1"/>
      </body>"""
            )
    return "".join(out)


def skin_excludes_xml(skins: Mapping[str, SkinPlace]) -> str:
    """The sensed pads meet the skin's tiles, not the rigid body under them."""
    lines = "".join(f'\n    <exclude body1="object" body2="{f}_cap"/>' for f in skins)
    return f"<contact>{lines}\n  </contact>"


def _v3(v: tuple[float, float, float]) -> str:
    return " ".join(f"{x:.6g}" for x in v)
