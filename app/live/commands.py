"""Engine commands as data: frozen records, checked when made, applied at the start of a tick.

Each command has a `kind` and round-trips through plain JSON (to_dict / from_dict), so that
the engine can log what it applied, at which tick, and a session can be replayed headless
(app.live.session). Commands that only steer the run (pause, speed, steps, recording) are
logged too; they do not change the trajectory.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, ClassVar

from grasplab.app.live.records import ConflictError
from grasplab.app.live.settings import (
    REFERENCE_SOURCES,
    GripControls,
    RunControls,
    SceneControls,
    StepControls,
)
from grasplab.app.rig import References, references_from
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.cpg import CpgParams
from grasplab.controllers.presets import get_preset
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamError, check_field, replace_params
from grasplab.sim.drag import DragRequest
from grasplab.sim.hand import HandParams
from grasplab.sim.perturb import make_perturbations
from grasplab.sim.scene import SceneError


@dataclass(frozen=True)
class Command:
    """Base of every command."""

    kind: ClassVar[str] = ""

    def check(self) -> None:
        """Raise ParamError naming a bad field (called when the command is made)."""

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind} | dataclasses.asdict(self)


@dataclass(frozen=True)
class SetParams(Command):
    """Change gains of the running law (replace: the others back to default)."""

    kind: ClassVar[str] = "set_params"
    overrides: dict[str, Any] = field(default_factory=dict)
    replace: bool = False


@dataclass(frozen=True)
class SetController(Command):
    kind: ClassVar[str] = "set_controller"
    name: str = "parallel"

    def check(self) -> None:
        if self.name not in CONTROLLERS:
            allowed = ", ".join(CONTROLLERS)
            raise ParamError(f"controller: unknown {self.name!r}; allowed: {allowed}")


@dataclass(frozen=True)
class ApplyPreset(Command):
    kind: ClassVar[str] = "apply_preset"
    name: str = "seed000"

    def check(self) -> None:
        get_preset(self.name)


@dataclass(frozen=True)
class Act(Command):
    """An action of the running law (the hybrid law's release)."""

    kind: ClassVar[str] = "act"
    action: str = ""


@dataclass(frozen=True)
class SetSlip(Command):
    kind: ClassVar[str] = "set_slip"
    enabled: bool = True


@dataclass(frozen=True)
class SetSlipParams(Command):
    kind: ClassVar[str] = "set_slip_params"
    overrides: dict[str, Any] = field(default_factory=dict)

    def check(self) -> None:
        replace_params(SlipParams(), self.overrides, prefix="slip.")


@dataclass(frozen=True)
class SetForceRefs(Command):
    """Desired fingertip forces (thumb, index, middle), N; None: the object's default."""

    kind: ClassVar[str] = "set_force_refs"
    refs: tuple[float, float, float] | None = None

    def check(self) -> None:
        if self.refs is None:
            return
        for name, f in zip(("thumb_n", "index_n", "middle_n"), self.refs, strict=True):
            check_field(GripControls, name, f)


@dataclass(frozen=True)
class SetGrip(Command):
    """A grip strength (the thumb's force; the opposing fingers share it, seed 001 eq. 8), some
    fingers' own forces (the others kept), or back to the object's default. Merged with the
    references running when the engine applies it, so two partial changes never lose one."""

    kind: ClassVar[str] = "set_grip"
    grip_n: float | None = None
    thumb_n: float | None = None
    index_n: float | None = None
    middle_n: float | None = None
    default: bool = False

    def check(self) -> None:
        for name in ("grip_n", "thumb_n", "index_n", "middle_n"):
            if (v := getattr(self, name)) is not None:
                check_field(GripControls, name, v)
        check_field(GripControls, "default", self.default)


@dataclass(frozen=True)
class SetScene(Command):
    kind: ClassVar[str] = "set_scene"
    object: str = "cup"
    grasp: str = "tri"

    def check(self) -> None:
        check_field(SceneControls, "object", self.object)
        check_field(SceneControls, "grasp", self.grasp)


@dataclass(frozen=True)
class SetReferences(Command):
    """Where x_ds comes from: the planner, seed 000's CPG (its 15 parameters, so that a
    session replays without the file they came from), or another object's planned slider
    positions. label names the source for readouts (a preset, a learning job)."""

    kind: ClassVar[str] = "set_references"
    source: str = "planner"
    cpg: dict[str, float] = field(default_factory=dict)
    object: str = ""
    label: str = ""

    def check(self) -> None:
        if self.source not in REFERENCE_SOURCES:
            allowed = ", ".join(REFERENCE_SOURCES)
            raise ParamError(f"source: unknown {self.source!r}; allowed: {allowed}")
        if self.source == "cpg":
            replace_params(CpgParams(), self.cpg, prefix="cpg.")
        if self.source == "object":
            check_field(SceneControls, "object", self.object)

    def references(self, grasp: str, hand: HandParams) -> References | None:
        """The references asked for, in this grasp (None: the planner's).

        Raises:
            ParamError: bad CPG parameters.
            ConflictError: an object the hand cannot grasp so (a valid request, refused for
                the grasp the lab holds now: 409).
        """
        if self.source == "cpg":
            params = replace_params(CpgParams(), self.cpg, prefix="cpg.")
            return References(cpg=params, source=f"cpg {self.label}".strip())
        if self.source == "object":
            try:
                return references_from(self.object, grasp, hand)
            except SceneError as e:
                why = str(e).removeprefix("grasp: ")
                raise ConflictError(f"object: {why}; the lab holds its object in {grasp}") from None
        return None


@dataclass(frozen=True)
class Reset(Command):
    """Back to the open hand and the object held by the scene, settings kept."""

    kind: ClassVar[str] = "reset"


@dataclass(frozen=True)
class Perturb(Command):
    """A push, shake or impulse, its onsets counted from the tick it is applied at."""

    kind: ClassVar[str] = "perturb"
    type: str = "push"
    spec: dict[str, Any] = field(default_factory=dict)

    def check(self) -> None:
        make_perturbations(self.type, self.spec)


@dataclass(frozen=True)
class SetDrag(Command):
    """Hold the object with a bounded spring toward target_m (sim.drag), or let go (target_m
    None); each move of the user's point is one of these."""

    kind: ClassVar[str] = "set_drag"
    target_m: tuple[float, ...] | None = None
    stiffness_n_per_m: float = 200.0
    max_force_n: float = 5.0
    grab_m: tuple[float, ...] = (0.0, 0.0, 0.0)

    def check(self) -> None:
        if self.target_m is not None:
            self.request()

    def request(self) -> DragRequest:
        """The drag as sim.drag takes it (every field checked against its declaration)."""
        assert self.target_m is not None
        values = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return replace_params(DragRequest(), values)


@dataclass(frozen=True)
class Fork(Command):
    """Continue from an earlier moment of the history kept (app.live.history): the frame at
    `frame_tick`, or the newest at or before `time_s`; a new episode starts from its exact
    state. (Not `tick`: a session's log already names each command's tick so.)"""

    kind: ClassVar[str] = "fork"
    frame_tick: int | None = None
    time_s: float | None = None

    def check(self) -> None:
        t = self.frame_tick
        if (t is None) == (self.time_s is None):
            raise ParamError("fork: give exactly one of tick and time_s")
        if t is not None and (isinstance(t, bool) or not isinstance(t, int) or t < 0):
            raise ParamError(f"fork: tick must be a whole number >= 0, got {t!r}")
        if self.time_s is not None and (
            isinstance(self.time_s, bool)
            or not isinstance(self.time_s, int | float)
            or not 0.0 <= self.time_s < float("inf")
        ):
            raise ParamError(f"fork: time_s must be a time >= 0 in s, got {self.time_s!r}")


@dataclass(frozen=True)
class SetRun(Command):
    kind: ClassVar[str] = "set_run"
    paused: bool | None = None
    speed: float | None = None

    def check(self) -> None:
        if self.paused is not None:
            check_field(RunControls, "paused", self.paused)
        if self.speed is not None:
            check_field(RunControls, "speed", self.speed)


@dataclass(frozen=True)
class Step(Command):
    kind: ClassVar[str] = "step"
    count: int = 1

    def check(self) -> None:
        check_field(StepControls, "count", self.count)


@dataclass(frozen=True)
class SetRecording(Command):
    kind: ClassVar[str] = "set_recording"
    active: bool = False


COMMANDS: dict[str, type[Command]] = {
    c.kind: c
    for c in (
        SetParams,
        SetController,
        ApplyPreset,
        Act,
        SetSlip,
        SetSlipParams,
        SetForceRefs,
        SetGrip,
        SetScene,
        SetReferences,
        Reset,
        Perturb,
        SetDrag,
        Fork,
        SetRun,
        Step,
        SetRecording,
    )
}


def from_dict(d: dict[str, Any]) -> Command:
    """A command from its to_dict() form (a session file's log).

    Raises:
        ParamError: an unknown kind or field, or a bad value.
    """
    body = dict(d)
    kind = body.pop("kind", None)
    if kind not in COMMANDS:
        raise ParamError(f"command: unknown kind {kind!r}; allowed: {', '.join(COMMANDS)}")
    cls = COMMANDS[kind]
    names = {f.name for f in dataclasses.fields(cls)}
    extra = set(body) - names
    if extra:
        raise ParamError(f"command {kind}: unknown field {sorted(extra)[0]!r}")
    for key in ("refs", "target_m", "grab_m"):  # tuples, as JSON writes lists
        if isinstance(body.get(key), list):
            body[key] = tuple(body[key])
    cmd = cls(**body)
    cmd.check()
    return cmd
