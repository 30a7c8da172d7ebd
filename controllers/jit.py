"""Compiled kernels for the 2 kHz tick: numba's njit, cached on disk.

At 2 kHz the tick's Python cost was over twice MuJoCo's step (grasplab bench); the sensor
model, the slip detector, the laws' arithmetic and the trial's metrics run as compiled loops
over flat arrays instead. A kernel is the same code as the equation it implements and stays
callable from Python (the calibration, the tests); NUMBA_DISABLE_JIT=1 runs them as plain
Python.

Kernels read layout constants of other modules (controllers.interface's Observation buffers,
sim.tick's sensordata) as compile-time constants, which numba's cache does not track; so the
cache lives in a folder named by a hash of the code of both packages, and changed code never
meets a stale kernel.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., object])


@functools.cache
def code_hash() -> str:
    """A hash of the code of controllers/ and sim/ (what compiled kernels and cached grasp
    plans depend on)."""
    here = Path(__file__).resolve().parent  # controllers/
    h = hashlib.sha256()
    for folder in (here, here.parent / "sim"):
        for f in sorted(folder.rglob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def cache_dir(what: str) -> Path:
    """Where this version of the code keeps what it computed once (`kernels`, `plans`):
    $GRASPLAB_CACHE/WHAT/HASH, by default under the user's cache folder."""
    root = os.environ.get("GRASPLAB_CACHE")
    if root is None:
        root = str(Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "grasplab")
    return Path(root) / what / code_hash()


# numba reads it when a kernel is made.
numba.config.CACHE_DIR = str(cache_dir("kernels"))  # type: ignore[attr-defined]


def kernel(f: F) -> F:
    """Compile f for the tick: no Python objects inside, the GIL released while it runs."""
    return cast(F, numba.njit(cache=True, nogil=True)(f))
