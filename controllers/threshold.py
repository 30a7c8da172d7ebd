"""Seed 001's baseline (sec. III-B): close at constant speed, stop at a force threshold."""

from __future__ import annotations

from dataclasses import dataclass

from grasplab.controllers.interface import Law, tactile_rate_param
from grasplab.controllers.pd import SliderPdParams
from grasplab.core.params import param, register_params
from grasplab.core.register import assumed, paper
from grasplab.core.signals import N_SENSED, SENSED_DOA, Command, Observation


@dataclass(frozen=True)
class ThresholdParams(SliderPdParams):
    speed_mps: float = param(
        0.02,
        lo=0.001,
        hi=0.1,
        unit="m/s",
        doc="constant closing speed of each slider target",
        label="closing speed",
        source=assumed(
            "seed 001 says 'constant speed' without a value: 2 cm/s, half a second "
            "over the fingers' travel, as seed 000's 'around 0.5 s'"
        ),
    )
    tactile_rate_hz: float = tactile_rate_param()
    grip_n: float = param(
        0.0,
        lo=0.0,
        hi=20.0,
        unit="N",
        doc="x: stop the thumb at x, index and middle at x/2; 0: at the grasp's force references",
        label="grip strength x",
        source=paper(
            "seed 001 sec. III-B: x on the thumb, x/2 on index and middle; 0 takes the "
            "grasp's own references"
        ),
    )


register_params("threshold", ThresholdParams, laws=("threshold",), skip=SliderPdParams)


def thresholds(grip_n: float, n_fingers: int) -> tuple[float, float]:
    """Seed 001 sec. III-B: for a grip strength x, x on the thumb and x/2 on index and
    middle; with one opposing finger (a pinch) it carries x, as eq. 4's n = 1 form asks."""
    return grip_n, grip_n / max(n_fingers, 1)


class ThresholdController(Law):
    """Per sensed finger, the slider target moves from open at speed_mps until that
    fingertip's force reading reaches its threshold; then the ramp stops and the slider
    holds that target for good. Thumb A/A, ring and little, and drives outside the grasp
    follow the plan's references, as in the pd law.

    No force feedback after the stop: the slider holds its place (the drives are not
    backdrivable). Seed 001 saw the baseline overshoot its target "probably due to a delay
    in the tactile response": here the FSR-and-cap lag (sim.sensors.FsrParams.lag_s) and the
    drive's tracking lag make the reading reach the threshold after the force has, so the
    grip ends above it by about the closing rate times the lag. Slip prevention's e_s adds
    to the held targets (a position loop, seed 000 eq. 10).
    """

    name = "threshold"
    params_type = ThresholdParams
    slip_input = "position"
    hands_over = True
    params: ThresholdParams

    def reset(self) -> None:
        self._cmd = Command()
        self.closing_target = [0.0] * N_SENSED  # slider targets of thumb, index, middle, m
        self._closed = False  # every active ramp has stopped (grasp_formed)
        self.stopped_s: list[float | None] = [None] * N_SENSED
        self.threshold_n = [0.0] * N_SENSED

    def handover(self, obs: Observation, last: Command) -> None:
        """Take over a live grasp without a jump: each closing ramp starts from the previous
        law's slider target, already stopped where its finger is at its threshold."""
        self._update_thresholds(obs)
        for k, d in enumerate(SENSED_DOA):
            # Slip prevention's e_s is added again on top of the held target (step).
            self.closing_target[k] = float(last.drive_target[d] - obs.slip_pos_m[d])
            if obs.sensed_active[k] and obs.force_n[k] >= self.threshold_n[k] > 0.0:
                self.stopped_s[k] = obs.time_s

    def _update_thresholds(self, obs: Observation) -> None:
        """The force thresholds of thumb, index and middle for this tick."""
        p = self.params
        if p.grip_n > 0.0:
            th, fi = thresholds(p.grip_n, int(obs.sensed_active[1]) + int(obs.sensed_active[2]))
            self.threshold_n = [th, fi, fi]
        else:
            self.threshold_n = obs.force_ref_n.tolist()

    @property
    def grasp_formed(self) -> bool:
        """Every active finger's ramp has stopped on its threshold or at the end of its
        travel: until then the hand is still closing at its constant speed (a finger whose
        tendon is still taking up its slack reads a steady zero, and letting go of the object
        then drops it)."""
        return self._closed

    def state(self) -> dict[str, object]:
        return {
            "closing_target_m": list(self.closing_target),
            "threshold_n": list(self.threshold_n),
            "stopped_s": list(self.stopped_s),
        }

    def step(self, obs: Observation, dt: float) -> Command:
        p = self.params
        active = obs.sensed_active.tolist()
        force = obs.force_n.tolist()
        top = obs.drive_max.tolist()
        self._update_thresholds(obs)
        target = obs.drive_ref.tolist()
        step = p.speed_mps * dt
        for k in range(N_SENSED):
            if not active[k]:
                continue
            d = SENSED_DOA[k]
            if self.stopped_s[k] is None:
                if force[k] >= self.threshold_n[k] > 0.0:
                    # The ramp stops: the target stays where it was, ahead of the slider by
                    # the loop's tracking lag, which the drive then closes (overshoot).
                    self.stopped_s[k] = obs.time_s
                else:
                    x = self.closing_target[k] + step
                    self.closing_target[k] = min(x, top[d]) if top[d] > 0.0 else x
            target[d] = self.closing_target[k] + float(obs.slip_pos_m[d])
        self._closed = all(
            not active[k] or self.stopped_s[k] is not None or self.closing_target[k] >= top[d]
            for k, d in enumerate(SENSED_DOA)
        )
        self._cmd.drive_force[:] = p.drive_forces(obs, target)
        self._cmd.drive_target[:] = target
        return self._cmd
