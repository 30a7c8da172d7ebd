"""The world: the only live MjModel/MjData, the hand's sensors, the drives and perturbations."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from grasplab.core.signals import N_DOA, N_SENSED, Command, HandGeometry, Observation
from grasplab.sim import vec3
from grasplab.sim.caps import touch_places
from grasplab.sim.hand import DRIVE_FINGERS, DRIVE_JOINTS, FINGER_NAMES, SENSED, HandParams
from grasplab.sim.perturb import DIRECTIONS, Impulse, Perturbation, ProbePush, WristShake
from grasplab.sim.plans import plan_grasp
from grasplab.sim.scene import (
    PROBE_JOINTS,
    PROBE_PARK_M,
    PROBE_RADIUS_M,
    SKIN_CONTACTS,
    SKIN_TILE_M,
    GraspPlan,
    SceneConfig,
    SceneError,
    scene_xml,
)
from grasplab.sim.sensors import LINK_CONTACTS, LINKS_FILTER_S, BaseFtParams, FsrParams
from grasplab.sim.tick import (
    FLOOR,
    FOUND,
    NAN_STATE,
    OBJ_POS,
    PALM,
    SENSE_STATE,
    TIP_STRIDE,
    TIPS,
    WEIGHT,
    actuate_drives,
    model_terms,
    sense_hand,
    sensor_layout,
    state_check,
    true_normals,
)

_MODEL_TERMS_EVERY = 10  # ticks between updates of the kinematic model terms (5 ms)
_SUPPORT_PARK = np.array([-0.3, 0.3, 0.05])
_DIVERGENCE_WARNINGS = (
    (mujoco.mjtWarning.mjWARN_BADQACC, "a bad acceleration"),
    (mujoco.mjtWarning.mjWARN_BADQVEL, "a bad velocity (NaN or huge)"),
    (mujoco.mjtWarning.mjWARN_BADQPOS, "a bad position (NaN or huge)"),
)
_WARNING_IDS = np.array([int(w) for w, _ in _DIVERGENCE_WARNINGS])
_RUNAWAY_QVEL = 1e3  # |qvel| past this (m/s, rad/s) is a runaway


def hand_geometry(hand: HandParams) -> HandGeometry:
    """The hand's build as its laws know it (controllers.interface.HandGeometry)."""
    middle = next(f for f in hand.fingers if f.name == "middle")
    index = next(f for f in hand.fingers if f.name == "index")
    # The thumb's MCP sits the metacarpal below its A/A hinge.
    thumb_z = hand.thumb.base_m[2] - hand.thumb_metacarpal_m
    pad = hand.pad_radius_ratio
    return HandGeometry(
        middle_base_xz_m=(middle.base_m[0], middle.base_m[2]),
        thumb_base_xz_m=(hand.thumb.base_m[0], thumb_z),
        pad_radius_m=(hand.thumb.radius_m * pad, index.radius_m * pad, middle.radius_m * pad),
        tendon_slack_m=hand.tendon_slack_m,
    )


class DivergenceError(RuntimeError):
    """The simulation produced NaN, a bad acceleration, or a runaway velocity."""


@dataclass(frozen=True)
class Truth:
    """Ground truth for evaluation only: never handed to a controller.

    Per sensed fingertip (thumb, index, middle): normal and tangential contact force and
    the object's slip speed relative to the pad. Per finger: in contact with the object.
    """

    normal_n: tuple[float, ...]
    tangential_n: tuple[float, ...]
    slip_speed_mps: tuple[float, ...]
    tip_contact: tuple[bool, ...]
    finger_contact: tuple[bool, ...]
    palm_contact: bool
    floor_contact: bool
    object_pos_palm_m: tuple[float, float, float]

    def sensordata(self) -> np.ndarray:
        """This truth in sensordata's layout (sim.tick), as the metrics read it: for a truth
        made by hand (the tick reads the world's own sensordata)."""
        sd = np.zeros(OBJ_POS.stop)
        for k in range(N_SENSED):
            o = TIPS + k * TIP_STRIDE
            sd[o] = float(self.tip_contact[k])
            sd[o + 1 : o + 3] = self.normal_n[k], self.tangential_n[k]
            sd[o + 5] = self.slip_speed_mps[k]
        sd[FOUND : FOUND + len(self.finger_contact)] = self.finger_contact
        sd[PALM], sd[FLOOR] = self.palm_contact, self.floor_contact
        sd[OBJ_POS] = self.object_pos_palm_m
        return sd


