"""exp, log10 and 10^x for the tick's kernels in IEEE's basic operations alone, so that a
trial's arithmetic is the same on every machine.

libm's exp, log and pow are not: glibc picks an FMA build of each on CPUs that have FMA and
another on those that do not, and the two differ in the last digit for some arguments
(measured here with GLIBC_TUNABLES masking FMA and AVX2: exp, sin, cos, pow and atan all
changed on some of 200,000 arguments, and with them every trial from its first ticks); other
libms (other glibc versions, macOS, Windows) differ again. Addition, multiplication, division,
frexp and ldexp are exact or correctly rounded everywhere, and numba does not fuse them
(NUMBA_CPU_NAME=generic and the host's CPU give the same trials). Accuracy: within 2 units
in the last place of the correctly rounded value over the ranges the hand uses (test).
"""

from __future__ import annotations

import math

from grasplab.core.jit import kernel

# ln 2 split so that k * LN2_HI is exact for |k| < 2^11 (fdlibm's constants).
LN2_HI = 6.93147180369123816490e-01
LN2_LO = 1.90821492927058770002e-10
INV_LN2 = 1.44269504088896338700e00
LN10 = 2.30258509299404568402
INV_LN10 = 4.34294481903251827651e-01
SQRT_HALF = 0.70710678118654752440
# 1/n! for n = 13 .. 2: exp(r) = 1 + r + r^2/2! + ... to r^13/13!, |r| <= ln 2 / 2 (the
# first term left out is under 5e-18 of the result).
_EXP_COEFFS = tuple(1.0 / math.factorial(n) for n in range(13, 1, -1))
# 2/(2n+1) for n = 10 .. 1: ln(1 + f) = 2 artanh(s) = 2 s + s z (2/3 + 2 z/5 + ...), z = s^2,
# |s| < 0.172 for 1 + f in [sqrt(1/2), sqrt(2)) (the first term left out is under 1e-18).
_LOG_COEFFS = tuple(2.0 / (2 * n + 1) for n in range(10, 0, -1))


@kernel
def exp(x: float) -> float:
    """e^x: x = k ln 2 + r (Cody and Waite's two-part reduction), e^r by its Taylor series
    in Horner's form, times 2^k."""
    if x != x:
        return x
    if x > 709.78:
        return math.inf
    if x < -745.2:
        return 0.0
    k = math.floor(x * INV_LN2 + 0.5)
    r = (x - k * LN2_HI) - k * LN2_LO
    p = _EXP_COEFFS[0]
    for c in _EXP_COEFFS[1:]:
        p = p * r + c
    return math.ldexp(1.0 + r + r * r * p, int(k))


@kernel
def log(y: float) -> float:
    """ln y for y > 0: y = (1 + f) 2^e with 1 + f in [sqrt(1/2), sqrt(2)), and ln(1 + f)
    = f - (f^2/2 - s (f^2/2 + R)), s = f / (2 + f), R the rest of 2 artanh(s)'s series
    (fdlibm's arrangement); nan for y < 0 or nan, -inf for 0."""
    if not y > 0.0:
        return -math.inf if y == 0.0 else math.nan
    if y == math.inf:
        return y
    m, e = math.frexp(y)
    if m < SQRT_HALF:
        m *= 2.0
        e -= 1
    f = m - 1.0  # exact (Sterbenz)
    s = f / (2.0 + f)
    z = s * s
    p = _LOG_COEFFS[0]
    for c in _LOG_COEFFS[1:]:
        p = p * z + c
    r = z * p
    hfsq = 0.5 * f * f
    return e * LN2_HI - ((hfsq - (s * (hfsq + r) + e * LN2_LO)) - f)


@kernel
def log10(y: float) -> float:
    """log10 y = ln y / ln 10."""
    return log(y) * INV_LN10


@kernel
def pow10(x: float) -> float:
    """10^x = e^(x ln 10)."""
    return exp(x * LN10)


# Abramowitz and Stegun 4.4.46: acos x = sqrt(1 - x) (a0 + a1 x + ... + a7 x^7) on [0, 1],
# |error| <= 2e-8 (an absolute bound: coarser than exp's, ample for the weights that use it).
_ACOS_COEFFS = (
    -0.0012624911,
    0.0066700901,
    -0.0170881256,
    0.0308918810,
    -0.0501743046,
    0.0889789874,
    -0.2145988016,
    1.5707963050,
)


@kernel
def acos(x: float) -> float:
    """acos x on [-1, 1] (clipped there) from A&S 4.4.46; acos(-x) = pi - acos x."""
    a = min(abs(x), 1.0)
    p = _ACOS_COEFFS[0]
    for c in _ACOS_COEFFS[1:]:
        p = p * a + c
    r = math.sqrt(1.0 - a) * p
    return math.pi - r if x < 0.0 else r
