"""Parallel force/position control with slip prevention, seed 000 eqs. 7-10 in slider form."""

from __future__ import annotations

from dataclasses import dataclass

from controllers.interface import N_SENSED, SENSED_DOA, Command, Observation
from controllers.pd import SliderPdParams
from controllers.spec import param


@dataclass(frozen=True)
class ParallelParams(SliderPdParams):
    kfp_m_per_n: float = param(
        4e-4, lo=0.0, hi=0.02, unit="m/N", doc="k_fp, outer PI force loop proportional gain"
    )
    kfi_m_per_ns: float = param(
        0.02, lo=0.0, hi=0.2, unit="m/(N s)", doc="k_fi, outer PI force loop integral gain"
    )
    xfs_max_m: float = param(
        0.008, lo=0.0, hi=0.025, unit="m", doc="limit of the force loop's correction x_fs"
    )
    slip_gain_mps: float = param(
        0.03, lo=0.0, hi=0.5, unit="m/s", doc="rate of the slip integral e_s while slipping"
    )
    slip_max_m: float = param(0.006, lo=0.0, hi=0.025, unit="m", doc="limit of e_s")
    integral_common: float = param(
        1.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="share of the force integral fed by the grasp's mean force error (0: per finger, "
        "as seed 000; 1: no drift of the object toward one side)",
    )


class ParallelController:
    """Seed 000 eq. 10, per flexion slider:

        F = T_g + T_e - k_d dx_s + k_p (x_fs + x_ds - x_s + e_s) + (J^T f_a) on the slider

    with x_fs from the PI force loop (eq. 8 in slider form):
        x_fs = k_fp (f_d - f) + k_fi int (f_d - f) dt
    and e_s the integral of the binary slip signal (eq. 10's slip term). The paper writes
    "- e_s" with its own sign convention; here the slider axis is positive in flexion and a
    slip must tighten the grip (Figs. 10c, 11c), so e_s enters with the closing sign. The
    slider force replaces eq. 10's "[...] r": our actuator is the slider itself. The slip
    toggle sets e_s to zero, as the paper's user interface did.
    """

    name = "parallel"
    params_type = ParallelParams

    def __init__(self, params: ParallelParams | None = None, slip_enabled: bool = True) -> None:
        self.params = params or ParallelParams()
        self.slip_enabled = slip_enabled
        self._cmd = Command()
        self.reset()

    def reset(self) -> None:
        self.force_integral = [0.0] * N_SENSED  # int (f_d - f) dt, N s
        self.x_fs = [0.0] * N_SENSED  # x_fs, m
        self.e_s = 0.0  # e_s: slip integral, seed 000 eq. 10, m
        self._cmd = Command()

    def handover(self, obs: Observation, last: Command) -> None:
        """Take over a live grasp from another law without a jump: seed the force integral
        so that x_fs reproduces the previous law's slider targets (eq. 8 with zero error)."""
        kfp, kfi = self.params.kfp_m_per_n, self.params.kfi_m_per_ns
        lim = self.params.xfs_max_m
        for k, doa in enumerate(SENSED_DOA):
            if not obs.sensed_active[k] or kfi <= 0.0:
                continue
            x = max(-lim, min(lim, float(last.drive_target[doa] - obs.drive_ref[doa])))
            err = float(obs.force_ref_n[k] - obs.force_n[k])
            self.force_integral[k] = (x - kfp * err) / kfi
            self.x_fs[k] = x

    def state(self) -> dict[str, object]:
        """The law's internal state, for the live readouts."""
        return {
            "x_fs_m": list(self.x_fs),
            "e_s_m": self.e_s,
            "force_integral_ns": list(self.force_integral),
        }

    def step(self, obs: Observation, dt: float) -> Command:
        # Scalar Python on lists: at 2 kHz, numpy's per-call cost on 3- and 5-element arrays
        # was most of the step (grasplab bench).
        p = self.params
        active = obs.sensed_active.tolist()
        force = obs.force_n.tolist()
        if not self.slip_enabled:
            self.e_s = 0.0
        elif any(s and a for s, a in zip(obs.slip.tolist(), active, strict=True)):
            self.e_s = min(self.e_s + p.slip_gain_mps * dt, p.slip_max_m)
        target = obs.drive_ref.tolist()
        kfp, kfi, lim = p.kfp_m_per_n, p.kfi_m_per_ns, p.xfs_max_m
        integral, x_fs = self.force_integral, self.x_fs
        refs = obs.force_ref_n.tolist()
        errs = [r - f for r, f, a in zip(refs, force, active, strict=True) if a]
        common = sum(errs) / len(errs) if errs else 0.0
        w = p.integral_common
        for k, ref in enumerate(refs):
            if not active[k]:
                x_fs[k] = 0.0
                continue
            err = ref - force[k]
            # What the integral sees: the finger's own error (seed 000) blended with the
            # grasp's mean error. Per-finger integrals also integrate the opposing fingers'
            # disagreement, which moves the grasp as a whole (the object drifts toward one
            # side at constant grip force); the mean error only tightens or loosens the grip.
            e_int = (1.0 - w) * err + w * common
            # Eq. 8 with conditional integration: the integral stops while x_fs is
            # saturated, and once a slip has been answered (e_s > 0): the force rise that
            # e_s buys is the point (seed 000: force errors "rose up significantly" with slip
            # control), and the paper's integral is far slower than its proportional term
            # (k_fi / k_fp = 1/50 s).
            if abs(kfp * err + kfi * (integral[k] + e_int * dt)) < lim and self.e_s == 0.0:
                integral[k] += e_int * dt
            x = kfp * err + kfi * integral[k]
            x_fs[k] = lim if x > lim else -lim if x < -lim else x
            target[SENSED_DOA[k]] += x_fs[k] + self.e_s
        f = p.drive_forces(obs, target)
        for k in range(N_SENSED):
            if active[k]:
                # J^T f_a: the slider force that balances the measured fingertip force.
                f[SENSED_DOA[k]] += obs.tip_to_drive[k] * force[k]
        self._cmd.drive_force[:] = f
        self._cmd.drive_target[:] = target
        self._cmd.slip_integral_m = self.e_s
        return self._cmd
