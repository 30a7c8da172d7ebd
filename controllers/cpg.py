"""Seed 000's high level: a central pattern generator of five coupled oscillators producing
the slider references x_ds(t) that feed the low-level law (eq. 10), Figs. 2 and 5.

Oscillators (seed 000 Fig. 5): N1 index F/E, N2 middle F/E, N3 thumb F/E, N4 thumb A/A,
N5 ring/little F/E. Fifteen parameters (seed 000 "five amplitudes, five centers of
oscillation, four phases, and a common frequency"): R_i, C_i, Phi_1j (j = 2..5, relative
to N1) and f.

The coupled-oscillator formulation the paper cites (Ciancio et al.; the amplitude-controlled
phase oscillators of Ijspeert et al. 2007), per oscillator i:

    dphi_i/dt   = 2 pi f + sum_j w r_j sin(phi_j - phi_i - Phi_ij)
    d2r_i/dt2   = a (a/4 (R_i - r_i) - dr_i/dt)
    d2x_i/dt2   = a (a/4 (C_i - x_i) - dx_i/dt)
    theta_i     = x_i + r_i cos(phi_i)

with Phi_ij = Phi_1j - Phi_1i. Started at rest (r = x = 0, dr = dx = 0) with the phases at
their locked values phi_i(0) = Phi_1i (Phi_11 = 0), every coupling term is zero at all times,
so the phases are exactly 2 pi f t + Phi_1i, and the amplitude and the centre follow the
critically damped second-order response from rest:

    r_i(t) = R_i (1 - (1 + a t / 2) e^(-a t / 2)),   x_i(t) likewise with C_i.

This closed form is what `CpgParams.theta` evaluates (no integration error, the same value at
any tick rate). a = 20 1/s: the references settle within about 0.3 s, as the planner's ramp.

Units: theta is dimensionless on the paper's search box (R in [0, 1], C in [0, 2], as Table
5's values lie), mapped onto each drive's range: x_ds = lo + (hi - lo) theta / 2, clipped to
the range (sliders: 0 open to the slider travel; thumb A/A: its joint range, rad). Phases in
rad, f in Hz.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from grasplab.core.params import param
from grasplab.core.register import Uses, calibrated, declare
from grasplab.core.signals import N_DOA

CONVERGENCE_PER_S = 20.0  # a of the amplitude and centre dynamics
N_OSC = 5  # N1..N5, in the drives' order (controllers.interface.DOA_NAMES)


def _amp(i: int, default: float = 0.0) -> float:
    value: float = param(
        default,
        lo=0.0,
        hi=1.0,
        unit="",
        doc=f"amplitude R{i} of oscillator N{i} (theta units, 2 = the drive's whole range)",
        label=f"amplitude R{i}",
    )
    return value


def _centre(i: int, default: float = 0.0) -> float:
    value: float = param(
        default,
        lo=0.0,
        hi=2.0,
        unit="",
        doc=f"centre C{i} of oscillator N{i} (0 open, 2 closed)",
        label=f"centre C{i}",
    )
    return value


def _phase(j: int) -> float:
    value: float = param(
        0.0,
        lo=-math.pi,
        hi=math.pi,
        unit="rad",
        doc=f"phase of N{j} relative to N1",
        label=f"phase Phi_1{j}",
    )
    return value


@dataclass(frozen=True)
class CpgParams:
    """The 15 CPG parameters (seed 000 Table 5's rows), in the order PIBB searches them."""

    f_hz: float = param(
        0.0, lo=0.0, hi=0.5, unit="Hz", doc="common frequency f of the oscillators", label="f"
    )
    phi12: float = _phase(2)
    phi13: float = _phase(3)
    phi14: float = _phase(4)
    phi15: float = _phase(5)
    r1: float = _amp(1)
    r2: float = _amp(2)
    r3: float = _amp(3)
    r4: float = _amp(4)
    r5: float = _amp(5)
    c1: float = _centre(1)
    c2: float = _centre(2)
    c3: float = _centre(3)
    c4: float = _centre(4)
    c5: float = _centre(5)

    def as_dict(self) -> dict[str, float]:
        """The 15 parameters by name (a SetReferences command's form)."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}

    def vector(self) -> np.ndarray:
        return np.array([getattr(self, f.name) for f in fields(self)], dtype=float)

    @classmethod
    def from_vector(cls, v: np.ndarray | Sequence[float]) -> CpgParams:
        names = [f.name for f in fields(cls)]
        if len(v) != len(names):
            raise ValueError(f"cpg: {len(v)} values; a CPG has {len(names)} ({', '.join(names)})")
        return cls(**{n: float(x) for n, x in zip(names, v, strict=True)})

    def theta(self, t: float) -> list[float]:
        """theta_i(t) of N1..N5 (closed form of the oscillators started at rest)."""
        h = 0.5 * CONVERGENCE_PER_S * t
        rise = 1.0 - (1.0 + h) * math.exp(-h)
        wt = 2.0 * math.pi * self.f_hz * t
        phases = (0.0, self.phi12, self.phi13, self.phi14, self.phi15)
        amps = (self.r1, self.r2, self.r3, self.r4, self.r5)
        centres = (self.c1, self.c2, self.c3, self.c4, self.c5)
        return [
            rise * (c + r * math.cos(wt + p)) for c, r, p in zip(centres, amps, phases, strict=True)
        ]


NAMES = tuple(f.name for f in fields(CpgParams))


def bounds() -> tuple[np.ndarray, np.ndarray]:
    """The search box of the 15 parameters (from their specs)."""
    from grasplab.core.params import param_infos

    infos = param_infos(CpgParams)
    return np.array([i.min for i in infos]), np.array([i.max for i in infos])


# The theta that puts a drive at the end of its range: theta 0 holds a finger open with its
# tendon just taut, theta_full closes it fully (S000 eq. 1 and Table 5 give no map to the
# slider). fit_theta_full fits it on Table 5's cup set against Table 3's desired positions for
# the CPG on the cup, with the fitted hand's slack (`grasplab calibrate`).
THETA_FULL = declare(
    "cpg.theta_full_range",
    3.61,
    "theta",
    calibrated(
        "seed 000 Table 3's desired positions for the CPG on the cup (16.5 / 16.5 / 8.8 mm) "
        "from Table 5's cup set at the grasp's end, with the fitted slack (grasplab calibrate)"
    ),
    uses=Uses(when=("cpg",)),
)
# Seed 000 Table 3, high-level control on the cup: the desired slider positions, m (index,
# middle, thumb), read at the end of Table 3's 6 s grasp (the CPG's f is 0.01 Hz: theta moves
# 3 % of its amplitude over the grasp).
TABLE3_CPG_CUP_DESIRED_M = (0.0165, 0.0165, 0.0088)
TABLE3_GRASP_S = 6.0


def fit_theta_full(slack_m: float, travel_m: float) -> tuple[float, list[tuple[str, float, float]]]:
    """Least squares of x = slack + (travel - slack) theta / theta_full over the cup set's
    index, middle and thumb against Table 3's desired positions.

    Returns:
        theta_full, and (drive, the map's position mm, Table 3's mm) per drive.
    """
    th = CPG_PRESETS["cup-tri"].params.theta(TABLE3_GRASP_S)[:3]
    span = travel_m - slack_m
    a = np.array([span * t for t in th])
    y = np.array(TABLE3_CPG_CUP_DESIRED_M) - slack_m
    gain = float(a @ y / (a @ a))
    rows = [
        (name, 1000.0 * (slack_m + ai * gain), 1000.0 * x)
        for name, ai, x in zip(
            ("index", "middle", "thumb"), a, TABLE3_CPG_CUP_DESIRED_M, strict=True
        )
    ]
    return 1.0 / gain, rows


def drive_references(
    params: CpgParams, t: float, lo: np.ndarray, hi: np.ndarray, out: np.ndarray
) -> None:
    """x_ds(t) in the drives' order: theta mapped onto each drive's range (a flexion drive's
    lo is where its tendon is taut), clipped."""
    th = params.theta(t)
    for i in range(N_DOA):
        x = lo[i] + (hi[i] - lo[i]) * th[i] / THETA_FULL
        out[i] = lo[i] if x < lo[i] else hi[i] if x > hi[i] else x


@dataclass(frozen=True)
class CpgPreset:
    name: str
    object: str
    grasp: str
    params: CpgParams


def _load_presets() -> dict[str, CpgPreset]:
    import tomllib
    from importlib import resources

    from grasplab.core.params import replace_params

    text = resources.files(__package__).joinpath("cpg_presets.toml").read_text()
    out = {}
    for name, table in tomllib.loads(text).items():
        values = {k: v for k, v in table.items() if k not in ("object", "grasp")}
        params = replace_params(CpgParams(), values, prefix=f"cpg preset {name}: ")
        out[name] = CpgPreset(name, table["object"], table["grasp"], params)
    return out


CPG_PRESETS = _load_presets()


def load_cpg(ref: str) -> CpgParams:
    """A CPG parameter set by preset name (seed 000 Table 5) or from a file: the JSON that
    `grasplab learn cpg --out` writes (its "params"), or a plain object of the 15 names.

    Raises:
        ParamError: an unknown name, a file that does not load, or a bad value.
    """
    import json
    from pathlib import Path

    from grasplab.core.params import ParamError, replace_params

    if ref in CPG_PRESETS:
        return CPG_PRESETS[ref].params
    path = Path(ref)
    if not path.is_file():
        allowed = ", ".join(CPG_PRESETS)
        raise ParamError(f"cpg: {ref!r} is neither a preset ({allowed}) nor a file")
    try:
        d = json.loads(path.read_text())
    except (OSError, ValueError) as e:
        raise ParamError(f"cpg: cannot read {ref!r}: {e}") from None
    values = d.get("params", d) if isinstance(d, dict) else None
    if not isinstance(values, dict):
        raise ParamError(f"cpg: {ref!r} holds no parameter object")
    result: CpgParams = replace_params(CpgParams(), values, prefix="cpg.")
    return result
