"""The interface of a grasp law (Law: Observation in, Command out) and the small kernels and
parameter declarations the laws share."""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np

from grasplab.core.jit import kernel
from grasplab.core.params import param, param_infos
from grasplab.core.register import Source, assumed
from grasplab.core.signals import (
    N_SENSED,
    O_FORCE,
    O_SENSED_ACTIVE,
    O_TIP_TO_DRIVE,
    SENSED_DOA,
    Command,
    Observation,
)

SLIP_INPUTS = ("position", "force")


class Law:
    """Base of the grasp control laws: pure computation from Observation to Command.

    A law declares what it offers on its class, and the lab asks these, never the instance:
        name: its registry name; params_type: its frozen params dataclass (core.params).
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


def gain_slots(params_type: type) -> dict[str, int]:
    """Where each parameter of a params dataclass sits in pack_gains' array: its declaration
    order. A kernel reads its gains through module-level ints taken from this (numba compiles
    them in as constants), so the packing and the reads follow the one declaration."""
    return {info.name: i for i, info in enumerate(param_infos(params_type))}


def pack_gains(params: object) -> np.ndarray:
    """A params dataclass's values in gain_slots' order, as floats: a switch 0 or 1, a choice
    its index among the choices.

    Raises:
        TypeError: a vector parameter (it takes more than one slot).
    """
    out = []
    for info in param_infos(type(params)):
        value = getattr(params, info.name)
        if info.kind == "vector":
            raise TypeError(f"{info.name}: a vector does not pack into one gain slot")
        out.append(float(info.choices.index(value)) if info.kind == "choice" else float(value))
    return np.array(out)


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


DEADBAND_SOURCE = assumed(
    "a sixth of the force one encoder count moves a fingertip by (about 0.3 N); no paper has a "
    "dead band"
)


def integral_deadband(
    default: float = 0.05, *, note: str = "", source: Source = DEADBAND_SOURCE
) -> Any:
    """Declare the dead band of a force integral: errors under it are not integrated."""
    doc = (
        "force errors under this do not feed the integral: one encoder count moves a "
        "fingertip by about 0.3 N, so smaller errors make the drive hunt between counts" + note
    )
    label = "integral dead band"
    return param(default, lo=0.0, hi=2.0, unit="N", doc=doc, label=label, source=source)


@kernel
def dead_zone(x: float, width: float) -> float:
    """x shrunk toward zero by width (zero inside +-width): what an integrator on a quantised
    drive should see, or it hunts between encoder counts."""
    if width <= 0.0:
        return x
    return x - width if x > width else x + width if x < -width else 0.0


def tactile_rate_param() -> Any:
    """Law.tactile_rate_hz's parameter, for the params of a law that may read its fingertips
    at a rate of its own (seed 001's laws; the rig holds the readings between samples)."""
    return param(
        0.0,
        lo=0.0,
        hi=2000.0,
        unit="Hz",
        doc="the rate the law's fingertip readings are sampled at, held between samples; 0: "
        "every 2 kHz tick",
        label="tactile sampling rate",
        source=assumed(
            "the lab's FSRs are read every tick; seed 001's iCub sampled its tactile data at "
            "50 Hz, which its presets set"
        ),
    )
