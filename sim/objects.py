"""The objects of the four papers, as primitives with their sizes, masses and friction."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.core.register import Source, Uses, assumed, declare, paper


@dataclass(frozen=True)
class Wall:
    """A thin wall that gives under a fingertip (a plastic cup's): where each sensed pad
    meets it, the wall is a sprung, damped plate on a slide along the inward normal
    (sim.surfaces), and the object is crushed when any plate is pressed in past
    crush_deflection_m, not by a force.

    Attributes:
        stiffness_n_per_m: the wall's lateral stiffness under one fingertip, N/m.
        crush_deflection_m: the inward deflection past which it creases, m.
    """

    stiffness_n_per_m: float
    crush_deflection_m: float


@dataclass(frozen=True)
class Skin:
    """A soft object's surface where the sensed pads meet it, as a bed of small tiles each on
    its own sprung slide along the surface's inward normal (a Winkler foundation: every
    patch of foam gives under its own load, E / h per unit area), so the contact patch
    grows with the force as more tiles are pressed (sim.surfaces.skin_xml).

    Attributes:
        modulus_pa: the foam's or stuffing's compressive modulus E, Pa.
        depth_m: the depth h of soft material under the surface, the most a tile gives, m.
    """

    modulus_pa: float
    depth_m: float

    @property
    def stiffness_n_per_m3(self) -> float:
        """The foundation's stiffness per unit area, E / h, N/m^3."""
        return self.modulus_pa / self.depth_m


@dataclass(frozen=True)
class ObjectSpec:
    """A graspable object.

    Attributes:
        name: catalogue name, as on the command line.
        shape: MuJoCo primitive: cylinder (size radius, half-height), sphere (radius),
            ellipsoid (three semi-axes) or box (three half sizes); the long axis is vertical.
        size_m: primitive size, m.
        mass_kg: mass, kg.
        friction: sliding friction coefficient against the silicone fingertip caps.
        crush_force_n: normal force at one contact that breaks or crushes it, N (None: sturdy).
        source: which paper the object comes from.
        compliance: a soft object's give, (time constant s, depth m): its contacts yield over
            that depth (MuJoCo solimp width) with that time constant (solref) instead of the
            rigid objects' 4 ms over 1 mm, so a fingertip sinks in millimetres under a few
            newtons, as into a sponge or a plush toy. None: rigid. A compliant contact, not a
            deforming mesh: the shape keeps its size, the contact patch does not spread.
        placed_like: a pinch of it is placed with its axis where that object's pinch is
            planned, each finger closing on it until it touches (sim.planner.plan_placed);
            None: where its own pinch opposes best.
        wall: a cylinder's wall that gives (Wall); None: rigid.
        skin: a soft object's deforming surface under the pads (Skin), used where a scene's
            soft_model is "skin"; otherwise its contacts are the compliant ones above.
    """

    name: str
    shape: str
    size_m: tuple[float, ...]
    mass_kg: float
    friction: float
    crush_force_n: float | None
    source: str
    compliance: tuple[float, float] | None = None
    placed_like: str | None = None
    wall: Wall | None = None
    skin: Skin | None = None

    def __post_init__(self) -> None:
        if self.wall is not None and self.shape != "cylinder":
            raise TypeError(f"object {self.name!r}: only a cylinder's wall can give")

    @property
    def rolls(self) -> bool:
        """Round objects get condim 6 (rolling friction), as DESIGN.md says."""
        return self.shape in ("sphere", "ellipsoid")

    def half_extent(self, axis: int) -> float:
        """Half size along a world axis (0 x, 1 y, 2 z) in the upright pose."""
        if self.shape == "cylinder":
            return self.size_m[1] if axis == 2 else self.size_m[0]
        if self.shape == "sphere":
            return self.size_m[0]
        return self.size_m[axis]


