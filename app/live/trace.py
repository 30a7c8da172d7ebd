"""The law-state trace: numeric entries of the running law's state over the last minute."""

from __future__ import annotations

import collections
import threading

import numpy as np

from grasplab.controllers.interface import numeric_state


class LawTrace:
    """(time, numeric state) samples taken with the snapshots; a new episode or another law
    (different keys) starts it afresh. Safe across threads.

    Args:
        maxlen: samples kept (60 s at the 100 Hz snapshot rate).
    """

    def __init__(self, maxlen: int) -> None:
        self._rows: collections.deque[tuple[float, dict[str, object]]] = collections.deque(
            maxlen=maxlen
        )
        self._lock = threading.Lock()

    def record(self, state: dict[str, object], t: float) -> None:
        """One sample; a repeat of the last sample's time (a paused run) is not kept."""
        numeric = numeric_state(state)
        with self._lock:
            if self._rows:
                t_last, last = self._rows[-1]
                if t_last > t or set(last) != set(numeric):
                    self._rows.clear()  # a new episode or another law
                elif t_last == t:
                    self._rows[-1] = (t, numeric)  # paused: the same instant, updated
                    return
            self._rows.append((t, numeric))

    def keys(self) -> list[str]:
        with self._lock:
            return list(self._rows[-1][1]) if self._rows else []

    def window(self, key: str, seconds: float) -> tuple[np.ndarray, np.ndarray]:
        """Times and values (one column per element) of an entry over the last seconds."""
        keep: list[tuple[float, object]] = []
        with self._lock:  # newest first, only the window: the trace holds 60 s
            if not self._rows:
                return np.zeros(0), np.zeros((0, 0))
            t_end = self._rows[-1][0]
            for t, st in reversed(self._rows):
                if t < t_end - seconds:
                    break
                if key in st:
                    keep.append((t, st[key]))
        if not keep:
            return np.zeros(0), np.zeros((0, 0))
        keep.reverse()
        t_arr = np.array([k[0] for k in keep])
        v = np.array([k[1] for k in keep], dtype=float).reshape(len(keep), -1)
        return t_arr, v
