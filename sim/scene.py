"""A scene: the hand, one object held by a weld until the grasp forms, the probe and a table.

Physics settings are those DESIGN.md measured to hold a friction grasp: 0.5 ms step,
implicitfast, elliptic cones with impratio 10-100, condim 4 pads with priority, solref 0.004.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from grasplab.core.register import Uses, assumed, declare
from grasplab.sim import vec3
from grasplab.sim.hand import (
    FINGER_NAMES,
    SENSED,
    WALL_CONAFFINITY,
    HandParams,
    Place,
    hand_actuators_xml,
    hand_body_xml,
    hand_tendons_xml,
)
from grasplab.sim.objects import (
    GRASPS,
    OBJECTS,
    WALL_DAMPING_RATIO,
    WALL_MASS_KG,
    ObjectSpec,
    Wall,
)
from grasplab.sim.perturb import ProbeArm
from grasplab.sim.sensors import FORCE_SENSORS, LINK_CONTACTS

HAND_POS_M = (0.0, 0.0, 0.30)
# The hand on its side: palm frame y is world up, the palm faces world +y.
HAND_QUAT = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)
OBJ_CONTYPE, OBJ_CONAFFINITY = 2, 1 | 4 | 8
FLOOR_CONTYPE, PROBE_CONTYPE = 4, 8  # the support shares the floor's bits
STARTS = ("weld", "support", "free", "fixed")
FREE_AWAY_M = (0.25, 0.25, 0.0)  # "free": where the object waits, from its planned place
SUPPORT_HALF_M = (0.03, 0.03, 0.01)  # the support's box, half sizes, m
SUPPORT_FRICTION = 0.5
PROBE_RADIUS_M = 0.003
PROBE_PARK_M = (0.3, 0.3, 0.05)  # where the probe waits between pushes, away from the hand
PROBE_JOINTS = ("probe_x", "probe_y", "probe_z")  # the tool's slides; z along its shaft
# Fingers in contact with the object for each grasp (seed 000 Figure 8; power: all).
GRASP_FINGERS = {
    "bi": ("thumb", "index"),
    "tri": ("thumb", "index", "middle"),
    "power": FINGER_NAMES,
}


class SceneError(ValueError):
    """A scene that cannot be built: unknown names, or a grasp the hand cannot reach."""


# How a soft object gives (SceneConfig.soft_model).
SOFT_MODELS = ("contact", "skin")


@dataclass(frozen=True)
class SceneConfig:
    """What to build. Friction and placement offsets let seeded trials vary like real ones.

    Attributes:
        object_name: a key of sim.objects.OBJECTS.
        grasp: bi, tri or power.
        hand: hand parameters.
        impratio: friction cone impedance ratio (DESIGN.md: creep scales with 1/impratio).
        friction_scale: multiplies the object's friction coefficient.
        offset_m: shift of the object's planned position, m (trial-to-trial placement).
        yaw_deg: turn of the object about the vertical, deg (trial-to-trial placement).
        tilt_deg: tilt of the object about the world x axis, deg (placement).
        mass_scale: multiplies the object's mass (its tolerance).
        start: "weld": the scene holds the object where it is placed until the grasp has
            formed; "support": it rests on a support there, free to be pushed by the closing
            fingers, and the support drops away when the grasp has formed, so a grasp can
            fail to form (seed 002's position-accuracy grid); "free": it stays on its support
            FREE_AWAY_M from its planned place, out of reach, so the hand moves in free space
            (seed 003 Fig. 5).
        noslip_iterations: 0 by default; 2-3 for the optional no-creep mode.
        probe: the arm that carries the probe (its Cartesian stiffness and force limit).
        wall: the object's wall in place of the catalogue's, for a scan (objects without
            one ignore it).
        force_sensor: what the laws' fingertip forces are read from (sim.sensors.
            FORCE_SENSORS): the FSRs, a force sensor at each sensed finger's base ("base-ft",
            seed 003's HIT hand), or the sum of each sensed finger's contact forces over all
            its links ("links", seed 002's KTHand); only their scenes carry their sensors.
        soft_model: how a soft object (one with a Skin) gives: "contact", compliant contacts
            on its rigid shape (the patch does not spread), or "skin", a bed of sprung tiles
            where each sensed pad meets it (the patch grows with the force); rigid objects
            ignore it.
    """

    object_name: str = "cup"
    grasp: str = "tri"
    hand: HandParams = field(default_factory=HandParams)
    impratio: float = 100.0
    friction_scale: float = 1.0
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0
    tilt_deg: float = 0.0
    mass_scale: float = 1.0
    start: str = "weld"
    noslip_iterations: int = 0
    probe: ProbeArm = field(default_factory=ProbeArm)
    wall: Wall | None = None
    force_sensor: str = "fsr"
    soft_model: str = "contact"

    def __post_init__(self) -> None:
        if self.soft_model not in SOFT_MODELS:
            raise SceneError(
                f"soft_model: unknown {self.soft_model!r}; allowed: {', '.join(SOFT_MODELS)}"
            )
        if self.start not in STARTS:
            raise SceneError(f"start: unknown {self.start!r}; allowed: {', '.join(STARTS)}")
        if self.object_name not in OBJECTS:
            raise SceneError(
                f"object: unknown name {self.object_name!r}; allowed: {', '.join(OBJECTS)}"
            )
        if self.force_sensor not in FORCE_SENSORS:
            raise SceneError(
                f"force_sensor: unknown {self.force_sensor!r}; allowed: {', '.join(FORCE_SENSORS)}"
            )
        if self.grasp not in GRASPS:
            raise SceneError(f"grasp: unknown name {self.grasp!r}; allowed: {', '.join(GRASPS)}")

    @property
    def obj(self) -> ObjectSpec:
        o = OBJECTS[self.object_name]
        if self.wall is None or o.wall is None:
            return o
        return dataclasses.replace(o, wall=self.wall)


@dataclass(frozen=True)
class GraspPlan:
    """Where the object sits in the palm frame and how the thumb is turned for the grasp."""

    object_pos_palm_m: tuple[float, float, float]
    thumb_aa_rad: float
    fingers: tuple[str, ...]
    finger_curl_rad: float = 0.0
    """Index and middle MCP angle where the pads touch (PIP = c * MCP), rad."""
    thumb_curl_rad: float = 0.0
    """Thumb MCP angle where its pad touches (IP = c * MCP), rad."""
    ring_curl_rad: float = 0.0
    """Ring and little MCP angle where they touch (power grasp only), rad."""
    finger_pip_rad: float | None = None
    """Index and middle PIP angle of the wrapped finger (power grasp: the proximal phalanx
    stopped on the object, the tendon curls the distal one on until its pad touches); None:
    on the free path, c * MCP."""
    thumb_pip_rad: float | None = None
    ring_pip_rad: float | None = None
    contact_u: tuple[float, float] = (0.7, 0.7)
    """Where thumb and finger pads touch: fraction along the distal pad, beyond 1 round
    the tip's cap (see _pad_points)."""
    opposition_deg: float = 180.0
    """Angle between the thumb's and the index's pad normals (180: antipodal), deg."""


def _v4(q: tuple[float, float, float, float]) -> str:
    return " ".join(f"{c:.8g}" for c in q)


def _placement_quat(yaw_deg: float, tilt_deg: float) -> tuple[float, float, float, float]:
    """The object's orientation: turned yaw about the vertical, then tilted about world x."""
    y, t = math.radians(yaw_deg) / 2.0, math.radians(tilt_deg) / 2.0
    # q_tilt (about x) * q_yaw (about z), wxyz.
    cy, sy, ct, st = math.cos(y), math.sin(y), math.cos(t), math.sin(t)
    return (ct * cy, st * cy, -st * sy, ct * sy)


def _lowest_point_m(o: ObjectSpec, tilt_deg: float) -> float:
    """How far below its centre the object reaches when tilted about a horizontal axis."""
    t = math.radians(tilt_deg)
    if o.shape == "sphere":
        return o.size_m[0]
    if o.shape == "cylinder":
        r, h = o.size_m[0], o.size_m[1]
        return h * math.cos(t) + r * abs(math.sin(t))
    if o.shape == "box":
        return o.size_m[2] * math.cos(t) + o.size_m[1] * abs(math.sin(t))
    a, c = o.size_m[1], o.size_m[2]  # ellipsoid semi-axes across (y) and along (z) the tilt
    return math.sqrt((c * math.cos(t)) ** 2 + (a * math.sin(t)) ** 2)


def slider_refs_m(plan: GraspPlan, hand: HandParams) -> tuple[float, float, float, float]:
    """Slider positions of index, middle, thumb and ring/little at the plan's touch pose:
    seed 000 eq. 9 behind the tendon's slack, x_s = slack + r1 q1 + r2 q2 (q2 = c q1 unless
    the plan wraps the finger); 0 for a finger the grasp leaves open."""
    finger = hand.slider_m("index", plan.finger_curl_rad, plan.finger_pip_rad)
    return (
        finger if "index" in plan.fingers else 0.0,
        finger if "middle" in plan.fingers else 0.0,
        hand.slider_m("thumb", plan.thumb_curl_rad, plan.thumb_pip_rad),
        hand.slider_m("ring", plan.ring_curl_rad, plan.ring_pip_rad)
        if "ring" in plan.fingers
        else 0.0,
    )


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
# The probe: seed 000's "thin, cylindrical probe" on a KUKA arm whose control mode is not given.
PROBE_FRICTION = declare(
    "probe.friction",
    0.2,
    "",
    assumed("not given; a smooth metal or plastic probe tip"),
    uses=Uses(when=("push",)),
)
PROBE_CONTACT_S = declare(
    "probe.contact_timeconst",
    0.02,
    "s",
    assumed("the arm's stiffness is not given; MuJoCo's default, about 3 N/mm on the egg"),
    uses=Uses(when=("push",)),
)


def _object_geom_xml(o: ObjectSpec, friction: float, mass_kg: float) -> str:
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


def _wall_xml(o: ObjectSpec, friction: float, walls: Mapping[str, Axis]) -> str:
    """A giving wall: where each sensed pad meets the object, a plate on a slide along the
    wall's inward normal (walls: the axis in the object's frame, sim.caps.touch_places),
    sprung by the wall's stiffness and damped at WALL_DAMPING_RATIO. Each plate is the
    object's own cylinder (the same surface, so the pad meets the wall's curvature), meets
    only its own pad (the pads carry WALL_CONAFFINITY; the others and the rigid body are
    excluded, _wall_excludes_xml), and does not show (group 3). Pressed in: positive."""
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


def _wall_excludes_xml(walls: Mapping[str, Axis]) -> str:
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


def _skin_xml(o: ObjectSpec, friction: float, skins: Mapping[str, SkinPlace]) -> str:
    """Each sensed pad's tiles (skin_tiles) as bodies of the object; they meet only the pads
    (WALL_CONAFFINITY, the rigid body excluded from the pads: _skin_excludes_xml)."""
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


def _skin_excludes_xml(skins: Mapping[str, SkinPlace]) -> str:
    """The sensed pads meet the skin's tiles, not the rigid body under them."""
    lines = "".join(f'\n    <exclude body1="object" body2="{f}_cap"/>' for f in skins)
    return f"<contact>{lines}\n  </contact>"


def _sensors_xml(
    walls: Mapping[str, Axis] | None = None, force_sensor: str = "fsr", skin: bool = False
) -> str:
    """Ground truth for metrics, and drive states for the encoders; order matters to World."""
    lines = []
    for n in ("slider_index", "slider_middle", "slider_thumb", "thumb_aa", "slider_ring_little"):
        lines.append(f'<jointpos joint="{n}"/>')
    for n in ("slider_index", "slider_middle", "slider_thumb", "thumb_aa", "slider_ring_little"):
        lines.append(f'<jointvel joint="{n}"/>')
    # Per sensed fingertip (thumb, index, middle): contact count, force in the contact frame
    # (normal, tangential 1, tangential 2), relative velocity in the contact frame.
    for f in ("thumb", "index", "middle"):
        lines.append(
            f'<contact geom1="{f}_pad" subtree2="object" data="found force linvel" '
            f'reduce="maxforce" num="1"/>'
        )
    for f in FINGER_NAMES:
        lines.append(f'<contact subtree1="{f}_prox" subtree2="object" data="found"/>')
    lines.append('<contact geom1="palm_geom" subtree2="object" data="found"/>')
    lines.append('<contact geom1="floor" subtree2="object" data="found"/>')
    lines.append('<framepos objtype="body" objname="object" reftype="body" refname="palm"/>')
    lines.append('<framequat objtype="body" objname="object"/>')
    # Per sensed pad, for its FSR: where the contact lies and its normal (the same contact as
    # above), where the FSR's centre is, the silicone cap's three slides.
    for f in ("thumb", "index", "middle"):
        lines.append(
            f'<contact geom1="{f}_pad" subtree2="object" data="pos normal" reduce="maxforce" '
            'num="1"/>'
        )
        lines.append(f'<framepos objtype="site" objname="{f}_fsr"/>')
        for j in ("n", "t1", "t2"):
            lines.append(f'<jointpos joint="{f}_cap_{j}"/>')
    # A giving wall's plates, how far each is pressed in (objects without one have none).
    for f in walls or ():
        lines.append(f'<jointpos joint="wall_{f}"/>')
    # Last, named: the finger-base force sensors of a "base-ft" scene (World finds them).
    for f in ("thumb", "index", "middle") if force_sensor == "base-ft" else ():
        lines.append(f'<force name="{f}_base_force" site="{f}_base"/>')
    # Or the per-link tactile sums of a "links" scene: each sensed finger's contacts with the
    # object, every phalanx and its pad, the strongest LINK_CONTACTS (force in contact frame).
    links = SKIN_CONTACTS if skin else LINK_CONTACTS
    for f in ("thumb", "index", "middle") if force_sensor == "links" else ():
        lines.append(
            f'<contact name="{f}_links" subtree1="{f}_prox" subtree2="object" data="force" '
            f'reduce="maxforce" num="{links}"/>'
        )
    # And a skin's: each sensed pad's contacts with the tiles, the pad's truth their sum.
    for f in ("thumb", "index", "middle") if skin else ():
        lines.append(
            f'<contact name="{f}_skin" geom1="{f}_pad" subtree2="object" data="force" '
            f'reduce="maxforce" num="{SKIN_CONTACTS}"/>'
        )
    return "\n    ".join(lines)


def _v3(v: tuple[float, float, float]) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _probe_joints_xml() -> str:
    """The arm's tool frame: three slides along the body's own axes, which sim.world turns
    so that its z points back along each push (the shaft behind the tip)."""
    axes = ("1 0 0", "0 1 0", "0 0 1")
    joints = zip(PROBE_JOINTS, axes, strict=True)
    return "\n      ".join(f'<joint name="{n}" type="slide" axis="{a}"/>' for n, a in joints)


def _probe_actuators_xml(arm: ProbeArm) -> str:
    """The arm's Cartesian impedance on each slide (sim.perturb.ProbeArm): a spring-damper
    to the commanded point, force-limited."""
    k, d, f = arm.stiffness_n_per_m, arm.damping_ns_per_m, arm.force_limit_n
    return "\n    ".join(
        f'<position name="{n}" joint="{n}" kp="{k:.6g}" kv="{d:.6g}" forcelimited="true" '
        f'forcerange="{-f:.6g} {f:.6g}"/>'
        for n in PROBE_JOINTS
    )


def scene_xml(
    cfg: SceneConfig,
    plan: GraspPlan,
    fsr: Mapping[str, Place] | None = None,
    walls: Mapping[str, Axis] | None = None,
    skins: Mapping[str, SkinPlace] | None = None,
) -> str:
    """MJCF of the whole scene; the object starts at its planned place, welded to the palm.
    fsr: where each sensed pad's FSR sits (sim.caps.touch_places; default_place without);
    walls: where a giving wall meets each sensed pad (the same; a rigid wall without);
    skins: where each sensed pad meets a soft object's skin (the same; soft_model "skin")."""
    p = cfg.hand
    o = cfg.obj
    walls = walls if o.wall is not None and walls else None
    skins = skins if o.skin is not None and cfg.soft_model == "skin" and skins else None
    tiles = sum(len(skin_tiles(o, place)) for place in skins.values()) if skins else 0
    mass = o.mass_kg * cfg.mass_scale - (WALL_MASS_KG * len(walls) if walls else 0.0)
    mass -= SKIN_TILE_MASS_KG * tiles
    # Palm frame to world: a quarter turn about x, (x, y, z) -> (x, -z, y).
    ox, oy, oz = plan.object_pos_palm_m
    away = FREE_AWAY_M if cfg.start == "free" else (0.0, 0.0, 0.0)
    px = HAND_POS_M[0] + ox + cfg.offset_m[0] + away[0]
    py = HAND_POS_M[1] - oz + cfg.offset_m[1] + away[1]
    pz = HAND_POS_M[2] + oy + cfg.offset_m[2] + away[2]
    fr = o.friction * cfg.friction_scale
    quat = _placement_quat(cfg.yaw_deg, cfg.tilt_deg)
    sx, sy, sz = SUPPORT_HALF_M
    # The support's top meets the object's lowest point (the object may be tilted).
    support_z = pz - _lowest_point_m(o, cfg.tilt_deg) - sz
    return f"""
<mujoco model="grasplab_{o.name}_{cfg.grasp}">
  <compiler angle="radian" autolimits="true"/>
  <!-- Newton at tolerance 1e-8: the loosest at which a hold's forces converge (4 mN from
       1e-10; 1e-6 moves them 0.9 N and takes more iterations a step, not fewer); a step
       takes 2.5-2.8 iterations on average, at most 26, so the cap of 100 never binds. The
       convex collision's 35 iterations end on their tolerance: 20 give the same depths to
       2 nm, and no measurable time (the curves: app.batch.bench.convergence). -->
  <option timestep="0.0005" integrator="implicitfast" cone="elliptic" tolerance="1e-8"
          impratio="{cfg.impratio:g}" noslip_iterations="{cfg.noslip_iterations}"/>
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="0.6 0.6 0.01" contype="{FLOOR_CONTYPE}"
          conaffinity="{OBJ_CONTYPE}" rgba="0.85 0.85 0.8 1"/>
    {hand_body_xml(p, HAND_POS_M, HAND_QUAT, fsr, base_sites=cfg.force_sensor == "base-ft")}
    <body name="object" pos="{px:.6g} {py:.6g} {pz:.6g}" quat="{_v4(quat)}">
      <freejoint name="object_free"/>
      {_object_geom_xml(o, fr, mass)}{_wall_xml(o, fr, walls) if walls else ""}{
        _skin_xml(o, fr, skins) if skins else ""
    }
    </body>
    <body name="support" mocap="true" pos="{px:.6g} {py:.6g} {support_z:.6g}">
      <geom name="support_geom" type="box" size="{sx} {sy} {sz}" contype="{FLOOR_CONTYPE}"
            conaffinity="{OBJ_CONTYPE}" friction="{SUPPORT_FRICTION} 0.005 0.0001"
            rgba="0.5 0.45 0.4 1"/>
    </body>
    <body name="probe" pos="{_v3(PROBE_PARK_M)}" gravcomp="1">
      {_probe_joints_xml()}
      <geom name="probe_geom" type="capsule" fromto="0 0 0 0 0 0.08" size="{PROBE_RADIUS_M}"
            contype="{PROBE_CONTYPE}" conaffinity="{OBJ_CONTYPE}" rgba="0.2 0.4 0.9 1"
            condim="3" friction="{PROBE_FRICTION} 0.005 0.0001" priority="3"
            solref="{PROBE_CONTACT_S:.6g} 1" mass="{cfg.probe.mass_kg:.6g}"/>
    </body>
  </worldbody>
  {_wall_excludes_xml(walls) if walls else ""}{_skin_excludes_xml(skins) if skins else ""}
  <tendon>{hand_tendons_xml(p)}
  </tendon>
  <equality>
    <weld name="hold" body1="object" body2="palm" solref="0.004 1"/>
  </equality>
  <actuator>
    {hand_actuators_xml(p)}
    {_probe_actuators_xml(cfg.probe)}
  </actuator>
  <sensor>
    {_sensors_xml(walls, cfg.force_sensor, skin=bool(skins))}
  </sensor>
</mujoco>"""