# The cup's wall (seed 000 says "a plastic cup", no thickness or stiffness): declared as a
# range and scanned (seed000-table6-sensitivity, seed000-table3).
CUP_WALL_STIFFNESS = declare(
    "object.cup.wall_stiffness",
    500.0,
    "N/m",
    assumed(
        "not given; a thin polypropylene drinking cup gives 0.2-1 N/mm under a fingertip "
        "halfway up its wall; the middle of it"
    ),
    uses=Uses(("cup",), field="wall_stiffness_n_per_m"),
    scan=(200.0, 500.0, 1000.0),
)
CUP_CRUSH_DEFLECTION = declare(
    "object.cup.crush_deflection",
    0.010,
    "m",
    assumed(
        "not given; a thin cup's wall creases when pressed in past about 10 mm, over a "
        "quarter of its 35 mm radius"
    ),
    uses=Uses(("cup",), field="crush_deflection_m"),
    scan=(0.006, 0.010, 0.015),
)
# The soft objects' foam and stuffing (seed 001 names a plush octopus and a sponge, nothing
# of their material): each modulus with its depth gives about the give the compliant contacts
# have, 12-15 mm under 3 N over a fingertip's 1 cm^2 (E / h A).
OCTOPUS_SKIN_MODULUS = declare(
    "object.octopus.skin_modulus",
    25e3,
    "Pa",
    assumed(
        "not given; polyester stuffing in a plush toy, 10-50 kPa; with 12 mm of it a "
        "fingertip's 1 cm^2 gives about 14 mm under 3 N, the compliant contact's give"
    ),
    uses=Uses(("octopus",), when=("skin",)),
)
SPONGE_SKIN_MODULUS = declare(
    "object.sponge.skin_modulus",
    30e3,
    "Pa",
    assumed(
        "not given; a kitchen sponge's polyurethane foam, 20-60 kPa; over its 15 mm half "
        "thickness a fingertip's 1 cm^2 gives about 15 mm under 3 N"
    ),
    uses=Uses(("sponge",), when=("skin",)),
)
OBJECTS: dict[str, ObjectSpec] = {
    o.name: o
    for o in (
        # Seed 000: plastic cup 7 cm, 50 g; highlighter 10 g; egg 60 g; cylinders 8, 3.4, 2 cm.
        ObjectSpec(
            "cup",
            "cylinder",
            (0.035, 0.045),
            0.050,
            0.6,
            None,
            "seed 000",
            wall=Wall(CUP_WALL_STIFFNESS, CUP_CRUSH_DEFLECTION),
        ),
        ObjectSpec("highlighter", "cylinder", (0.0085, 0.060), 0.010, 0.5, None, "seed 000"),
        ObjectSpec("egg", "ellipsoid", (0.021, 0.021, 0.028), 0.060, 0.45, 25.0, "seed 000"),
        ObjectSpec(
            "cylinder80",
            "cylinder",
            (0.040, 0.050),
            0.120,
            0.6,
            None,
            "seed 000",
            placed_like="cup",
        ),
        ObjectSpec(
            "cylinder34",
            "cylinder",
            (0.017, 0.050),
            0.060,
            0.6,
            None,
            "seed 000",
            placed_like="cup",
        ),
        ObjectSpec(
            "cylinder20",
            "cylinder",
            (0.010, 0.050),
            0.030,
            0.6,
            None,
            "seed 000",
            placed_like="cup",
        ),
        # Seed 001 (slippery tennis ball and bottle), seeds 002/003 (orange-sized sphere).
        ObjectSpec("tennis-ball", "sphere", (0.0335,), 0.058, 0.55, None, "seed 001"),
        ObjectSpec("bottle", "cylinder", (0.032, 0.090), 0.200, 0.4, None, "seed 001"),
        ObjectSpec("orange", "sphere", (0.0425,), 0.150, 0.6, None, "seeds 002, 003"),
        # Seed 002 sec. VII-D: "one week later ... it had shrunk slightly".
        ObjectSpec("orange-shrunk", "sphere", (0.040,), 0.140, 0.6, None, "seed 002"),
        # Seed 002 sec. VII-E: a book, "grasped primarily by thumb motion".
        ObjectSpec("book", "box", (0.012, 0.045, 0.075), 0.20, 0.5, None, "seed 002"),
        # Seed 001's soft objects (Table I): a plush octopus and a sponge, as compliant bodies.
        ObjectSpec(
            "octopus",
            "sphere",
            (0.035,),
            0.050,
            0.8,
            None,
            "seed 001",
            (0.02, 0.012),
            skin=Skin(OCTOPUS_SKIN_MODULUS, 0.012),
        ),
        ObjectSpec(
            "sponge",
            "box",
            (0.015, 0.025, 0.04),
            0.015,
            0.9,
            None,
            "seed 001",
            (0.03, 0.015),
            skin=Skin(SPONGE_SKIN_MODULUS, 0.015),
        ),
    )
}

GRASPS = ("bi", "tri", "power")


