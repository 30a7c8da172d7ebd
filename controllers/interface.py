"""The vocabulary shared by the world and the controllers: Observation in, Command out."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from grasplab.controllers.jit import kernel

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


def _offsets(fields: tuple[tuple[str, int], ...]) -> tuple[int, ...]:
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
) = _offsets(OBS_FLOATS)
O_SENSED_ACTIVE, O_DRIVE_ACTIVE, O_SLIP = _offsets(OBS_FLAGS)


@dataclass
class Command:
    """One motor force per degree of actuation (N on sliders, N m on thumb A/A).

    drive_target is what the inner position loop tracks (x_fs + x_ds + e_s), kept for plots
    and the tracking-error metric.
    """

    drive_force: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))
    drive_target: np.ndarray = field(default_factory=lambda: _zeros(N_DOA))


SLIP_INPUTS = ("position", "force")


class Law:
    """Base of the grasp control laws: pure computation from Observation to Command.

    A law declares what it offers on its class, and the lab asks these, never the instance:
        name: its registry name; params_type: its frozen params dataclass (controllers.spec).
        slip_input: how it takes slip prevention's e_s (controllers.slip.SlipLayer):
            "position" (obs.slip_pos_m) or "force" (obs.slip_force_n).
        actions: user actions act() accepts (the hybrid law's "release").
        hands_over: handover() takes over a live grasp from another law without a jump.
        uses_pose_model: set_pose_model() takes seed 001's stable-pose model.
    state() reports the internal state without changing it; grasp_formed is False while the
    law's grasp is still forming (the scene waits for it before it lets go of the object).
    """

    name: ClassVar[str]
    params_type: ClassVar[type]
    slip_input: ClassVar[str]
    actions: ClassVar[tuple[str, ...]] = ()
    hands_over: ClassVar[bool] = False
    uses_pose_model: ClassVar[bool] = False

    def __init__(self, params: Any = None) -> None:
        self.params: Any = params if params is not None else self.params_type()
        self._cmd = Command()
        self.reset()

    def __init_subclass__(cls, **kw: Any) -> None:
        super().__init_subclass__(**kw)
        if "name" in cls.__dict__ and cls.__dict__.get("slip_input") not in SLIP_INPUTS:
            raise TypeError(f"{cls.__name__}: slip_input must be one of {SLIP_INPUTS}")
        if "handover" in cls.__dict__ and not cls.hands_over:
            raise TypeError(f"{cls.__name__}: a law with handover() declares hands_over")

    def reset(self) -> None:
        """Back to the state before the first tick."""
        self._cmd = Command()

    @property
    def grasp_formed(self) -> bool:
        return True

    def state(self) -> dict[str, object]:
        """Internal state worth showing (integrators, switching variables), as plain data;
        no side effects."""
        return {}

    def step(self, obs: Observation, dt: float) -> Command:
        raise NotImplementedError

    def handover(self, obs: Observation, last: Command) -> None:
        raise NotImplementedError(f"{self.name} cannot take over a live grasp")

    def act(self, name: str) -> None:
        allowed = ", ".join(self.actions) or "none"
        raise ValueError(f"action: {name!r} is not an action of {self.name}; allowed: {allowed}")

    def set_pose_model(self, model: Any) -> None:
        raise ValueError(f"pose-model: {self.name} uses no pose model")

    @property
    def tactile_rate_hz(self) -> float:
        """How often the law's fingertip readings are sampled (the rig holds them between
        samples), Hz; 0: every tick. A law whose params declare tactile_rate_hz sets it
        (seed 001's iCub sampled its tactile data at 50 Hz)."""
        return float(getattr(self.params, "tactile_rate_hz", 0.0))


Controller = Law  # the name the rest of the code types a running law with


@kernel
def clamp(x: float, lim: float) -> float:
    return lim if x > lim else -lim if x < -lim else x


@kernel
def force_correction(
    integral: float, rest: float, e_int: float, kfi: float, lim: float, dt: float
) -> tuple[float, float]:
    """One tick of a force loop's slider correction x = rest + k_fi int e dt, clamped to
    +-lim (seed 000 eq. 8's x_fs with k_fp e as rest; seed 001 Fig. 3's x_f with the P and D
    terms), with conditional integration: the integral takes e_int dt only while the result
    stays inside the limit (anti-windup). Returns the new integral and x."""
    trial = integral + e_int * dt
    if abs(rest + kfi * trial) < lim:
        integral = trial
    return integral, clamp(rest + kfi * integral, lim)


@kernel
def add_tip_loads(forces: np.ndarray, obs_f: np.ndarray, obs_b: np.ndarray) -> None:
    """Add J^T f_a to each active sensed finger's drive force: the slider force that balances
    its measured fingertip force (seed 000 eq. 10's last term, mapped onto the slider).
    obs_f, obs_b: the observation's floats and flags."""
    tip_to_drive, force = obs_f[O_TIP_TO_DRIVE:], obs_f[O_FORCE:]
    for k in range(N_SENSED):
        if obs_b[O_SENSED_ACTIVE + k]:
            forces[SENSED_DOA[k]] += tip_to_drive[k] * force[k]


def numeric_state(state: dict[str, object]) -> dict[str, object]:
    """The entries of a law's state that can be plotted: numbers and lists of numbers (not
    booleans, not None, not strings)."""

    def number(x: object) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool)

    out: dict[str, object] = {}
    for k, v in state.items():
        if number(v):
            out[k] = float(v)  # type: ignore[arg-type]
        elif isinstance(v, list) and v and all(number(x) for x in v):
            out[k] = [float(x) for x in v]
    return out
