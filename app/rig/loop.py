"""The tick loop: a world with its controller, the slip detector and the metrics, ticked (Rig).

The headless trial runner and the live engine both step a Rig, so a grasp behaves the same
in a script, in an experiment and in the browser.
"""

from __future__ import annotations

import collections
import dataclasses

import numpy as np

from grasplab.app.rig.events import SlipEvents
from grasplab.app.rig.forces import DEFAULT_SAFETY, ForceProfile, default_force_refs
from grasplab.app.rig.references import (
    DriveStep,
    References,
    fold_line,
    fold_start_m,
    planned_x_ds,
)
from grasplab.controllers import make_controller
from grasplab.controllers.cpg import drive_references
from grasplab.controllers.interface import Controller
from grasplab.controllers.slip import SlipDetector, SlipLayer, SlipParams, slip_prevention
from grasplab.core.signals import N_SENSED, THUMB_AA, Command, Observation
from grasplab.sim.failure import Outcome
from grasplab.sim.metrics import MetricsRecorder
from grasplab.sim.perturb import Perturbation
from grasplab.sim.truth import Truth
from grasplab.sim.world import World

CLOSE_RAMP_S = 0.3  # x_ds ramps from open to the planned touch positions
# The scene lets go of the object once the fingertip forces are steady (seed 000: the arm
# was started "as soon as the forces reached a steady state"), at RELEASE_S at the earliest
# and RELEASE_LATEST_S at the latest. Protocol times (push onsets, trial length) are stated
# for a release at RELEASE_S and shift with the actual one.
RELEASE_S = 1.0
RELEASE_LATEST_S = 4.0
STEADY_WINDOW_S = 0.1  # forces steady: each active tip's reading within a band this long
STEADY_BAND_N = 0.05  # ... of this width plus STEADY_BAND_REL of its mean
STEADY_BAND_REL = 0.05
_STEADY_EVERY = 10  # ticks between samples of the steadiness window

SENSED = ("thumb", "index", "middle")
DRIVES = ("index", "middle", "thumb_fe", "thumb_aa", "ring_little")
SERIES_COLUMNS = (
    ["time_s"]
    + [f"force_ref_{f}_n" for f in SENSED]
    + [f"force_{f}_n" for f in SENSED]
    + [f"pos_ref_{d}" for d in DRIVES]
    + [f"pos_{d}" for d in DRIVES]
    + ["slip_signal", "slip_integral_m", "probe_travel_m", "object_slip_m"]
    + [f"true_normal_{f}_n" for f in SENSED]
)
COL = {c: i for i, c in enumerate(SERIES_COLUMNS)}


