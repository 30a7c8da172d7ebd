"""One grasp being run: the world, its controller, the slip detector and the metrics, ticked.

The headless trial runner and the live engine both step a Rig, so a grasp behaves the same
in a script, in an experiment and in the browser.
"""

from __future__ import annotations

import numpy as np

from controllers import make_controller
from controllers.interface import N_DOA, THUMB_AA, Command, Controller, Observation
from controllers.slip import SlipDetector, SlipParams
from sim.metrics import MetricsRecorder
from sim.objects import OBJECTS
from sim.scene import slider_refs_m
from sim.world import Truth, World

CLOSE_RAMP_S = 0.3  # x_ds ramps from open to the planned touch positions
RELEASE_S = 1.0  # the weld lets go once the forces are steady
GRAVITY = 9.81
# Ring and little carry no sensor: in a power grasp their slider goes this far past touch.
RING_SQUEEZE_M = 0.001
DEFAULT_SAFETY = 1.6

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


def default_force_refs(object_name: str, grasp: str, safety: float) -> tuple[float, float, float]:
    """Low, "precarious" references (seed 000 Fig. 10): total normal force = safety * m g / mu,
    half on the thumb, the other half shared by the opposing sensed fingers, and never under
    the FSR's 0.3 N working floor."""
    o = OBJECTS[object_name]
    total = safety * o.mass_kg * GRAVITY / o.friction
    return grip_refs(0.5 * total, grasp)


def grip_refs(thumb_n: float, grasp: str) -> tuple[float, float, float]:
    """Fingertip references for a grip strength given as the thumb's force: the opposing
    sensed fingers share the same force (seed 001 eq. 8 with g = f_th), never under 0.3 N."""
    others = 1 if grasp == "bi" else 2
    thumb = max(thumb_n, 0.3)
    finger = max(thumb_n / others, 0.3)
    return (thumb, finger, finger if grasp != "bi" else 0.0)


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

    def __init__(
        self,
        world: World,
        controller: Controller,
        slip_params: SlipParams | None = None,
        force_ref_n: tuple[float, float, float] | None = None,
        safety_factor: float = DEFAULT_SAFETY,
    ) -> None:
        self.world = world
        self.controller = controller
        self.detector = SlipDetector(slip_params or SlipParams(), world.dt)
        self.safety_factor = safety_factor
        self.obs = Observation()
        self.x_ds = self._plan_inputs()
        self.set_force_refs(force_ref_n)
        self.reset()

    @property
    def object_name(self) -> str:
        return self.world.cfg.object_name

    @property
    def grasp(self) -> str:
        return self.world.cfg.grasp

    def reset(self) -> None:
        """Back to the open hand with the object held by the scene (the weld)."""
        self.world.reset()
        self.controller.reset()
        self.detector.reset()
        obj = self.world.cfg.obj
        self.recorder = MetricsRecorder(self.world.plan.fingers, obj.crush_force_n, self.world.dt)
        self.cmd = Command()
        self.truth: Truth = self.world.truth()

    def set_controller(self, controller: Controller) -> None:
        self.controller = controller

    def set_force_refs(
        self, force_ref_n: tuple[float, float, float] | None
    ) -> tuple[float, float, float]:
        """Set the desired fingertip forces; None restores the object's default."""
        self.custom_force_ref = force_ref_n is not None
        refs = force_ref_n or default_force_refs(self.object_name, self.grasp, self.safety_factor)
        self.obs.force_ref_n[:] = np.array(refs) * self.obs.sensed_active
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
        hand = self.world.cfg.hand
        fingers = plan.fingers
        index, middle, thumb, ring = slider_refs_m(plan, hand)
        ref = np.zeros(N_DOA)
        ref[0], ref[1], ref[2] = index, middle, thumb
        ref[4] = ring + RING_SQUEEZE_M if "ring" in fingers else 0.0
        np.minimum(ref, hand.slider_travel_m, out=ref)
        ref[THUMB_AA] = plan.thumb_aa_rad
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
        ramp = min(t / CLOSE_RAMP_S, 1.0)
        np.multiply(self.x_ds, ramp, out=obs.drive_ref)
        obs.drive_ref[THUMB_AA] = self.x_ds[THUMB_AA] * min(t / (0.5 * CLOSE_RAMP_S), 1.0)
        if not world.released and t >= RELEASE_S:
            world.release()
            self.detector.rearm()
        world.sense(obs)
        obs.slip[:] = self.detector.update(obs.force_n, obs.sensed_active)
        self.cmd = self.controller.step(obs, world.dt)
        world.actuate(self.cmd)
        world.step()
        self.truth = world.truth()
        self.recorder.update(world.time_s, self.truth, obs, self.cmd, world.released)

    def write_row(self, row: np.ndarray) -> None:
        """The current tick as one row of SERIES_COLUMNS."""
        obs, cmd = self.obs, self.cmd
        row[0] = self.world.time_s
        row[1:4] = obs.force_ref_n
        row[4:7] = obs.force_n
        row[7:12] = cmd.drive_target
        row[12:17] = obs.drive_pos
        row[17] = float(obs.slip.any())
        row[18] = cmd.slip_integral_m
        row[19] = self.world.probe_travel_m
        row[20] = self.recorder.m.slip_distance_m
        row[21:24] = self.truth.normal_n


def build_controller(name: str, slip: bool, params: object | None = None) -> Controller:
    """A controller by name with the slip toggle and, if given, its parameters."""
    ctrl = make_controller(name, slip=slip)
    if params is not None:
        ctrl.params = params
    return ctrl
