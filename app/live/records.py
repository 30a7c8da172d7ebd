"""What the live engine reports: events, settings, perturbation records, snapshots, health."""

from __future__ import annotations

import collections
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from grasplab.app.rig.events import SlipEvent
from grasplab.core.params import ParamValue, params_dict
from grasplab.sim.contacts import Contacts
from grasplab.sim.tactile import N_TAXELS

if TYPE_CHECKING:
    from grasplab.app.rig import Rig


class EngineError(RuntimeError):
    """The engine did not answer a command (it is stopped or stuck)."""


class ConflictError(RuntimeError):
    """A command that does not apply in the current run state (e.g. stepping while running)."""


@dataclass(frozen=True)
class EngineEvent:
    """Something the user should know about: a divergence and its recovery, a reset, a
    perturbation's slip event (kind "slip": slip holds app.rig.events.SlipEvent's fields)."""

    time_s: float
    wall_time: float
    kind: str
    message: str
    slip: dict[str, Any] | None = None

    @staticmethod
    def of_slip(ev: SlipEvent) -> EngineEvent:
        """A slip event (app.rig.events), at its end."""
        return EngineEvent(ev.end_s, time.time(), "slip", ev.message(), ev.to_dict())


@dataclass(frozen=True)
class Settings:
    """What the user has chosen, with a version that changes whenever any of it does."""

    version: int
    controller: str
    preset: str | None
    params: dict[str, ParamValue]
    slip_enabled: bool
    slip_params: dict[str, ParamValue]
    object: str
    grasp: str
    force_ref_n: tuple[float, float, float]
    custom_force_ref: bool
    scene_version: int
    references: str = "planner"  # where x_ds comes from

    @staticmethod
    def of(lab: Chooser, version: int) -> Settings:
        rig = lab.rig
        return Settings(
            version=version,
            controller=lab.controller_name,
            preset=lab.preset,
            params=params_dict(rig.controller.params),
            slip_enabled=lab.slip_enabled,
            slip_params=params_dict(lab.slip_params),
            object=rig.object_name,
            grasp=rig.grasp,
            force_ref_n=rig.force_ref_n,
            custom_force_ref=rig.custom_force_ref,
            scene_version=lab.scene_version,
            references=rig.references.source,
        )


class Chooser(Protocol):
    """What Settings are read from (app.live.lab.LiveLab, which imports this module)."""

    rig: Rig
    controller_name: str
    preset: str | None
    slip_enabled: bool
    scene_version: int

    @property
    def slip_params(self) -> Any: ...


@dataclass(frozen=True)
class PerturbationRecord:
    id: int
    kind: str
    onset_s: float
    end_s: float
    episode: int
    spec: dict[str, Any]

    def status(self, time_s: float, episode: int) -> str:
        if episode != self.episode:
            return "done" if time_s >= self.end_s else "cancelled"
        if time_s < self.onset_s:
            return "pending"
        return "active" if time_s < self.end_s else "done"


@dataclass(frozen=True)
class Snapshot:
    """A copy of the live state after a chunk of ticks: safe to read from any thread."""

    time_s: float
    episode: int
    paused: bool
    speed: float
    rtf: float
    tick_lag_p99_ms: float  # tick lag and dropped ticks: over the last HEALTH_WINDOW_S
    tick_lag_max_ms: float
    dropped_ticks: int
    ticks: int
    body_pos: np.ndarray
    body_quat: np.ndarray
    tip_pos: np.ndarray
    tip_normal: np.ndarray
    tip_normal_n: tuple[float, ...]
    tip_tangential_n: tuple[float, ...]
    tip_contact: tuple[bool, ...]
    tip_slipping: tuple[bool, ...]
    contacts: Contacts  # the hand-object contacts (sim.contacts)
    tip_cone_use: tuple[float, float, float]  # per fingertip, its contacts' most cone use
    slip_signal: tuple[bool, ...]
    slip_integral_m: float
    force_n: tuple[float, ...]
    force_ref_n: tuple[float, ...]
    drive_pos: tuple[float, ...]
    drive_target: tuple[float, ...]
    probe_travel_m: float
    object_pos_m: tuple[float, ...]
    released: bool
    outcome: str
    failure_reason: str
    slip_events: int
    object_slip_m: float
    settings: Settings
    controller_state: dict[str, object]
    events: tuple[EngineEvent, ...]
    recording: bool
    recorded_rows: int
    quality: dict[str, object]
    model: Any  # the scene's MjModel (read-only once built): what the viewer draws
    object_body_id: int
    dropped_ticks_total: int = 0  # since start (dropped_ticks: over the last minute)
    preparing: bool = False  # the clock has not started: kernels compiling (Engine.start)
    tick_lag_p99_recent_ms: float = 0.0  # over the last RECENT_LAG_S
    # Each sensed pad's taxels, N (thumb, index, middle x sim.tactile.N_TAXELS): ground truth.
    taxels_n: np.ndarray = field(default_factory=lambda: np.zeros((3, N_TAXELS)))


