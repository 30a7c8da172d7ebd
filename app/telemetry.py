"""The telemetry ring buffer: the last stretch of the live run at the full control rate."""

from __future__ import annotations

import io
import threading
from collections.abc import Sequence

import numpy as np


class Telemetry:
    """Rows of floats (one per control tick) in a fixed-size ring, safe across threads.

    Args:
        columns: column names; the first must be the simulated time in s.
        capacity: rows kept; older ones are overwritten.
    """

    def __init__(self, columns: Sequence[str], capacity: int) -> None:
        self.columns = tuple(columns)
        self.capacity = capacity
        self._buf = np.zeros((capacity, len(columns)))
        self._total = 0  # rows ever appended since the last clear
        self._lock = threading.Lock()

    def append(self, rows: np.ndarray) -> None:
        n = len(rows)
        if n == 0:
            return
        with self._lock:
            start = self._total % self.capacity
            first = min(n, self.capacity - start)
            self._buf[start : start + first] = rows[:first]
            if first < n:
                self._buf[: n - first] = rows[first:]
            self._total += n

    def clear(self) -> None:
        with self._lock:
            self._total = 0

    def __len__(self) -> int:
        return min(self._total, self.capacity)

    def rows(self) -> np.ndarray:
        """A copy of every row held, oldest first."""
        with self._lock:
            n = min(self._total, self.capacity)
            if self._total <= self.capacity:
                return self._buf[:n].copy()
            start = self._total % self.capacity
            return np.concatenate((self._buf[start:], self._buf[:start]))

    def since(self, t_s: float, every: int = 1, max_rows: int | None = None) -> np.ndarray:
        """Rows with time > t_s, every n-th, at most max_rows (the newest ones)."""
        rows = self.rows()
        rows = rows[np.searchsorted(rows[:, 0], t_s, side="right") :][::every]
        if max_rows is not None and len(rows) > max_rows:
            rows = rows[-max_rows:]
        return rows

    def window(self, seconds: float, points: int) -> np.ndarray:
        """The last `seconds` of rows, thinned to about `points` rows (for plots)."""
        rows = self.rows()
        if len(rows) == 0:
            return rows
        rows = rows[np.searchsorted(rows[:, 0], rows[-1, 0] - seconds) :]
        step = max(1, len(rows) // points)
        return rows[::step]


def to_csv(columns: Sequence[str], rows: np.ndarray) -> str:
    """Rows as CSV text with a header line, 6 significant digits."""
    out = io.StringIO()
    out.write(",".join(columns) + "\n")
    np.savetxt(out, rows, fmt="%.6g", delimiter=",")
    return out.getvalue()