# Where each object's numbers come from (the register, core.register): size, mass,
# friction, and where set the crush force and the compliance. Every catalogue object needs
# all of its entries here, or importing this module fails.
_FRICTION = assumed("no paper gives it; silicone caps on plastic, shell or cloth, 0.4-0.9")
# Seed 000 Table 3 runs the PD on the cup's positions on every cylinder and it misses the 3.4
# and 2 cm ones: they sat where the cup had, not each where its own pinch is best.
_LIKE_CUP = assumed("seed 000 Table 3: the cup's PD positions miss the small cylinders there")
_S000_MASSES = "seed 000 sec. 'Experimental results': masses 'around 60 g (egg), 50 g (cup), 10 g'"
OBJECT_SOURCES: dict[str, dict[str, Source]] = {
    "cup": {
        "size_m": paper("seed 000 sec. 'Training results': 7 cm diameter (the height assumed)"),
        "mass_kg": paper(_S000_MASSES),
        "friction": _FRICTION,
    },
    "highlighter": {
        "size_m": assumed("not given; a common highlighter, 17 mm across, 12 cm long"),
        "mass_kg": paper(_S000_MASSES),
        "friction": _FRICTION,
    },
    "egg": {
        "size_m": assumed("not given; a hen's egg, 42 x 56 mm"),
        "mass_kg": paper(_S000_MASSES),
        "friction": _FRICTION,
        "crush_force_n": assumed("a hen's egg cracks at about 25-30 N between two small pads"),
    },
    "cylinder80": {
        "placed_like": _LIKE_CUP,
        "size_m": paper("seed 000 sec. 'Experimental results': 8 cm diameter (height assumed)"),
        "mass_kg": assumed("not given; a 10 cm plastic cylinder"),
        "friction": _FRICTION,
    },
    "cylinder34": {
        "placed_like": _LIKE_CUP,
        "size_m": paper("seed 000: 3.4 cm diameter (height assumed)"),
        "mass_kg": assumed("not given; a 10 cm plastic cylinder"),
        "friction": _FRICTION,
    },
    "cylinder20": {
        "placed_like": _LIKE_CUP,
        "size_m": paper("seed 000: 2 cm diameter (height assumed)"),
        "mass_kg": assumed("not given; a 10 cm plastic cylinder"),
        "friction": _FRICTION,
    },
    "tennis-ball": {
        "size_m": assumed("not given; the ITF's 67 mm ball"),
        "mass_kg": assumed("not given; the ITF's 58 g ball"),
        "friction": _FRICTION,
    },
    "bottle": {
        "size_m": assumed("not given by seed 001 or 002; a half-litre bottle"),
        "mass_kg": assumed("not given; a half-full half-litre bottle"),
        "friction": assumed("not given; seed 001 calls it slippery: the catalogue's lowest"),
    },
    "orange": {
        "size_m": paper("seed 002 sec. VII-D: a sphere of 85 mm diameter"),
        "mass_kg": assumed("not given; an 85 mm orange"),
        "friction": _FRICTION,
    },
    "orange-shrunk": {
        "size_m": assumed("seed 002 says 'shrunk slightly': 80 mm, 6 % under the 85 mm orange"),
        "mass_kg": assumed("the orange's 150 g less a week's water"),
        "friction": _FRICTION,
    },
    "book": {
        "size_m": assumed(
            "not given; a pocket book 24 x 90 x 150 mm (A6's page), about the widest this "
            "hand's pinch plans around"
        ),
        "mass_kg": assumed("not given; a 200 g pocket book"),
        "friction": assumed("not given; paper on silicone, 0.5"),
    },
    "octopus": {
        "size_m": assumed("not given; a palm-sized plush toy"),
        "mass_kg": assumed("not given; a plush toy"),
        "friction": assumed("not given; cloth on silicone grips well"),
        "compliance": assumed("not given; a plush toy gives about 12 mm under a few newtons"),
        "skin_depth": assumed("not given; 12 mm of stuffing over a plush toy's seams"),
    },
    "sponge": {
        "size_m": assumed("not given; a kitchen sponge"),
        "mass_kg": assumed("not given; a kitchen sponge"),
        "friction": assumed("not given; foam on silicone grips well"),
        "compliance": assumed("not given; foam gives about 15 mm under a few newtons"),
        "skin_depth": assumed("not given; the sponge's half thickness, 15 mm of foam"),
    },
}
# Each wall plate's moving mass and damping (sim.surfaces.wall_xml).
WALL_MASS_KG = declare(
    "object.wall_mass",
    0.002,
    "kg",
    assumed(
        "about 0.5 g of a 0.5 mm polypropylene wall under a fingertip, and armature: MuJoCo "
        "integrates joint springs explicitly, and 2 g keeps omega dt at 0.35 at 1 N/mm"
    ),
    uses=Uses(("cup",)),
)
WALL_DAMPING_RATIO = declare(
    "object.wall_damping_ratio",
    0.5,
    "",
    assumed("not given; a plastic wall's dent settles in a few cycles"),
    uses=Uses(("cup",)),
)
_UNITS = {"size_m": "m", "mass_kg": "kg", "friction": "", "crush_force_n": "N"}
_UNITS["compliance"] = "s, m"
_UNITS["placed_like"] = "object"
_UNITS["skin_depth"] = "m"


def _declare_objects() -> None:
    """Each object's values into the register; an object without a source for one of them
    (or a source for a value it has not) is refused here, at import."""
    for name, o in OBJECTS.items():
        sources = OBJECT_SOURCES.get(name, {})
        for key, unit in _UNITS.items():
            value = o.skin.depth_m if key == "skin_depth" and o.skin else getattr(o, key, None)
            if value is None:
                if key in sources:
                    raise TypeError(f"object {name!r}: a source for {key}, which it has not")
                continue
            when = ("skin",) if key == "skin_depth" else ()  # only scenes built with it
            uses = Uses((name,), when=when)
            declare(f"object.{name}.{key}", value, unit, sources.get(key), uses=uses)


_declare_objects()