HEALTH_WINDOW_S = 60.0  # tick lag and dropped ticks are reported over the last minute
RECENT_LAG_S = 2.0
LAG_SAMPLES = 12_000  # a minute of chunks (5 ms each) at real time
RECENT_SAMPLES = 400  # 2 s of chunks
# The minute's percentile costs the engine thread about 0.6 ms (numpy over 12,000 lags):
# once a second, under 1 % of the chunks, so it cannot set their p99 itself.
LAG_REFRESH_S = 1.0


@dataclass
class Health:
    """Pacing health: whether the clock runs yet, real-time factor, tick lag and dropped
    ticks over the last HEALTH_WINDOW_S of wall time (totals since start beside them)."""

    preparing: bool = True  # kernels loading or compiling: the clock has not started
    # A ring of (wall time, lag) per chunk: numpy, so that a percentile over a minute of
    # chunks costs the engine thread a fraction of a millisecond.
    lag_at: np.ndarray = field(default_factory=lambda: np.full(LAG_SAMPLES, -np.inf))
    lag_s: np.ndarray = field(default_factory=lambda: np.zeros(LAG_SAMPLES))
    lag_next: int = 0
    drops: collections.deque[tuple[float, int]] = field(default_factory=collections.deque)
    rate: collections.deque[tuple[float, float]] = field(
        default_factory=lambda: collections.deque(maxlen=220)
    )
    dropped_total: int = 0
    ticks: int = 0
    _lag_cache: tuple[float, float, float, float] = (0.0, 0.0, 0.0, -1.0)  # p99, max, recent, at

    def rtf(self) -> float:
        if len(self.rate) < 2:
            return 0.0
        (w0, s0), (w1, s1) = self.rate[0], self.rate[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0

    def lag(self, lag_s: float) -> None:
        """A chunk began lag_s after its time in the schedule."""
        i = self.lag_next % LAG_SAMPLES
        self.lag_at[i], self.lag_s[i] = time.perf_counter(), lag_s
        self.lag_next += 1

    def drop(self, n: int) -> None:
        """n ticks skipped: the engine fell too far behind to catch up."""
        self.drops.append((time.perf_counter(), n))
        self.dropped_total += n

    def dropped(self) -> int:
        """Ticks dropped over the last HEALTH_WINDOW_S."""
        since = time.perf_counter() - HEALTH_WINDOW_S
        while self.drops and self.drops[0][0] < since:
            self.drops.popleft()
        return sum(n for _, n in self.drops)

    def lag_ms(self) -> tuple[float, float, float]:
        """Tick lag p99 and max over the last HEALTH_WINDOW_S, and p99 over the last
        RECENT_LAG_S (what grasplab bench --live samples each second); recomputed every
        LAG_REFRESH_S."""
        p99, mx, recent, at = self._lag_cache
        now = time.perf_counter()
        if now - at >= LAG_REFRESH_S:
            a = self.lag_s[self.lag_at >= now - HEALTH_WINDOW_S]
            last = np.arange(self.lag_next - RECENT_SAMPLES, self.lag_next) % LAG_SAMPLES
            b = self.lag_s[last][self.lag_at[last] >= now - RECENT_LAG_S]
            p99, mx = (_p99_ms(a), float(a.max() * 1e3)) if a.size else (0.0, 0.0)
            recent = _p99_ms(b) if b.size else 0.0
            self._lag_cache = (p99, mx, recent, now)
        return p99, mx, recent


def _p99_ms(lags_s: np.ndarray) -> float:
    return float(np.percentile(lags_s, 99) * 1e3)
