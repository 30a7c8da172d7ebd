"""Trial-to-trial variability from named physical sources, one set of values for every trial.

A real trial differs from the last: the object is put into the hand a little off, its
friction and mass are not the catalogue's, the arm's probe meets it a little elsewhere, the
FSRs' calibrations are off by their fit's scatter and drift, and the operator starts the arm
when the forces look steady. Each source
is a field of Variability with its magnitude and reason; `grasplab trial --variability none`
turns them all off. The same values serve every experiment: nothing is tuned per table cell.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from grasplab.core.params import ParamInfo, param, param_infos
from grasplab.core.register import Uses, assumed, declare
from grasplab.sim.sensors import TABLE1_RMSE_V

LEVELS = ("none", "default")


@dataclass(frozen=True)
class Variability:
    """Magnitudes of the trial-to-trial sources (each drawn uniformly in [-x, x] unless its
    doc says otherwise)."""

    placement_mm: float = param(
        2.0,
        lo=0.0,
        hi=20.0,
        unit="mm",
        doc="where the object sits in the hand, per axis: an object handed into an open "
        "prosthetic hand lands within a few millimetres of where the grasp was planned",
        label="object placement spread",
    )
    yaw_deg: float = param(
        10.0,
        lo=0.0,
        hi=180.0,
        unit="deg",
        doc="turn of the object about the vertical (no effect on the round catalogue objects, "
        "kept for those that are not)",
        label="object yaw spread",
    )
    tilt_deg: float = param(
        3.0,
        lo=0.0,
        hi=30.0,
        unit="deg",
        doc="tilt of the object's axis away from the vertical as it is put into the hand",
        label="object tilt spread",
    )
    friction_rel: float = param(
        0.15,
        lo=0.0,
        hi=0.9,
        unit="",
        doc="relative spread of the friction coefficient: silicone on plastic or shell "
        "changes with cleanliness and humidity by 10-20 % between trials",
        label="relative friction spread",
    )
    mass_rel: float = param(
        0.05,
        lo=0.0,
        hi=0.5,
        unit="",
        doc="relative spread of the mass: seed 000 gives masses as 'around' 60, 50 and 10 g",
        label="relative mass spread",
    )
    probe_offset_mm: float = param(
        3.0,
        lo=0.0,
        hi=20.0,
        unit="mm",
        doc="where the probe lands on the object's face, across the push, per axis: the arm "
        "was positioned by hand against an object held by a compliant grasp",
        label="probe landing spread",
    )
    probe_angle_deg: float = param(
        5.0,
        lo=0.0,
        hi=45.0,
        unit="deg",
        doc="deviation of the push direction from the nominal one, per cross axis",
        label="probe direction spread",
    )
    fsr_error: float = param(
        1.0,
        lo=0.0,
        hi=5.0,
        unit="x Table 1 RMSE",
        doc="each FSR's calibration error in a trial, a voltage offset with the RMS of seed 000 "
        "Table 1's fit (0.0438, 0.0446, 0.0575 V) times this: the fingertip-sensor-cap "
        "structure scatters that much about eq. 11, and the controller's calibration does "
        "not know where it sits",
        label="FSR calibration error",
    )
    fsr_drift_v_per_s: float = param(
        0.0005,
        lo=0.0,
        hi=0.05,
        unit="V/s",
        doc="drift of each FSR offset during the trial (FSR creep under load, temperature)",
        label="FSR drift spread",
    )
    onset_s: float = param(
        0.3,
        lo=0.0,
        hi=5.0,
        unit="s",
        doc="delay of each push after its nominal time, drawn in [0, x]: the arm was started "
        "by hand 'as soon as the forces reached a steady state'",
        label="push onset delay",
    )


_PUSH = ("probe_offset_mm", "probe_angle_deg", "onset_s")  # the probe's sources
for _info in param_infos(Variability):  # each source's magnitude, with its reason
    _when = ("variability", "push") if _info.name in _PUSH else ("variability",)
    _uses = Uses(kinds=("trials",), when=_when)  # a learning rollout varies nothing
    declare(f"variability.{_info.name}", _info.default, _info.unit, assumed(_info.doc), uses=_uses)

NONE = Variability(**{i.name: 0.0 for i in param_infos(Variability)})
DEFAULT = Variability()


def variability(level: str) -> Variability:
    """The magnitudes of a named level (none or default)."""
    return NONE if level == "none" else DEFAULT


def sources() -> tuple[ParamInfo, ...]:
    """Every source with its magnitude, unit and reason (for the README and `--help`)."""
    return param_infos(Variability)


@dataclass(frozen=True)
class Draw:
    """One trial's values of every source."""

    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0
    tilt_deg: float = 0.0
    friction_scale: float = 1.0
    mass_scale: float = 1.0
    fsr_offset_v: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fsr_drift_v_per_s: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def to_dict(self) -> dict[str, object]:
        return dataclasses.asdict(self)


