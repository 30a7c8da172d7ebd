"""The world: the only live MjModel/MjData, stepped with the hand's sensors, the drives and the
perturbations."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from grasplab.core.signals import N_DOA, N_SENSED, THUMB_AA, Command, Observation
from grasplab.sim.caps import touch_places
from grasplab.sim.drag import DragRequest, spring_force
from grasplab.sim.hand import DRIVE_FINGERS, DRIVE_JOINTS, SENSED
from grasplab.sim.mjcf import scene_xml
from grasplab.sim.perturb import Impulse, Perturbation, ProbePush, WristShake
from grasplab.sim.plans import plan_scene
from grasplab.sim.probe import Probe
from grasplab.sim.scene import GraspPlan, SceneConfig
from grasplab.sim.sensing import HandSensors
from grasplab.sim.sensordata import check_sensor_layout
from grasplab.sim.sensors import BaseFtParams, FsrParams
from grasplab.sim.surfaces import SKIN_CONTACTS, SKIN_TILE_M
from grasplab.sim.terms import ModelTerms, finger_joints
from grasplab.sim.tick import NAN_STATE, TIP_STRIDE, TIPS, actuate_drives, state_check, true_normals
from grasplab.sim.truth import Truth, read_truth

_MODEL_TERMS_EVERY = 10  # ticks between updates of the kinematic model terms (5 ms)
_DIVERGENCE_EVERY = 20  # ticks between divergence checks (10 ms)
_SUPPORT_PARK = np.array([-0.3, 0.3, 0.05])
_DIVERGENCE_WARNINGS = (
    (mujoco.mjtWarning.mjWARN_BADQACC, "a bad acceleration"),
    (mujoco.mjtWarning.mjWARN_BADQVEL, "a bad velocity (NaN or huge)"),
    (mujoco.mjtWarning.mjWARN_BADQPOS, "a bad position (NaN or huge)"),
)
_WARNING_IDS = np.array([int(w) for w, _ in _DIVERGENCE_WARNINGS])
_RUNAWAY_QVEL = 1e3  # |qvel| past this (m/s, rad/s) is a runaway
# How long a posed hand settles onto its tendons before its clock starts (World.pose_drives).
POSE_SETTLE_S = 0.2
_QPOS_SIZE = {0: 7, 1: 4, 2: 1, 3: 1}  # mjtJoint: free, ball, slide, hinge


class DivergenceError(RuntimeError):
    """The simulation produced NaN, a bad acceleration, or a runaway velocity."""


class World:
    """One scene stepped at the 2 kHz control rate (0.5 ms, one step per tick).

    Args:
        cfg: what to build.
        plan: the scene's grasp plan (sim.plans.plan_scene; World.build plans and builds).
        fsr: FSR sensor model.
        seed: seeds the sensor noise; same seed, same run.
        ft: the base force sensors' model (a "base-ft" scene's).
    """

    def __init__(
        self,
        cfg: SceneConfig,
        plan: GraspPlan,
        fsr: FsrParams | None = None,
        seed: int = 0,
        ft: BaseFtParams | None = None,
    ) -> None:
        self.cfg = cfg
        self.plan = plan
        self.ft = ft or BaseFtParams()
        # Where the FSRs sit and where a giving wall meets the pads (sim.caps).
        self.fsr_places, self.wall_axes, self.skin_places = touch_places(cfg, plan)
        xml = scene_xml(cfg, plan, self.fsr_places, self.wall_axes, self.skin_places)
        self.xml = xml  # the scene as MJCF (app.export writes it into a recording)
        self.model = mujoco.MjModel.from_xml_string(xml)
        check_sensor_layout(self.model, len(self.wall_axes))
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        m = self.model
        self._drive_dofs = np.array([int(m.jnt_dofadr[m.joint(j).id]) for j in DRIVE_JOINTS])
        self._travel = cfg.hand.slider_travel_m
        aa_lo, aa_hi = m.jnt_range[m.joint("thumb_aa").id]
        self._aa_lo, self._aa_span = float(aa_lo), float(aa_hi - aa_lo)
        self._tip_sites = np.array([m.site(f"{f}_tip").id for f in SENSED])
        self._obj_body = m.body("object").id
        self._weld = m.equality("hold").id
        self._support_home = m.body("support").pos.copy()
        self._support_mocap = int(m.body_mocapid[m.body("support").id])
        self._wrist_act = m.actuator("wrist_servo").id
        fingers = finger_joints(m)
        self._finger_qadr = {f: [int(m.jnt_qposadr[j]) for j in js] for f, js in fingers.items()}
        palm_root = m.body_rootid[m.body("palm").id]
        self._hand_qpos = np.concatenate(
            [
                np.arange(m.jnt_qposadr[j], m.jnt_qposadr[j] + _QPOS_SIZE[m.jnt_type[j]])
                for j in range(m.njnt)
                if m.body_rootid[m.jnt_bodyid[j]] == palm_root
            ]
        ).astype(int)
        drive_range = self.drive_range()
        self._terms = ModelTerms(m, self.data, cfg.hand, self._tip_sites, drive_range)
        drive_span = np.full(N_DOA, self._travel)  # the encoders' (not hi - lo: its digits)
        drive_span[THUMB_AA] = self._aa_span
        self._skin = bool(self.skin_places)
        self._sensors = HandSensors(
            m,
            self.data,
            cfg.hand,
            cfg.force_sensor,
            self._skin,
            drive_range[0],
            drive_span,
            fsr or FsrParams(),
            self.ft,
            seed,
        )
        self._probe = Probe(m, self.data, self._obj_body, cfg.obj)
        # A skin's contacts: each pad's, summed into its truth after every step.
        if self._skin:
            self._skin_adr = [int(m.sensor(f"{f}_skin").adr[0]) for f in SENSED]
        skin_bodies = {b for b in range(m.nbody) if (m.body(b).name or "").startswith("skin_")}
        self._skin_geoms = {g for g in range(m.ngeom) if int(m.geom_bodyid[g]) in skin_bodies}
        fr = cfg.hand.friction
        self._friction = np.array(
            [
                [fr.static_n, fr.coulomb_n, fr.alpha_s_per_m],
                [fr.aa_static_nm, fr.aa_coulomb_nm, fr.aa_alpha_s_per_rad],
            ]
        )
        # Views into MjData's buffers: they stay valid for the life of self.data.
        self._sd = self.data.sensordata
        self._warnings = self.data.warning.number  # MuJoCo's warning counters
        self._qvel = self.data.qvel
        self._qfrc = self.data.qfrc_applied
        self._ctrl = self.data.ctrl
        self.seed = seed
        self.reset()

    @classmethod
    def build(
        cls,
        cfg: SceneConfig,
        fsr: FsrParams | None = None,
        seed: int = 0,
        ft: BaseFtParams | None = None,
    ) -> World:
        """The world of a scene, its grasp planned first (sim.plans.plan_scene: shipped or
        cached, else solved, up to a few seconds).

        Raises:
            SceneError: the hand cannot reach the grasp.
        """
        return cls(cfg, plan_scene(cfg), fsr, seed=seed, ft=ft)

    @property
    def fsr(self) -> FsrParams:
        """The FSRs the hand senses through."""
        return self._sensors.fsr

    def set_fsr(self, fsr: FsrParams) -> None:
        """Sense through these FSRs from the next tick on (their calibrations, offsets,
        noise and how they read the caps)."""
        self._sensors.set_fsr(fsr)

    @property
    def object_body_id(self) -> int:
        return self._obj_body

    @property
    def tip_site_ids(self) -> list[int]:
        """Site ids of the thumb, index and middle fingertip pads."""
        return self._tip_sites.tolist()

    # --- lifecycle -------------------------------------------------------------------------

    def reset(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        weld = self.cfg.start in ("weld", "fixed")
        self.data.eq_active[self._weld] = 1 if weld else 0
        self._probe.reset()
        self.data.mocap_pos[self._support_mocap] = self._support_home if not weld else _SUPPORT_PARK
        mujoco.mj_forward(self.model, self.data)
        self._sensors.reset(self.seed)
        self._tick = 0
        self._perturbations: list[Perturbation] = []
        self.drag: DragRequest | None = None  # the user's drag of the object (sim.drag)
        self.drag_force_n = np.zeros(3)  # what the drag applied at the last tick
        self.released = False
        self.time_s = 0.0

    def pose_drives(self, drive_m: np.ndarray) -> None:
        """Start at rest with the drives at drive_m (DRIVE_JOINTS' order) instead of open:
        each finger on its free closure path where its slider just takes up the tendon
        (seed 000 eq. 9, q2 = c q1), the thumb's rotation at its angle. For a reset scene."""
        m, d, hand = self.model, self.data, self.cfg.hand
        for j, x in zip(DRIVE_JOINTS, drive_m, strict=True):
            d.qpos[m.jnt_qposadr[m.joint(j).id]] = x
        for drive, fingers in DRIVE_FINGERS.items():
            x = float(drive_m[DRIVE_JOINTS.index(f"slider_{drive}")])
            for f in fingers:
                q1 = max(0.0, x - hand.tendon_slack_m) / hand.slider_per_mcp_m(f)
                mcp, pip = self._finger_qadr[f]
                d.qpos[mcp] = min(q1, math.radians(hand.mcp_range_deg))
                d.qpos[pip] = min(hand.pip_curl_ratio * q1, math.radians(hand.pip_range_deg))
        # At rest: the fingers settle onto their tendons (the series springs, the caps, the
        # joint springs and gravity) with the sliders held, then the clock starts at 0 with
        # only the hand's joints moved and nothing in motion.
        start = d.qpos.copy()
        sliders = [int(m.jnt_qposadr[m.joint(j).id]) for j in DRIVE_JOINTS]
        slider_dofs = self._drive_dofs
        for _ in range(round(POSE_SETTLE_S / self.dt)):
            mujoco.mj_step(m, d)
            d.qpos[sliders] = start[sliders]
            d.qvel[slider_dofs] = 0.0
        hand_q = self._hand_qpos
        start[hand_q] = d.qpos[hand_q]
        d.qpos[:] = start
        d.qvel[:] = 0.0
        d.act[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)

    def release(self) -> None:
        """Let go of the object (the weld, or the support drops away): from now on only the
        fingers hold it."""
        start = self.cfg.start
        if start != "fixed":  # a fixed object stays held by the scene
            self.data.eq_active[self._weld] = 0
        if start not in ("free", "fixed"):  # in free space it stays on its support
            self.data.mocap_pos[self._support_mocap] = _SUPPORT_PARK
        self.released = True

    def drive_range(self) -> tuple[np.ndarray, np.ndarray]:
        """Each drive's range in the drives' order: sliders 0 (open) to their travel, m;
        thumb A/A its joint range, rad."""
        lo = np.zeros(N_DOA)
        hi = np.full(N_DOA, self._travel)
        lo[THUMB_AA], hi[THUMB_AA] = self._aa_lo, self._aa_lo + self._aa_span
        return lo, hi

    @property
    def tick_count(self) -> int:
        """Ticks since the last reset."""
        return self._tick

    def add_perturbation(self, p: Perturbation) -> None:
        self._perturbations.append(p)

    def set_drag(self, drag: DragRequest | None) -> None:
        """Hold the object with a drag's spring from the next tick on (None: let go)."""
        self.drag = drag
        if drag is None:
            self.data.xfrc_applied[self._obj_body] = 0.0
            self.drag_force_n = np.zeros(3)

    # --- the hand's own sensors ------------------------------------------------------------

    def sense(self, obs: Observation) -> None:
        """Fill obs with encoder readings, fingertip forces (sim.sensing) and, every 5 ms,
        the model terms (sim.terms)."""
        self._sensors.read(obs, self.time_s)
        obs.time_s = self.time_s
        if self._tick % _MODEL_TERMS_EVERY == 0:
            self._terms.fill(obs)

    def link_force_truth(self, finger: int) -> float:
        """The sum of the normal forces of a sensed finger's contacts with the object, every
        link's, before the filter, N."""
        return self._sensors.link_force_truth(finger)

    def base_force_truth(self, finger: int) -> np.ndarray:
        """The load at a sensed finger's base before the reading's filter and noise: the
        palm's force on the finger, in world axes, less its weight, N."""
        return self._sensors.base_force_truth(finger)

    # --- actuation and stepping ------------------------------------------------------------

    def actuate(self, cmd: Command) -> None:
        """Motor forces to the actuators; the moving part of eq. 19 friction to the drives."""
        f = self._friction
        actuate_drives(cmd.drive_force, self._ctrl, self._qvel, self._drive_dofs, f, self._qfrc)

    def step(self) -> None:
        """Advance one tick: perturbations, mj_step, divergence check every 10 ms."""
        if self._perturbations or self.drag is not None:
            self._apply_perturbations()
        mujoco.mj_step(self.model, self.data)
        if self._skin:
            self._sum_skin_contacts()
        self._tick += 1
        self.time_s = self._tick * self.dt
        if self._tick % _DIVERGENCE_EVERY == 0:
            self.check_divergence()

    def _sum_skin_contacts(self) -> None:
        """A pad on a skin touches several tiles: its truth (sensordata's pad contact, the
        strongest) becomes their sum, normal and tangential (the tiles' frames lie within
        a few degrees of each other), so every reader of the truth sees the pad's whole load."""
        sd = self._sd
        for k in range(N_SENSED):
            a, o = self._skin_adr[k], TIPS + k * TIP_STRIDE
            forces = sd[a : a + 3 * SKIN_CONTACTS].reshape(SKIN_CONTACTS, 3)
            sd[o + 1 : o + 4] = forces.sum(axis=0)

    def contact_patch_m2(self, finger: int) -> float:
        """The area of a sensed pad's contact with a skin: its tiles pressed by that pad (a
        rigid or compliant object's contact has no area here: 0), m^2."""
        if not self._skin:
            return 0.0
        m, d = self.model, self.data
        pad = m.geom(f"{SENSED[finger]}_pad").id
        tiles = set()
        for i in range(d.ncon):
            c = d.contact[i]
            other = int(c.geom2 if c.geom1 == pad else c.geom1)
            if pad in (c.geom1, c.geom2) and c.dist < 0.0 and other in self._skin_geoms:
                tiles.add(other)
        return len(tiles) * SKIN_TILE_M**2

    def check_divergence(self) -> None:
        # MuJoCo resets the state itself on a NaN or huge qpos/qvel (and warns): count that
        # as a divergence too, or the run would go on from qpos0 as if nothing happened.
        d = self.data
        code = state_check(d.qpos, d.qvel, self._warnings, _WARNING_IDS, _RUNAWAY_QVEL)
        if code == 0:
            return
        t = f"at t={self.time_s:.4f} s"
        if code <= len(_DIVERGENCE_WARNINGS):
            raise DivergenceError(f"MuJoCo reported {_DIVERGENCE_WARNINGS[code - 1][1]} {t}")
        what = "NaN in the state" if code == NAN_STATE else "runaway velocity"
        raise DivergenceError(f"{what} {t}")

    # --- perturbations ---------------------------------------------------------------------

    def _apply_perturbations(self) -> None:
        t = self.time_s
        d = self.data
        live: list[Perturbation] = []
        d.xfrc_applied[self._obj_body] = 0.0
        for p in self._perturbations:
            if t < p.onset_s:
                live.append(p)
                continue
            if isinstance(p, ProbePush):
                if self._probe.push(p, t):
                    live.append(p)
            elif isinstance(p, WristShake):
                d.ctrl[self._wrist_act] = p.angle_rad(t)
                if t < p.end_s:
                    live.append(p)
            elif isinstance(p, Impulse) and t < p.end_s:
                d.xfrc_applied[self._obj_body, :3] = p.force_n
                live.append(p)
        self._perturbations = live
        if self.drag is not None:
            force, torque = spring_force(self.model, d, self._obj_body, self.drag)
            d.xfrc_applied[self._obj_body, :3] += force
            d.xfrc_applied[self._obj_body, 3:] += torque
            self.drag_force_n = force

    @property
    def probe_travel_m(self) -> float:
        """How far the probe's tip has moved along the push, m."""
        return self._probe.travel_m

    @property
    def probe_force_n(self) -> float:
        """The arm's force along the push, N."""
        return self._probe.force_n

    @property
    def probe_travel_max_m(self) -> float:
        """The most of probe_travel_m over the trial, m."""
        return self._probe.travel_max_m

    @property
    def probe_force_max_n(self) -> float:
        """The most of probe_force_n over the trial, N."""
        return self._probe.force_max_n

    # --- ground truth ----------------------------------------------------------------------

    @property
    def sensordata(self) -> np.ndarray:
        """MuJoCo's sensordata (layout: sim.tick), where the ground truth is read."""
        return self._sd

    def true_normals(self, out: np.ndarray) -> None:
        """Each sensed pad's true normal force into out (thumb, index, middle)."""
        true_normals(self._sd, out)

    def truth(self) -> Truth:
        return read_truth(self._sd)
