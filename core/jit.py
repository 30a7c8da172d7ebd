"""Compiled kernels for the 2 kHz tick: numba's njit, cached on disk.

At 2 kHz the tick's Python cost was over twice MuJoCo's step (grasplab bench); the sensor
model, the slip detector, the laws' arithmetic and the trial's metrics run as compiled loops
over flat arrays instead. A kernel is the same code as the equation it implements and stays
callable from Python (the calibration, the tests); NUMBA_DISABLE_JIT=1 runs them as plain
Python.

Kernels read layout constants of other modules (core.signals' Observation buffers, sim.tick's
sensordata) as compile-time constants, which numba's cache does not track; so the cache lives in
a folder named by a hash of the code of the packages that hold kernels (core, sim and
controllers, found by name without importing them), and changed code never meets a stale
kernel. A NUMBA_CACHE_DIR set by the user is kept.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.util
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., object])


# The packages whose modules define kernels or the constants kernels read.
KERNEL_PACKAGES = ("grasplab.core", "grasplab.sim", "grasplab.controllers")


def _folder(package: str) -> Path:
    spec = importlib.util.find_spec(package)  # imports the parent package only
    if spec is None or not spec.submodule_search_locations:
        raise ImportError(f"{package} is not a package")
    return Path(next(iter(spec.submodule_search_locations))).resolve()


@functools.cache
def code_hash() -> str:
    """A hash of the code of the kernel packages (KERNEL_PACKAGES: what compiled kernels and
    cached grasp plans depend on)."""
    h = hashlib.sha256()
    for package in KERNEL_PACKAGES:
        for f in sorted(_folder(package).rglob("*.py")):
            h.update(f.name.encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


KEEP_VERSIONS = 4  # the newest versions' caches kept of each kind (a checkout's branches)


def cache_dir(what: str) -> Path:
    """Where this version of the code keeps what it computed once (`kernels`, `plans`):
    $GRASPLAB_CACHE/WHAT/HASH, by default under the user's cache folder. The first use in a
    process marks it used and prunes all but the KEEP_VERSIONS most recently used."""
    root = os.environ.get("GRASPLAB_CACHE")
    if root is None:
        root = str(Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "grasplab")
    path = Path(root) / what / code_hash()
    _used(path)
    return path


@functools.cache
def _used(path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
        os.utime(path)
        prune(path.parent, KEEP_VERSIONS)
    except OSError:  # a read-only cache is still a cache
        pass


def prune(folder: Path, keep: int) -> list[Path]:
    """Remove all but the `keep` most recently used version folders in folder; the removed."""
    versions = sorted(
        (p for p in folder.iterdir() if p.is_dir()), key=lambda p: p.stat().st_mtime, reverse=True
    )
    for old in versions[keep:]:
        shutil.rmtree(old, ignore_errors=True)
    return versions[keep:]


# numba reads it when a kernel is made; a folder the user chose is theirs.
if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = str(cache_dir("kernels"))  # type: ignore[attr-defined]


# Every kernel made, in import order: what a process has compiled or loaded so far is each
# one's signatures (the live engine loads them all before its clock starts; test_health).
KERNELS: list[numba.core.dispatcher.Dispatcher] = []


def kernel(f: F) -> F:
    """Compile f for the tick: no Python objects inside, the GIL released while it runs."""
    k = numba.njit(cache=True, nogil=True)(f)
    KERNELS.append(k)
    return cast(F, k)


def signatures() -> dict[str, int]:
    """How many typed versions of each kernel this process holds, by module.name. A kernel
    meets a new signature (a compile, or a cache load, of hundreds of ms holding the GIL)
    on an argument of a new type, dtype or memory layout."""
    return {f"{k.py_func.__module__}.{k.py_func.__name__}": len(k.signatures) for k in KERNELS}
