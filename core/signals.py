"""The hand's signal vocabulary, shared by the world and the laws: the degrees of actuation and
the sensed fingertips, Observation in, Command out, and the layout of the observation's buffers
that the compiled kernels read."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np

# Degrees of actuation, in the order of seed 000 Fig. 5 (oscillators N1..N5).
DOA_NAMES = ("index", "middle", "thumb_fe", "thumb_aa", "ring_little")
N_DOA = len(DOA_NAMES)
INDEX, MIDDLE, THUMB_FE, THUMB_AA, RING_LITTLE = range(N_DOA)

# Fingertips with an FSR, in the order of seed 000 Table 1.
SENSED_NAMES = ("thumb", "index", "middle")
N_SENSED = len(SENSED_NAMES)
# The flexion drive that each sensed fingertip belongs to.
SENSED_DOA = (THUMB_FE, INDEX, MIDDLE)


def _zeros(n: int) -> np.ndarray:
    return np.zeros(n)


@dataclass(frozen=True)
class HandGeometry:
    """What the hand knows of its own build, for laws that reason about the grasp's shape;
    the world fills it from its hand model (sim.hand.HandParams). Palm frame: fingers along
    +x, the palm facing -z; every proximal flexion axis is close to palm y (the thumb's
    exactly at zero A/A), so seed 001's Fig. 5 triangle is projected on the palm x-z plane.

    Attributes:
        middle_base_xz_m: A of Fig. 5, the middle finger's MCP hinge (x, z), m.
        thumb_base_xz_m: B of Fig. 5, the thumb's MCP hinge at zero A/A (x, z), m.
        pad_radius_m: radius of the thumb's, index's and middle's distal pads, m.
        tendon_slack_m: slider travel from encoder 0 before a flexion tendon is taut, m.
    """

    middle_base_xz_m: tuple[float, float] = (0.045, -0.004)
    thumb_base_xz_m: tuple[float, float] = (0.0, -0.030)
    pad_radius_m: tuple[float, float, float] = (0.0092, 0.0082, 0.0082)
    tendon_slack_m: float = 0.0


@dataclass
class Observation:
    """What the hand knows at one control tick: its own sensors plus its kinematic model.

    Drive positions are in metres for the four tendon sliders and radians for thumb A/A.
    The arrays are filled in place by the world each tick; controllers must not keep them.
    """

    time_s: float = 0.0
    drive_pos: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    drive_vel: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    # Fingertip normal force from the FSR voltage through the calibration (seed 000 eq. 11).
    force_n: np.ndarray = field(default_factory=lambda: _zeros(N_SENSED))
    # Binary slip signal of each sensed fingertip, from the slip detector.
    slip: np.ndarray = field(default_factory=lambda: np.zeros(N_SENSED, dtype=bool))
    # Slip prevention (controllers.slip.SlipLayer): e_s of seed 000 eq. 10 as an additional
    # position error per drive (laws with slip_input "position"), or as a raise of each
    # fingertip's force reference (slip_input "force"). Zero with slip prevention off.
    slip_pos_m: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    slip_force_n: np.ndarray = field(default_factory=lambda: _zeros(N_SENSED))
    # Grasp plan: drive references x_ds (seed 000 eq. 10) and desired fingertip forces.
    drive_ref: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    force_ref_n: np.ndarray = field(default_factory=lambda: _zeros(N_SENSED))
    # Which drives and fingertips take part in the current grasp.
    drive_active: np.ndarray = field(default_factory=lambda: np.ones(N_DOA, dtype=bool))
    sensed_active: np.ndarray = field(default_factory=lambda: np.ones(N_SENSED, dtype=bool))
    # Model terms at drive level: gravity T_g, preloaded spring T_e (seed 000 eq. 10), and the
    # drive force that balances a unit normal force at each sensed fingertip (J^T f_a mapped
    # onto the slider).
    gravity_drive: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    elastic_drive: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    tip_to_drive: np.ndarray = field(default_factory=lambda: _zeros(N_SENSED))
    # Fingertip pad centres and outward pad normals in the palm frame (rows: thumb, index,
    # middle), from the hand's forward kinematics: where the hand believes it touches.
    tip_pos_palm_m: np.ndarray = field(default_factory=lambda: np.zeros((N_SENSED, 3)))
    tip_normal_palm: np.ndarray = field(default_factory=lambda: np.zeros((N_SENSED, 3)))
    # Ends of each drive's range: slider travel in m, thumb A/A in rad.
    drive_min: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    drive_max: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    hand: HandGeometry = field(default_factory=HandGeometry)
    # Series compliance of each flexion drive (tendon and silicone cap), m/N of tendon
    # tension: with tip_to_drive, the slider travel a fingertip force costs (the hand's model).
    drive_compliance_m_per_n: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    # Static friction of each drive (N on sliders, N m on thumb A/A): a position loop of
    # stiffness k_p stops up to stiction / k_p short of its target.
    drive_stiction: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    # Every array above is a view into one of two buffers, floats and flags (OBS_FLOATS,
    # OBS_FLAGS), so that a compiled kernel takes the whole observation in two arguments.
    floats: np.ndarray = field(init=False, repr=False, compare=False)
    flags: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for buf, names, dtype in (("floats", OBS_FLOATS, float), ("flags", OBS_FLAGS, bool)):
            parts = [np.asarray(getattr(self, n), dtype=dtype) for n, _ in names]
            setattr(self, buf, np.concatenate([p.ravel() for p in parts]))
            o = 0
            for (n, _), p in zip(names, parts, strict=True):
                setattr(self, n, getattr(self, buf)[o : o + p.size].reshape(p.shape))
                o += p.size

    def __deepcopy__(self, memo: dict[int, Any]) -> Observation:
        """A copy whose arrays are views of its own two buffers again: a plain deep copy
        copies each view apart from the buffer the kernels write (the live lab's history
        checkpoints the rig by deep copy, app.live.history)."""
        new = dataclasses.replace(self)  # __post_init__ builds fresh buffers and views
        for n, _ in (*OBS_FLOATS, *OBS_FLAGS, ("floats", 0), ("flags", 0)):
            memo[id(getattr(self, n))] = getattr(new, n)  # who else holds a view gets new's
        memo[id(self)] = new
        return new


# Observation's arrays in its floats and flags buffers, in this order, with their sizes.
OBS_FLOATS = (
    ("force_ref_n", N_SENSED),
    ("force_n", N_SENSED),
    ("drive_pos", N_DOA),
    ("drive_ref", N_DOA),
    ("drive_vel", N_DOA),
    ("slip_pos_m", N_DOA),
    ("slip_force_n", N_SENSED),
    ("gravity_drive", N_DOA),
    ("elastic_drive", N_DOA),
    ("tip_to_drive", N_SENSED),
    ("drive_min", N_DOA),
    ("drive_max", N_DOA),
    ("drive_compliance_m_per_n", N_DOA),
    ("drive_stiction", N_DOA),
    ("tip_pos_palm_m", 3 * N_SENSED),
    ("tip_normal_palm", 3 * N_SENSED),
)
OBS_FLAGS = (("sensed_active", N_SENSED), ("drive_active", N_DOA), ("slip", N_SENSED))


def offsets(fields: tuple[tuple[str, int], ...]) -> tuple[int, ...]:
    """Where each (name, size) field starts in a flat buffer that holds them in order."""
    out, o = [], 0
    for _, n in fields:
        out.append(o)
        o += n
    return tuple(out)


# Where each array starts in the buffers: the kernels' names for them (compile-time constants).
(
    O_FORCE_REF,
    O_FORCE,
    O_POS,
    O_REF,
    O_VEL,
    O_SLIP_POS,
    O_SLIP_FORCE,
    O_GRAVITY,
    O_ELASTIC,
    O_TIP_TO_DRIVE,
    O_MIN,
    O_MAX,
    O_COMPLIANCE,
    O_STICTION,
    O_TIP_POS,
    O_TIP_NORMAL,
) = offsets(OBS_FLOATS)
O_SENSED_ACTIVE, O_DRIVE_ACTIVE, O_SLIP = offsets(OBS_FLAGS)


@dataclass
class Command:
    """One motor force per degree of actuation (N on sliders, N m on thumb A/A).

    drive_target is what the inner position loop tracks (x_fs + x_ds + e_s), kept for plots
    and the tracking-error metric.
    """

    drive_force: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    drive_target: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
