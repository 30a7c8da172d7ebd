"""The world's per-tick kernels: the hand's sensors from MuJoCo's sensordata, the model
terms, the drives' friction into qfrc_applied. One compiled call each, no allocation
(core.jit)."""

from __future__ import annotations

import math

import numpy as np

from grasplab.core.jit import kernel
from grasplab.core.signals import O_ELASTIC, O_GRAVITY, O_TIP_NORMAL, O_TIP_POS, O_TIP_TO_DRIVE
from grasplab.sim.drive import assist_force, encoder_reading
from grasplab.sim.sensors import fsr_area_weight, fsr_read

# Layout of sensordata, as written by sim.sensordata.sensors_xml: the five drives' positions
# (0-4) and velocities (5-9), then per sensed pad:
TIPS = 10
TIP_STRIDE = 7  # found, force (n, t1, t2), linvel (n, t1, t2)
FOUND = TIPS + 3 * TIP_STRIDE  # then each finger's contact, the palm's, the floor's
PALM, FLOOR = FOUND + 5, FOUND + 6
OBJ_POS = slice(FLOOR + 1, FLOOR + 4)  # then the object's orientation (4)
# Then per sensed pad, for its FSR: the contact's position (3) and normal (3), the FSR
# centre's position (3), the cap's slides (normal, across, across).
CAPS = OBJ_POS.stop + 4
CAP_STRIDE = 12
CAP_CONTACT, CAP_NORMAL, CAP_FSR, CAP_PRESS = 0, 3, 6, 9
# Then, for an object whose wall gives (sim.objects.Wall), how far each sensed pad's plate is
# pressed in (thumb, index, middle); a rigid object's sensordata ends before.
WALL = CAPS + 3 * CAP_STRIDE


def sensor_layout(n_walls: int) -> list[int]:
    """Where sim.sensordata.sensors_xml's fixed sensors start in sensordata, in their order, by
    the layout above (a scene's named sensors follow them); World checks its model against
    it, so that a sensor added out of place fails at build time, not as wrong readings."""
    out = list(range(TIPS))  # the drives' positions and velocities
    out += [TIPS + k * TIP_STRIDE for k in range(3)]
    out += [FOUND + i for i in range(5)] + [PALM, FLOOR, OBJ_POS.start, OBJ_POS.stop]
    for k in range(3):
        o = CAPS + k * CAP_STRIDE
        out += [o + CAP_CONTACT, o + CAP_FSR] + [o + CAP_PRESS + j for j in range(3)]
    return out + [WALL + k for k in range(n_walls)]


# The sensor model's state, one float array: last encoder readings, filtered velocities,
# the force through each cap's lag, each FSR's last contact weight.
ENC_PREV, VEL_F, CAP, WEIGHT, SENSE_STATE = 0, 5, 10, 13, 16
# The FSR row's entries (sim.sensing.HandSensors._fsr_row): noise, threshold, range, lag
# factor, offsets (3), drifts (3), the caps' normal and shear stiffness, the FSR's active
# radius, the caps' load spread, and which load the FSR reads (1: normal to the contact, 0:
# normal to the sensor).
FSR_OFFSET, FSR_DRIFT, FSR_CAP_K, FSR_CAP_KT, FSR_RADIUS, FSR_SPREAD, FSR_ALONG_CONTACT = (
    4,
    7,
    10,
    11,
    12,
    13,
    14,
)
VEL_BETA = 0.118  # 1 - exp(-2 pi 40 Hz * 0.5 ms): the firmware's 40 Hz velocity low-pass


