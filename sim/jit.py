"""Compiled kernels for the 2 kHz tick: numba's njit, cached on disk next to the source.

At 2 kHz the tick's Python cost was over twice MuJoCo's step (grasplab bench); the sensor
model and the trial's metrics run as compiled loops over MuJoCo's sensordata instead. The
kernels are the same code as the equations they implement and stay callable from Python
(the calibration, the tests); NUMBA_DISABLE_JIT=1 runs them as plain Python.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar, cast

from numba import njit

F = TypeVar("F", bound=Callable[..., object])


def kernel(f: F) -> F:
    """Compile f for the tick: no Python objects inside, the GIL released while it runs."""
    return cast(F, njit(cache=True, nogil=True)(f))
