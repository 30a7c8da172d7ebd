"""The tick's exp, log10 and 10^x (core.fixedmath): accurate, and the same whichever
build of libm the machine picks."""

from __future__ import annotations

import math
import os
import random
import subprocess
import sys

import pytest

from grasplab.core import fixedmath as fm

# Print digests of the fixed functions, the kernels that use them, and (the control) libm.
DIGESTS = """
import hashlib, math, struct
from grasplab.core import fixedmath as fm
from grasplab.sim.drive import assist_force
from grasplab.sim.sensors import FsrParams, fsr_force, fsr_voltage
import numpy as np
cal = np.array(FsrParams().calibration[0].row())
xs = [i / 997.0 for i in range(-20000, 5000)]
def d(f, xs):
    return hashlib.sha256(b"".join(struct.pack("d", f(x)) for x in xs)).hexdigest()[:16]
pos = [math.ldexp(1.0 + i / 4099.0, i % 40 - 20) for i in range(25000)]
print(d(fm.exp, xs), d(fm.log10, pos), d(fm.pow10, [x / 5.0 for x in xs]),
      d(lambda f: fsr_voltage(cal, f), [p * 5.0 for p in pos]),
      d(lambda v: fsr_force(cal, v), [p / 5.0 for p in pos]),
      d(lambda v: assist_force(60.0, 40.0, 40.0, v), [x / 100.0 for x in xs]))
print(d(math.exp, xs), d(math.log10, pos), d(math.sin, xs))
"""
NO_FMA = "glibc.cpu.hwcaps=-AVX2_Usable,-FMA_Usable,-AVX2,-FMA"


def _ulps(a: float, b: float) -> float:
    return 0.0 if a == b else abs(a - b) / math.ulp(b)


@pytest.mark.parametrize(
    ("name", "lo", "hi", "ulps"),
    [
        ("exp", -40.0, 5.0, 1),
        ("log", -14.0, 14.0, 2),
        ("log10", -14.0, 14.0, 2),
        ("pow10", -4.0, 4.0, 16),
    ],
)
def test_within_a_few_units_in_the_last_place_of_libm(
    name: str, lo: float, hi: float, ulps: int
) -> None:
    """exp within 1 unit in the last place of libm's, log and log10 within 2 (libm's are
    within about 0.5 of the true value), 10^x within 16 (x ln 10's own rounding, 4e-15)."""
    r = random.Random(0)
    xs = [r.uniform(lo, hi) for _ in range(20000)]
    if name.startswith("log"):
        xs = [math.exp(x) for x in xs]
    ref = {"exp": math.exp, "log": math.log, "log10": math.log10, "pow10": lambda x: 10.0**x}
    worst = max(_ulps(getattr(fm, name)(x), ref[name](x)) for x in xs)
    assert worst <= ulps


def test_edge_values() -> None:
    assert fm.exp(0.0) == 1.0 and fm.log(1.0) == 0.0 and fm.log10(1000.0) == 3.0
    assert fm.exp(800.0) == math.inf and fm.exp(-800.0) == 0.0
    assert fm.log(0.0) == -math.inf and math.isnan(fm.log(-1.0)) and math.isnan(fm.exp(math.nan))


def _digests(env: dict[str, str]) -> list[str]:
    out = subprocess.run(
        [sys.executable, "-c", DIGESTS], env={**os.environ, **env}, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def test_the_same_digits_with_glibcs_fma_builds_masked() -> None:
    """glibc picks an FMA build of exp, log and sin on CPUs with FMA: masking FMA (as on a
    CPU without it) changes libm's digits, and must not change the tick's."""
    here, masked = _digests({}), _digests({"GLIBC_TUNABLES": NO_FMA})
    if here[6:] == masked[6:]:
        pytest.skip("masking FMA changed nothing here: this CPU or libm has no FMA build")
    assert here[:6] == masked[:6]