@kernel
def sense_hand(
    sd: np.ndarray,
    state: np.ndarray,
    lo: np.ndarray,
    span: np.ndarray,
    cal: np.ndarray,
    fsr: np.ndarray,
    noise: np.ndarray,
    noise_i: int,
    t: float,
    dt: float,
    cap_axes: np.ndarray,
    cap_joints: np.ndarray,
    drive_pos: np.ndarray,
    drive_vel: np.ndarray,
    force_n: np.ndarray,
) -> None:
    """One tick of the hand's own sensors into drive_pos, drive_vel and force_n.

    Encoders: each drive's position on the 8-bit grid of its range (seed 000: "between 0 and
    255"); velocity: the differenced reading through a 40 Hz first-order low-pass (firmware
    side). FSRs: the silicone cap's spring force, the load it carries normal to the contact
    (the three slides' springs, k x along each slide's axis, on the contact's normal), or,
    with the other reading, along the FSR's own normal alone (k_n x_n); the share of it on
    the active disc where the contact lies (sim.sensors.fsr_area_weight; the last contact's
    while none); through the cap's first-order lag (its creep); then eq. 11 with the
    bridge's offset and noise.

    Args:
        sd: MuJoCo's sensordata (layout above).
        state: the sensor model's state (ENC_PREV, VEL_F, CAP), updated.
        lo, span: each drive's range.
        cal: the three calibrations' rows (FsrParams.table()).
        fsr: the FSR row (FSR_* above): noise_v, threshold, range, the cap's lag factor
            dt / (lag + dt), each bridge's offset (V) and its drift (V/s), the caps' k_n and
            k_t (N/m), the FSR's active radius and the caps' load spread (m), and 1 to read
            the load normal to the contact, 0 along the sensor's normal.
        noise, noise_i: a table of standard-normal draws (three a row) and this tick's row.
        t: the time of the reading, s.
        cap_axes, cap_joints: MuJoCo's joint axes in the world (MjData.xaxis) and each
            sensed cap's three slide joints (normal, across, across), ids into them.
    """
    prev, vel, cap = state[ENC_PREV:VEL_F], state[VEL_F:CAP], state[CAP:WEIGHT]
    weight = state[WEIGHT:SENSE_STATE]
    inv_dt = 1.0 / dt
    for i in range(5):
        x = encoder_reading(sd[i], lo[i], span[i])
        vel[i] += VEL_BETA * ((x - prev[i]) * inv_dt - vel[i])
        prev[i] = x
        drive_pos[i] = x
        drive_vel[i] = vel[i]
    a = fsr[3]
    for k in range(3):
        o = CAPS + k * CAP_STRIDE
        if sd[TIPS + k * TIP_STRIDE] > 0.0:  # in contact: where it lies on the FSR
            dx = sd[o + CAP_CONTACT] - sd[o + CAP_FSR]
            dy = sd[o + CAP_CONTACT + 1] - sd[o + CAP_FSR + 1]
            dz = sd[o + CAP_CONTACT + 2] - sd[o + CAP_FSR + 2]
            dist = math.sqrt(dx * dx + dy * dy + dz * dz)
            weight[k] = fsr_area_weight(dist, fsr[FSR_RADIUS], fsr[FSR_SPREAD])
        if fsr[FSR_ALONG_CONTACT] > 0.0 and sd[TIPS + k * TIP_STRIDE] > 0.0:
            # The springs' push on the pad, k x along each slide's axis the other way (a
            # slide pressed in pushes the pad out), on the contact's normal (pad to object).
            load = 0.0
            for j in range(3):
                stiff = fsr[FSR_CAP_K] if j == 0 else fsr[FSR_CAP_KT]
                axis = cap_axes[cap_joints[k, j]]
                along = (
                    axis[0] * sd[o + CAP_NORMAL]
                    + axis[1] * sd[o + CAP_NORMAL + 1]
                    + axis[2] * sd[o + CAP_NORMAL + 2]
                )
                load -= stiff * sd[o + CAP_PRESS + j] * along
        else:
            load = fsr[FSR_CAP_K] * sd[o + CAP_PRESS]
        fn = load * weight[k] if load > 0.0 else 0.0
        cap[k] += a * (fn - cap[k])
        offset = fsr[FSR_OFFSET + k] + fsr[FSR_DRIFT + k] * t
        draw = noise[noise_i, k]
        force_n[k] = fsr_read(cal[k], fsr[0], fsr[1], fsr[2], cap[k], draw, offset)


@kernel
def actuate_drives(
    drive_force: np.ndarray,
    ctrl: np.ndarray,
    qvel: np.ndarray,
    dofs: np.ndarray,
    friction: np.ndarray,
    qfrc: np.ndarray,
) -> None:
    """The motor forces to the drives' actuators (ctrl's first five), and the moving part of
    seed 003 eq. 19 on each drive's dof (sim.drive.assist_force); friction rows (T_s, T_c,
    alpha): the sliders', then the thumb A/A hinge's (drive 3)."""
    for i in range(5):
        ctrl[i] = drive_force[i]
    for i in range(5):
        dof = dofs[i]
        v = qvel[dof]
        r = 1 if i == 3 else 0
        if v == 0.0:
            qfrc[dof] = 0.0
        else:
            qfrc[dof] = assist_force(friction[r, 0], friction[r, 1], friction[r, 2], v)