def check_sensor_layout(model: mujoco.MjModel, n_walls: int) -> None:
    """The model's fixed sensors where the tick's kernels read them (sim.tick.sensor_layout).

    Raises:
        SceneError: a sensor is out of place (the scene's XML and the layout disagree).
    """
    want = sensor_layout(n_walls)
    have = [int(a) for a in model.sensor_adr[: len(want)]]
    if have != want:
        at = next(i for i, (a, b) in enumerate(zip(have, want, strict=False)) if a != b)
        raise SceneError(
            f"sensordata layout: sensor {at} starts at {have[at]}, the tick reads it at "
            f"{want[at]} (sim.tick's layout and sim.scene._sensors_xml disagree)"
        )


# How long a posed hand settles onto its tendons before its clock starts (World.pose_drives).
POSE_SETTLE_S = 0.2
_QPOS_SIZE = {0: 7, 1: 4, 2: 1, 3: 1}  # mjtJoint: free, ball, slide, hinge


class World:
    """One scene stepped at the 2 kHz control rate (0.5 ms, one step per tick).

    Args:
        cfg: what to build.
        fsr: FSR sensor model.
        seed: seeds the sensor noise; same seed, same run.
    """

    def __init__(
        self,
        cfg: SceneConfig,
        fsr: FsrParams | None = None,
        seed: int = 0,
        ft: BaseFtParams | None = None,
    ) -> None:
        self.cfg = cfg
        self.fsr = fsr or FsrParams()
        self.ft = ft or BaseFtParams()
        self.plan: GraspPlan = plan_grasp(cfg.object_name, cfg.grasp, cfg.hand)
        # Where the FSRs sit and where a giving wall meets the pads (sim.caps).
        self.fsr_places, self.wall_axes, self.skin_places = touch_places(cfg, self.plan)
        xml = scene_xml(cfg, self.plan, self.fsr_places, self.wall_axes, self.skin_places)
        self.model = mujoco.MjModel.from_xml_string(xml)
        check_sensor_layout(self.model, len(self.wall_axes))
        self.data = mujoco.MjData(self.model)
        self.dt = float(self.model.opt.timestep)
        m = self.model
        self._drive_dofs = np.array([int(m.jnt_dofadr[m.joint(j).id]) for j in DRIVE_JOINTS])
        self._travel = cfg.hand.slider_travel_m
        aa_lo, aa_hi = m.jnt_range[m.joint("thumb_aa").id]
        self._aa_lo, self._aa_span = float(aa_lo), float(aa_hi - aa_lo)
        self._tip_sites = np.array([m.site(f"{f}_tip").id for f in ("thumb", "index", "middle")])
        self._obj_body = m.body("object").id
        self._palm_body = m.body("palm").id
        self._weld = m.equality("hold").id
        self._support_home = m.body("support").pos.copy()
        self._probe_body = m.body("probe").id
        probe_joints = [m.joint(j).id for j in PROBE_JOINTS]
        self._probe_qpos = np.array([int(m.jnt_qposadr[j]) for j in probe_joints])
        self._probe_dofs = np.array([int(m.jnt_dofadr[j]) for j in probe_joints])
        self._probe_act = np.array([m.actuator(j).id for j in PROBE_JOINTS])
        self._support_mocap = int(m.body_mocapid[m.body("support").id])
        self._wrist_act = m.actuator("wrist_servo").id
        fingers = {f: (m.joint(f"{f}_mcp").id, m.joint(f"{f}_pip").id) for f in FINGER_NAMES}
        self._finger_dofs = {f: [int(m.jnt_dofadr[j]) for j in js] for f, js in fingers.items()}
        self._finger_qadr = {f: [int(m.jnt_qposadr[j]) for j in js] for f, js in fingers.items()}
        palm_root = m.body_rootid[self._palm_body]
        self._hand_qpos = np.concatenate(
            [
                np.arange(m.jnt_qposadr[j], m.jnt_qposadr[j] + _QPOS_SIZE[m.jnt_type[j]])
                for j in range(m.njnt)
                if m.body_rootid[m.jnt_bodyid[j]] == palm_root
            ]
        ).astype(int)
        self._finger_k = {f: m.jnt_stiffness[list(js)].copy() for f, js in fingers.items()}
        self._r = {f: np.array(cfg.hand.pulleys(f)) for f in FINGER_NAMES}
        self._jacs = np.zeros((3, 3, m.nv))  # each pad site's translational Jacobian
        self._constants_in: Observation | None = None  # the observation that has them
        self._model_maps()
        self._geometry = hand_geometry(cfg.hand)
        self._drive_lo = self.drive_range()[0]
        self._drive_span = np.full(N_DOA, self._travel)
        self._drive_span[3] = self._aa_span
        self._cap_joints = np.array(
            [[m.joint(f"{f}_cap_{j}").id for j in ("n", "t1", "t2")] for f in SENSED]
        )
        self.set_fsr(self.fsr)
        self._base_ft = cfg.force_sensor == "base-ft"
        if self._base_ft:  # the finger-base force sensors (sim.sensors.FORCE_SENSORS)
            self._ft_adr = [int(m.sensor(f"{f}_base_force").adr[0]) for f in SENSED]
            self._ft_site = [m.site(f"{f}_base").id for f in SENSED]
            # The tare: what each base carries of its finger's own weight at rest.
            bodies = [m.site_bodyid[i] for i in self._ft_site]
            self._ft_weight = [-m.body_subtreemass[b] * m.opt.gravity for b in bodies]
        self._links = cfg.force_sensor == "links"
        if self._links:  # the per-link tactile sums (sim.sensors.FORCE_SENSORS)
            self._link_adr = [int(m.sensor(f"{f}_links").adr[0]) for f in SENSED]
        # A skin's contacts: each pad's, summed into its truth after every step.
        self._skin = bool(self.skin_places)
        self._link_n = SKIN_CONTACTS if self._skin else LINK_CONTACTS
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

    def set_fsr(self, fsr: FsrParams) -> None:
        """Sense through these FSRs from the next tick on (their calibrations, offsets,
        noise and how they read the caps)."""
        self.fsr = fsr
        self._fsr_cal = fsr.table()
        lag = self.dt / (fsr.lag_s + self.dt)  # the cap's first-order lag, per tick
        head = [fsr.noise_v, fsr.threshold_n, fsr.range_n, lag]
        hand = self.cfg.hand
        k_n, k_t = hand.cap_normal_n_per_m, hand.cap_normal_n_per_m * hand.cap_shear_ratio
        along_contact = 1.0 if fsr.reads == "contact" else 0.0
        cap = [k_n, k_t, fsr.active_radius_m, fsr.load_spread_radius_m, along_contact]
        self._fsr_row = np.array(head + list(fsr.offset_v) + list(fsr.drift_v_per_s) + cap)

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
        self._park_probe()
        self.data.mocap_pos[self._support_mocap] = self._support_home if not weld else _SUPPORT_PARK
        mujoco.mj_forward(self.model, self.data)
        self._rng = np.random.default_rng(self.seed)
        self._noise = self._rng.standard_normal((4096, N_SENSED))
        self._noise_i = 0
        self._tick = 0
        # Last encoder readings, filtered velocities, force through each cap's lag, each
        # FSR's contact weight (a centred contact's until one is made).
        self._sense_state = np.zeros(SENSE_STATE)
        self._sense_state[WEIGHT:SENSE_STATE] = 1.0
        self._ft_state = np.zeros(N_SENSED)  # each base reading through its low-pass
        self._perturbations: list[Perturbation] = []
        self._probe_origin: np.ndarray | None = None  # where the push started
        self._probe_u = np.zeros(3)  # and the unit direction it moves along
        self.probe_travel_m = 0.0  # how far the probe's tip has moved along the push, m
        self.probe_force_n = 0.0  # the arm's force along the push, N
        self.probe_travel_max_m = 0.0  # the most of each over the trial
        self.probe_force_max_n = 0.0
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
        lo = np.zeros(5)
        hi = np.full(5, self._travel)
        lo[3], hi[3] = self._aa_lo, self._aa_lo + self._aa_span
        return lo, hi

    @property
    def tick_count(self) -> int:
        """Ticks since the last reset."""
        return self._tick

    def add_perturbation(self, p: Perturbation) -> None:
        self._perturbations.append(p)

    # --- the hand's own sensors ------------------------------------------------------------

    def sense(self, obs: Observation) -> None:
        """Fill obs with encoder readings, FSR forces and (every 5 ms) the model terms: one
        compiled call over sensordata (sim.tick.sense_hand)."""
        if self._noise_i >= len(self._noise):
            self._noise = self._rng.standard_normal((4096, N_SENSED))
            self._noise_i = 0
        sense_hand(
            self._sd,
            self._sense_state,
            self._drive_lo,
            self._drive_span,
            self._fsr_cal,
            self._fsr_row,
            self._noise,
            self._noise_i,
            self.time_s,
            self.dt,
            self.data.xaxis,
            self._cap_joints,
            obs.drive_pos,
            obs.drive_vel,
            obs.force_n,
        )
        if self._base_ft:
            self._base_forces(obs.force_n, self._noise[self._noise_i])
        elif self._links:
            self._link_forces(obs.force_n)
        self._noise_i += 1
        obs.time_s = self.time_s
        if self._tick % _MODEL_TERMS_EVERY == 0:
            self._model_terms(obs)

    def _base_forces(self, out: np.ndarray, noise: np.ndarray) -> None:
        """Seed 003's grasping force of each sensed finger from the force sensor at its base:
        the force the palm exerts on the finger, in world axes, less the finger's weight
        (the tare), its magnitude through the low-pass, plus noise, zero under the threshold."""
        alpha = self.ft.alpha(self.dt)
        for k in range(N_SENSED):
            load = self.base_force_truth(k)
            mag = float(np.sqrt(load @ load))
            self._ft_state[k] += alpha * (mag - self._ft_state[k])
            v = self._ft_state[k] + self.ft.noise_n * noise[k]
            out[k] = v if v >= self.ft.threshold_n else 0.0

    def _link_forces(self, out: np.ndarray) -> None:
        """Seed 002's tactile sum of each sensed finger: the normal forces of its contacts
        with the object over all its links, through the 0.1 s low-pass (the state shared
        with the base sensors': one reading model at a time)."""
        alpha = self.dt / (LINKS_FILTER_S + self.dt)
        for k in range(N_SENSED):
            total = self.link_force_truth(k)
            self._ft_state[k] += alpha * (total - self._ft_state[k])
            out[k] = self._ft_state[k]

    def link_force_truth(self, finger: int) -> float:
        """The sum of the normal forces of a sensed finger's contacts with the object, every
        link's, before the filter, N."""
        a, sd = self._link_adr[finger], self._sd
        return float(sum(sd[a + 3 * i] for i in range(self._link_n)))

    def base_force_truth(self, finger: int) -> np.ndarray:
        """The load at a sensed finger's base before the reading's filter and noise: the
        palm's force on the finger, in world axes, less its weight, N."""
        a = self._ft_adr[finger]
        rot = self.data.site_xmat[self._ft_site[finger]].reshape(3, 3)
        return rot @ self._sd[a : a + 3] - self._ft_weight[finger]

    def _model_maps(self) -> None:
        """Constant maps from joint space to slider level: with x_s = slack + r1 q1 + r2 q2
        (eq. 9), a joint torque tau maps to the slider force (r . tau) / (r . r), r the
        finger's pulleys."""
        m = self.model
        r = {f: v / float(v @ v) for f, v in self._r.items()}
        self._w_bias = np.zeros((N_DOA, m.nv))  # qfrc_bias -> T_g per drive
        self._w_spring = np.zeros((N_DOA, m.nq))  # qpos - qpos_spring -> T_e per drive
        for drive, doa in zip(DRIVE_FINGERS, (0, 1, 2, 4), strict=True):
            for f in DRIVE_FINGERS[drive]:
                self._w_bias[doa, self._finger_dofs[f]] += r[f]
                self._w_spring[doa, self._finger_qadr[f]] += r[f] * self._finger_k[f]
        self._w_tip = np.zeros((N_SENSED, m.nv))  # dof weights of each sensed finger
        for k, f in enumerate(("thumb", "index", "middle")):
            self._w_tip[k, self._finger_dofs[f]] = r[f]

    def _model_terms(self, obs: Observation) -> None:
        """Gravity T_g and spring T_e at slider level, and the tip-force-to-slider map
        (the J^T f_a term of seed 000 eq. 10), from the hand's kinematic model."""
        m, d = self.model, self.data
        for k, site in enumerate(self._tip_sites):
            mujoco.mj_jacSite(m, d, self._jacs[k], None, site)
        model_terms(
            obs.floats,
            self._w_bias,
            d.qfrc_bias,
            self._w_spring,
            d.qpos,
            m.qpos_spring,
            self._jacs,
            self._w_tip,
            self._tip_sites,
            d.site_xmat,
            d.site_xpos,
            self._palm_body,
            d.xmat,
            d.xpos,
        )
        if obs is not self._constants_in:  # what the hand knows of its build: once
            self._constants(obs)

    def _constants(self, obs: Observation) -> None:
        """The drives' ranges, compliance and stiction and the hand's geometry into obs."""
        obs.drive_min[:] = 0.0
        obs.drive_min[3] = self._aa_lo
        obs.drive_max[:] = self._travel
        obs.drive_max[3] = self._aa_lo + self._aa_span
        obs.hand = self._geometry
        hand = self.cfg.hand
        obs.drive_compliance_m_per_n[:] = 1.0 / hand.cable_stiffness_n_per_m
        obs.drive_compliance_m_per_n[3] = 0.0
        obs.drive_stiction[:] = hand.friction.static_n
        obs.drive_stiction[3] = hand.friction.aa_static_nm
        self._constants_in = obs

    # --- actuation and stepping ------------------------------------------------------------

    def actuate(self, cmd: Command) -> None:
        """Motor forces to the actuators; the moving part of eq. 19 friction to the drives."""
        f = self._friction
        actuate_drives(cmd.drive_force, self._ctrl, self._qvel, self._drive_dofs, f, self._qfrc)

    def step(self) -> None:
        """Advance one tick: perturbations, mj_step, divergence check every 10 ms."""
        if self._perturbations:
            self._apply_perturbations()
        mujoco.mj_step(self.model, self.data)
        if self._skin:
            self._sum_skin_contacts()
        self._tick += 1
        self.time_s = self._tick * self.dt
        if self._tick % 20 == 0:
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
                if self._push(p, t):
                    live.append(p)
            elif isinstance(p, WristShake):
                d.ctrl[self._wrist_act] = p.angle_rad(t)
                if t < p.end_s:
                    live.append(p)
            elif isinstance(p, Impulse) and t < p.end_s:
                d.xfrc_applied[self._obj_body, :3] = p.force_n
                live.append(p)
        self._perturbations = live

    def _push(self, p: ProbePush, t: float) -> bool:
        """Command the arm along the push's stroke (sim.perturb.ProbeArm: the tool follows
        through its spring-damper, so it lags and stalls against a grasp that resists); True
        while the push is still going on."""
        m, d = self.model, self.data
        if self._probe_origin is None:
            u0 = np.array(DIRECTIONS[p.direction])
            a = np.array([u0[1], u0[2], u0[0]]) if abs(u0[2]) < 0.9 else np.array([1.0, 0, 0])
            b = np.cross(u0, a)
            u = u0 + math.tan(p.tilt_rad[0]) * a + math.tan(p.tilt_rad[1]) * b
            u /= vec3.norm(u)  # not np.linalg.norm: BLAS's digits differ by CPU (sim.vec3)
            # Start gap_m short of the object's face along u, offset across it.
            o = self.cfg.obj
            ext = abs(u0[0]) * o.half_extent(0) + abs(u0[1]) * o.half_extent(1)
            ext += abs(u0[2]) * o.half_extent(2)
            centre = d.xpos[self._obj_body]
            start = centre - u * (ext + PROBE_RADIUS_M + p.gap_m)
            start = start + p.offset_m[0] * a + p.offset_m[1] * b
            self._probe_origin, self._probe_u = start, u
            # The tool frame: its z (the shaft, behind the tip) onto -u; it pushes along -z.
            quat = np.zeros(4)
            mujoco.mju_quatZ2Vec(quat, -u)
            m.body_pos[self._probe_body] = start
            m.body_quat[self._probe_body] = quat
            d.qpos[self._probe_qpos] = 0.0
            d.qvel[self._probe_dofs] = 0.0
        if t >= p.end_s:
            self._park_probe()
            return False
        act = self._probe_act
        d.ctrl[act] = 0.0
        d.ctrl[act[2]] = -p.travel(t)
        self.probe_travel_m = -float(d.qpos[self._probe_qpos[2]])
        self.probe_force_n = -float(d.actuator_force[act[2]])
        self.probe_travel_max_m = max(self.probe_travel_max_m, self.probe_travel_m)
        self.probe_force_max_n = max(self.probe_force_max_n, self.probe_force_n)
        return True

    def _park_probe(self) -> None:
        """The probe back to its place away from the hand, at rest."""
        m, d = self.model, self.data
        m.body_pos[self._probe_body] = PROBE_PARK_M
        m.body_quat[self._probe_body] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[self._probe_qpos] = 0.0
        d.qvel[self._probe_dofs] = 0.0
        d.ctrl[self._probe_act] = 0.0
        self._probe_origin = None
        self.probe_travel_m = 0.0
        self.probe_force_n = 0.0

    # --- ground truth ----------------------------------------------------------------------

    @property
    def sensordata(self) -> np.ndarray:
        """MuJoCo's sensordata (layout: sim.tick), where the ground truth is read."""
        return self._sd

    def true_normals(self, out: np.ndarray) -> None:
        """Each sensed pad's true normal force into out (thumb, index, middle)."""
        true_normals(self._sd, out)

    def truth(self) -> Truth:
        v = self._sd.tolist()
        normal, tangential, slip, tip = [], [], [], []
        for k in range(3):
            o = TIPS + k * TIP_STRIDE
            found = v[o] > 0.0
            normal.append(v[o + 1] if v[o + 1] > 0.0 else 0.0)
            tangential.append(math.hypot(v[o + 2], v[o + 3]))
            slip.append(math.hypot(v[o + 5], v[o + 6]) if found else 0.0)
            tip.append(found)
        return Truth(
            normal_n=tuple(normal),
            tangential_n=tuple(tangential),
            slip_speed_mps=tuple(slip),
            tip_contact=tuple(tip),
            finger_contact=tuple(x > 0.0 for x in v[FOUND : FOUND + 5]),
            palm_contact=v[PALM] > 0.0,
            floor_contact=v[FLOOR] > 0.0,
            object_pos_palm_m=(v[OBJ_POS.start], v[OBJ_POS.start + 1], v[OBJ_POS.start + 2]),
        )
