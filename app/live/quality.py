"""Grasp quality of the live grasp (seed 002: force closure, epsilon), off the engine thread."""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np

from grasplab.sim import quality
from grasplab.sim.world import World

QUALITY_PERIOD_S = 0.5  # twice a second: a convex hull is milliseconds of work


class QualityWorker:
    """The engine hands it the true contacts (grab, on the engine thread); its own thread
    computes the quality of the latest ones."""

    def __init__(self) -> None:
        self.result: dict[str, object] = {"force_closure": None, "epsilon": None, "time_s": None}
        self._grabbed: tuple[Any, ...] | None = None
        self._grabbed_at = 0.0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def due(self) -> bool:
        return time.perf_counter() - self._grabbed_at >= QUALITY_PERIOD_S

    def grab(self, w: World) -> None:
        """Copy the true finger-object contacts (engine thread)."""
        cs = quality.contacts(w.model, w.data, w.object_body_id)
        scale = quality.object_radius(w.model, w.data, w.object_body_id)
        centre = w.data.xipos[w.object_body_id].copy()
        self._grabbed = (cs, centre, scale, w.time_s)
        self._grabbed_at = time.perf_counter()

    def start(self) -> None:
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="grasplab-quality", daemon=True)
        self._thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None

    def _run(self) -> None:
        while not self._stop.wait(QUALITY_PERIOD_S):
            grabbed = self._grabbed
            if grabbed is None:
                continue
            cs, centre, scale, t = grabbed
            if cs:
                pts = np.array([c[0] for c in cs])
                nrm = np.array([c[1] for c in cs])
                mus = np.array([c[2] for c in cs])
                fc, eps = quality.epsilon(pts, nrm, mus, centre, scale)
            else:
                fc, eps = False, 0.0
            self.result = {
                "force_closure": bool(fc),
                "epsilon": float(eps),
                "n_contacts": len(cs),
                "time_s": t,
            }