@kernel
def true_normals(sd: np.ndarray, out: np.ndarray) -> None:
    """Each sensed pad's true normal contact force (0 off contact), thumb, index, middle."""
    for k in range(3):
        fn = sd[TIPS + k * TIP_STRIDE + 1]
        out[k] = fn if fn > 0.0 else 0.0


@kernel
def model_terms(
    obs_f: np.ndarray,
    w_bias: np.ndarray,
    qfrc_bias: np.ndarray,
    w_spring: np.ndarray,
    qpos: np.ndarray,
    qpos_spring: np.ndarray,
    jac: np.ndarray,
    w_tip: np.ndarray,
    tip_sites: np.ndarray,
    site_xmat: np.ndarray,
    site_xpos: np.ndarray,
    palm: int,
    xmat: np.ndarray,
    xpos: np.ndarray,
) -> None:
    """The hand's model terms into the observation's floats (sim.terms.ModelTerms.fill): gravity
    T_g and spring T_e at slider level (w_bias qfrc_bias, w_spring (qpos - qpos_spring)),
    each sensed pad's J^T n on its slider, and the pads' centres and outward normals in the
    palm frame.

    Args:
        jac: each pad site's translational Jacobian (3 x 3 x nv, from mj_jacSite).
        tip_sites: the pad sites' ids; site_xmat, site_xpos: MjData's.
        palm: the palm body's id; xmat, xpos: MjData's.
    """
    gravity, elastic = obs_f[O_GRAVITY:], obs_f[O_ELASTIC:]
    for i in range(w_bias.shape[0]):
        g, e = 0.0, 0.0
        for j in range(w_bias.shape[1]):
            g += w_bias[i, j] * qfrc_bias[j]
        for j in range(w_spring.shape[1]):
            e += w_spring[i, j] * (qpos[j] - qpos_spring[j])
        gravity[i], elastic[i] = g, e
    r_palm, p_palm = xmat[palm], xpos[palm]
    for k in range(3):
        site = tip_sites[k]
        # Outward pad normal is the site's -z axis (the third column of its frame).
        n0, n1, n2 = -site_xmat[site, 2], -site_xmat[site, 5], -site_xmat[site, 8]
        # J^T n projected on the slider: n . (J w_tip).
        s = 0.0
        for r, n in ((0, n0), (1, n1), (2, n2)):
            jw = 0.0
            for j in range(jac.shape[2]):
                jw += jac[k, r, j] * w_tip[k, j]
            s += n * jw
        obs_f[O_TIP_TO_DRIVE + k] = s
        d0 = site_xpos[site, 0] - p_palm[0]
        d1 = site_xpos[site, 1] - p_palm[1]
        d2 = site_xpos[site, 2] - p_palm[2]
        for c in range(3):  # R_palm^T (p - p_palm), R_palm^T n
            r0, r1, r2 = r_palm[c], r_palm[3 + c], r_palm[6 + c]
            obs_f[O_TIP_POS + 3 * k + c] = r0 * d0 + r1 * d1 + r2 * d2
            obs_f[O_TIP_NORMAL + 3 * k + c] = r0 * n0 + r1 * n1 + r2 * n2


NAN_STATE, RUNAWAY = 100, 101  # state_check's codes past the warnings'


@kernel
def state_check(
    qpos: np.ndarray, qvel: np.ndarray, warnings: np.ndarray, watched: np.ndarray, vmax: float
) -> int:
    """0 for a healthy state; else 1 + the index in watched of a MuJoCo warning that has
    fired (MuJoCo resets a bad state itself and counts it there), NAN_STATE, or RUNAWAY
    (some |qvel| over vmax)."""
    for i in range(watched.shape[0]):
        if warnings[watched[i]] > 0:
            return i + 1
    for x in qpos:
        if not math.isfinite(x):
            return NAN_STATE
    for v in qvel:
        if not math.isfinite(v):
            return NAN_STATE
    for v in qvel:
        if abs(v) > vmax:
            return RUNAWAY
    return 0