class Rig:
    """A world with its controller, ticked at the control rate.

    Args:
        world: the scene (it is reset here).
        controller: the grasp law.
        slip_params: slip detector settings.
        force_ref_n: desired fingertip forces (thumb, index, middle); None for the
            precarious default of the object.
        safety_factor: the default references' multiple of the least force friction allows.
    """

    _fold_start: np.ndarray  # the drives at the fold line's start (set with the references)

    def __init__(
        self,
        world: World,
        controller: Controller,
        slip_params: SlipParams | None = None,
        force_ref_n: tuple[float, float, float] | None = None,
        safety_factor: float = DEFAULT_SAFETY,
        references: References | None = None,
    ) -> None:
        self.world = world
        self.controller = controller
        self.slip_params = slip_params or SlipParams()
        self.detector = SlipDetector(self.slip_params, world.dt)
        self.slip = SlipLayer(self.slip_params)
        self.slip_enabled = True  # slip prevention on (e_s reaches the law)
        self.safety_factor = safety_factor
        self.obs = Observation()
        self.x_ds = self._plan_inputs()
        self.set_references(references)
        self.set_force_refs(force_ref_n)
        self.force_profile = ForceProfile()
        self.drive_step = DriveStep()
        self._reference_profile = "ramp"  # or "fold" (REFERENCE_PROFILES)
        self.slip_events = SlipEvents()  # each perturbation's slip and its answer
        self.reset()

    @property
    def reference_profile(self) -> str:
        return self._reference_profile

    @reference_profile.setter
    def reference_profile(self, name: str) -> None:
        """x_ds over time; the fold line starts the hand at rest at its start pose."""
        self._reference_profile = name
        self.reset()

    @property
    def object_name(self) -> str:
        return self.world.cfg.object_name

    @property
    def grasp(self) -> str:
        return self.world.cfg.grasp

    def reset(self) -> None:
        """Back to the open hand with the object held by the scene (the weld); the slip
        event under way ends with the episode."""
        self.slip_events.restart()
        self.world.reset()
        if self._reference_profile == "fold":  # seed 003: "the original angle is fixed"
            self.world.pose_drives(self._fold_start)
        self.controller.reset()
        self.detector.reset()
        self.slip.reset()
        self.obs.slip[:] = False
        obj = self.world.cfg.obj
        free = self.world.cfg.start == "free"
        # A giving wall is crushed by its deflection (only if the scene has its plates).
        dent = obj.wall.crush_deflection_m if obj.wall and self.world.wall_axes else None
        self.recorder = MetricsRecorder(
            self.world.plan.fingers,
            obj.crush_force_n,
            self.world.dt,
            free_space=free,
            crush_deflection_m=dent,
        )
        self.cmd = Command()
        self.release_s: float | None = None  # when the scene let go of the object
        self._steady: collections.deque[list[float]] = collections.deque(
            maxlen=round(STEADY_WINDOW_S / (_STEADY_EVERY * self.world.dt)) + 1
        )
        self._protocol: list[Perturbation] = []
        self._ramped = False  # the ramp has reached x_ds (drive_ref holds it)
        self._stepped = False  # the drive step has been added to x_ds
        self._tactile = np.zeros(N_SENSED)  # the last tactile sample (Law.tactile_rate_hz)

    @property
    def truth(self) -> Truth:
        """Ground truth now (read from sensordata when asked: the tick's metrics read it
        there themselves)."""
        return self.world.truth()

    def set_references(self, references: References | None) -> None:
        """Where x_ds comes from: the planner (None), seed 000's CPG, or another object's
        planned slider positions (seed 000 Table 3's "predetermined slider positions")."""
        self.references = references or References()
        if self.references.fixed_x_ds is not None:
            self.x_ds = np.array(self.references.fixed_x_ds, dtype=float)
        else:
            self.x_ds = self._plan_inputs()
        self._ramped = False
        self._stepped = False  # a drive step, once due, applies to the new x_ds too
        self._drive_lo, self._drive_hi = self.world.drive_range()
        aa = self.x_ds[THUMB_AA] + self.references.thumb_aa_offset_rad
        self.x_ds[THUMB_AA] = min(max(aa, self._drive_lo[THUMB_AA]), self._drive_hi[THUMB_AA])
        self._fold_start = fold_start_m(self.world.cfg.hand, self._drive_lo, self._drive_hi)
        # The CPG's theta 0 holds a finger open with its tendon just taut (controllers.cpg).
        self._cpg_lo = self._drive_lo.copy()
        flexion = np.arange(len(self._cpg_lo)) != THUMB_AA
        self._cpg_lo[flexion] += self.world.cfg.hand.tendon_slack_m

    def set_controller(self, controller: Controller) -> None:
        self.controller = controller

    def set_slip_params(self, params: SlipParams) -> None:
        self.slip_params = params
        self.detector.set_params(params)
        self.slip.params = params

    def after_release(self, perturbations: list[Perturbation]) -> None:
        """Perturbations of a protocol whose times assume a release at RELEASE_S: they are
        shifted by how much later the scene actually lets go."""
        self._protocol.extend(perturbations)

    @property
    def release_delay_s(self) -> float:
        """How much later than RELEASE_S the scene let go (or, before it has, at most)."""
        if self.release_s is None:
            return RELEASE_LATEST_S - RELEASE_S
        return self.release_s - RELEASE_S

    def law_state(self) -> dict[str, object]:
        """The law's internal state and slip prevention's e_s, for readouts and results."""
        return self.controller.state() | {"e_s_m": self.slip.e_s}

    def _forces_steady(self, t: float) -> bool:
        """Every active fingertip's reading steady over STEADY_WINDOW_S (a tip under the FSR's
        threshold reads a steady zero: the operator sees no change either), and the law's
        grasp formed (a law with a grasp_formed property)."""
        obs = self.obs
        if self.world.tick_count % _STEADY_EVERY:
            return False
        self._steady.append(obs.force_n.tolist())
        if t < RELEASE_S or len(self._steady) < (self._steady.maxlen or 0):
            return False
        active = obs.sensed_active.tolist()
        for k in range(N_SENSED):
            if not active[k]:
                continue
            xs = [row[k] for row in self._steady]
            lo, hi = min(xs), max(xs)
            if hi - lo > STEADY_BAND_N + STEADY_BAND_REL * 0.5 * (hi + lo):
                return False
        # A law may say its grasp is still forming (the hybrid law's reference ramp).
        return self.controller.grasp_formed

    def _release(self, t: float) -> None:
        self.world.release()
        self.detector.rearm()
        self.release_s = t
        shift = t - RELEASE_S
        for p in self._protocol:
            self.perturb(dataclasses.replace(p, onset_s=p.onset_s + shift))
        self._protocol = []

    def perturb(self, p: Perturbation) -> None:
        """Schedule a perturbation in the world (from p.onset_s), and its slip event."""
        self.world.add_perturbation(p)
        self.slip_events.schedule(p)

    def set_force_refs(
        self, force_ref_n: tuple[float, float, float] | None
    ) -> tuple[float, float, float]:
        """Set the desired fingertip forces; None restores the object's default."""
        self.custom_force_ref = force_ref_n is not None
        refs = force_ref_n or default_force_refs(self.object_name, self.grasp, self.safety_factor)
        self.obs.force_ref_n[:] = np.array(refs) * self.obs.sensed_active
        self._base_force_ref = self.obs.force_ref_n.tolist()  # what a force profile scales
        self.force_ref_n = (
            float(self.obs.force_ref_n[0]),
            float(self.obs.force_ref_n[1]),
            float(self.obs.force_ref_n[2]),
        )
        return self.force_ref_n

    def _plan_inputs(self) -> np.ndarray:
        """Fill the plan part of obs (active drives and fingertips); returns the final drive
        references x_ds."""
        plan = self.world.plan
        fingers = plan.fingers
        ref = np.array(planned_x_ds(plan, self.world.cfg.hand))
        drive_fingers = ("index", "middle", "thumb", "thumb", "ring")
        self.obs.drive_active[:] = [f in fingers for f in drive_fingers]
        self.obs.sensed_active[:] = [f in fingers for f in SENSED]
        return ref

    def tick(self) -> None:
        """One control tick: references, hand-over, sense, detect, control, act, step, score.

        Raises:
            DivergenceError: the simulation broke; the world must be reset.
        """
        world, obs = self.world, self.obs
        t = world.time_s
        cpg = self.references.cpg
        if cpg is not None:  # seed 000's high level: x_ds(t) from the oscillators
            drive_references(cpg, t, self._cpg_lo, self._drive_hi, obs.drive_ref)
        elif self.reference_profile == "fold":  # seed 003 Fig. 5: a fold-line trajectory
            # x = start + share (x_ds - start): share 0 the 58 deg start, 1 the plan
            np.subtract(self.x_ds, self._fold_start, out=obs.drive_ref)
            obs.drive_ref *= fold_line(t)
            obs.drive_ref += self._fold_start
            self._ramped = False
        elif not self._ramped:  # the ramp to x_ds, which then stays
            ramp = min(t / CLOSE_RAMP_S, 1.0)
            np.multiply(self.x_ds, ramp, out=obs.drive_ref)
            obs.drive_ref[THUMB_AA] = self.x_ds[THUMB_AA] * min(t / (0.5 * CLOSE_RAMP_S), 1.0)
            self._ramped = t >= CLOSE_RAMP_S
        step = self.drive_step
        if step.step_m and not self._stepped and t - self.release_delay_s >= step.at_s:
            self._stepped = True  # x_ds moves, and with it the reference the ramp holds
            self.x_ds[step.drive] += step.step_m
            obs.drive_ref[step.drive] += step.step_m
        if self.force_profile.kind != "constant":
            f = self.force_profile.factor(t - self.release_delay_s)
            for k in range(N_SENSED):
                obs.force_ref_n[k] = self._base_force_ref[k] * f
        world.sense(obs)
        rate = self.controller.tactile_rate_hz
        if rate > 0.0:  # sampled at the law's tactile rate, held between samples
            if world.tick_count % max(round(1.0 / (rate * world.dt)), 1) == 0:
                self._tactile[:] = obs.force_n
            else:
                obs.force_n[:] = self._tactile
        if not world.released and (self._forces_steady(t) or t >= RELEASE_LATEST_S):
            self._release(t)
        # While the scene holds the object nothing can slip: the detector starts at the release.
        detect, law_input = world.released, self.controller.slip_input
        slip_prevention(self.detector, self.slip, obs, detect, self.slip_enabled, law_input)
        self.cmd = self.controller.step(obs, world.dt)
        world.actuate(self.cmd)
        world.step()
        self.recorder.update(world.time_s, world.sensordata, obs, self.cmd, world.released)
        dropped = self.recorder.outcome == Outcome.DROPPED
        sd, e_s = world.sensordata, self.slip.e_s
        self.slip_events.update(t, world.time_s, sd, obs, e_s, world.released, dropped)

    def write_row(self, row: np.ndarray) -> None:
        """The current tick as one row of SERIES_COLUMNS."""
        obs, cmd = self.obs, self.cmd
        row[0] = self.world.time_s
        row[1:4] = obs.force_ref_n
        row[4:7] = obs.force_n
        row[7:12] = cmd.drive_target
        row[12:17] = obs.drive_pos
        row[17] = float(obs.slip.any())
        row[18] = self.slip.e_s
        row[19] = self.world.probe_travel_m
        row[20] = self.recorder.slip_distance_m
        self.world.true_normals(row[21:24])


def build_controller(name: str, params: object | None = None) -> Controller:
    """A controller by name with, if given, its parameters."""
    return make_controller(name, params)