def draw(v: Variability, rng: np.random.Generator) -> Draw:
    """The trial's scene and sensor values; always the same number of draws from rng, so
    that the later draws (the pushes) do not depend on the magnitudes."""

    def sym(x: float, n: int) -> list[float]:
        return [float(u) * x for u in rng.uniform(-1.0, 1.0, n)]

    place = sym(v.placement_mm * 1e-3, 3)
    yaw, tilt = sym(v.yaw_deg, 1)[0], sym(v.tilt_deg, 1)[0]
    friction, mass = sym(v.friction_rel, 1)[0], sym(v.mass_rel, 1)[0]
    # Uniform in [-x, x] has an RMS of x / sqrt(3): x = sqrt(3) RMSE reproduces Table 1's.
    unit = sym(math.sqrt(3.0) * v.fsr_error, 3)
    offset = [u * rmse for u, rmse in zip(unit, TABLE1_RMSE_V, strict=True)]
    drift = sym(v.fsr_drift_v_per_s, 3)
    return Draw(
        offset_m=(place[0], place[1], place[2]),
        yaw_deg=yaw,
        tilt_deg=tilt,
        friction_scale=1.0 + friction,
        mass_scale=1.0 + mass,
        fsr_offset_v=(offset[0], offset[1], offset[2]),
        fsr_drift_v_per_s=(drift[0], drift[1], drift[2]),
    )


PushDraw = tuple[float, tuple[float, float], tuple[float, float]]


def push_draw(v: Variability, rng: np.random.Generator) -> PushDraw:
    """One push's onset delay (s), landing offset across the push (m) and direction tilt
    (rad, two cross axes)."""
    delay = float(rng.uniform(0.0, 1.0)) * v.onset_s
    off = [float(u) * v.probe_offset_mm * 1e-3 for u in rng.uniform(-1.0, 1.0, 2)]
    tilt = [math.radians(float(u) * v.probe_angle_deg) for u in rng.uniform(-1.0, 1.0, 2)]
    return delay, (off[0], off[1]), (tilt[0], tilt[1])


# Seed 001 sec. III-C: "when an object is randomly grasped, the finger might end up in a
# configuration that is close to the joint bounds, or in which contact between the object and
# the fingertips is close to the borders of the fingertip"; its GMM's re-grasp is what
# corrects that, and "the same series of hand starting poses was used for both methods". A
# random start grasp (TrialSpec.start_grasp "random") turns the thumb's A/A reference and
# shifts the object along the fingers (its position angle alpha_o, and where along the pads
# the contacts land) and across the pads (toward their border), each uniform in [-x, x]. The
# draws come from the trial's seed on a stream of their own (START_STREAM): the same seed
# gives the same start under any law, and every other source keeps its draws.
START_GRASPS = ("planned", "random")
START_STREAM = 3
START_THUMB_AA_DEG = declare(
    "start.thumb_aa",
    15.0,
    "deg",
    assumed(
        "seed 001 gives no range for its random grasps; a fifth of the thumb A/A's 70 deg "
        "travel either way, which reaches its bound from the pinches' planned rotations"
    ),
    uses=Uses(field="start_thumb_aa_deg", when=("random-start",)),
    scan=(5.0, 15.0, 25.0),
)
START_ALONG_MM = declare(
    "start.along_fingers",
    8.0,
    "mm",
    assumed(
        "not given; a quarter of the distal pad's 32 mm length either way, the object handed "
        "toward the fingertips or toward the palm"
    ),
    uses=Uses(field="start_along_mm", when=("random-start",)),
    scan=(4.0, 8.0, 12.0),
)
START_ACROSS_MM = declare(
    "start.across_pads",
    6.0,
    "mm",
    assumed("not given; up to the pads' border: their 8 mm half-width less a 2 mm contact patch"),
    uses=Uses(field="start_across_mm", when=("random-start",)),
    scan=(3.0, 6.0, 8.0),
)


@dataclass(frozen=True)
class StartDraw:
    """A random start grasp's values (zero: the planned grasp).

    Attributes:
        thumb_aa_rad: added to the thumb A/A reference (clipped to its range).
        offset_m: the object's shift, world frame: x along the fingers, z across the pads
            (the hand lies on its side: the palm's y axis is the world's vertical).
    """

    thumb_aa_rad: float = 0.0
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)


def start_draw(seed: int, thumb_aa_deg: float, along_mm: float, across_mm: float) -> StartDraw:
    """The random start grasp of a trial's seed, at these magnitudes."""
    u = np.random.default_rng([seed, START_STREAM]).uniform(-1.0, 1.0, 3)
    return StartDraw(
        thumb_aa_rad=math.radians(float(u[0]) * thumb_aa_deg),
        offset_m=(float(u[1]) * along_mm * 1e-3, 0.0, float(u[2]) * across_mm * 1e-3),
    )
