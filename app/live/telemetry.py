"""The telemetry ring buffers: the last stretch of the live run at the full control rate, and
the contacts' friction-cone use beside the slip detector's output at the snapshot rate."""

from __future__ import annotations

import io
import threading
from collections.abc import Sequence

import numpy as np

from grasplab.sim.hand import SENSED
from grasplab.sim.tactile import N_TAXELS

# The contact ring's columns: per sensed fingertip, the most friction-cone use |f_t| / (mu f_n)
# of its contacts (sim.contacts), then the slip detector's output (1 slip, 0 none), then each
# pad's taxels in N (sim.tactile: row * 3 + col, row 0 at the pad's base): at the snapshot
# rate here, since 36 more columns at 2 kHz would treble the 60 s ring.
CONTACT_COLUMNS = (
    "time_s",
    *(f"cone_use_{f}" for f in SENSED),
    *(f"slip_signal_{f}" for f in SENSED),
    *(f"taxel_{f}_{k}_n" for f in SENSED for k in range(N_TAXELS)),
)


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

    def append_sample(self, row: Sequence[float]) -> None:
        """One row, unless it is no later than the last (a paused run's repeated instant)."""
        with self._lock:
            if self._total and row[0] <= self._buf[(self._total - 1) % self.capacity, 0]:
                return
        self.append(np.asarray(row, dtype=float)[None, :])

    def clear(self) -> None:
        with self._lock:
            self._total = 0

    def __len__(self) -> int:
        return min(self._total, self.capacity)

    def rows(self) -> np.ndarray:
        """A copy of every row held, oldest first."""
        with self._lock:
            return self._take(np.arange(min(self._total, self.capacity)))

    def since(self, t_s: float, every: int = 1, max_rows: int | None = None) -> np.ndarray:
        """Rows with time > t_s, every n-th, at most max_rows (the newest ones)."""
        with self._lock:
            n = min(self._total, self.capacity)
            idx = np.arange(self._first_after(t_s, n, strict=True), n, every)
            if max_rows is not None and len(idx) > max_rows:
                idx = idx[-max_rows:]
            return self._take(idx)

    def window(self, seconds: float, points: int, until_s: float | None = None) -> np.ndarray:
        """The last `seconds` of rows (of those up to until_s, if given), thinned to about
        `points` rows (for plots)."""
        with self._lock:
            n = min(self._total, self.capacity)
            if until_s is not None:
                n = self._first_after(until_s, n, strict=True)
            if n == 0:
                return np.zeros((0, len(self.columns)))
            last_t = self._buf[self._physical(n - 1), 0]
            first = self._first_after(float(last_t) - seconds, n, strict=False)
            step = max(1, (n - first) // points)
            return self._take(np.arange(first, n, step))

    # Rows are addressed by their logical index, 0 = oldest held; only the rows asked for
    # are copied (the ring holds 60 s at 2 kHz: copying it all per plot update starved the
    # engine thread).

    def _oldest(self) -> int:
        """Physical index of the oldest row held."""
        return self._total % self.capacity if self._total > self.capacity else 0

    def _physical(self, logical: int) -> int:
        return (self._oldest() + logical) % self.capacity

    def _take(self, logical: np.ndarray) -> np.ndarray:
        return self._buf[(self._oldest() + logical) % self.capacity]

    def _first_after(self, t_s: float, n: int, strict: bool) -> int:
        """Logical index of the first row with time > t_s (strict) or >= t_s."""
        lo, hi = 0, n
        while lo < hi:  # binary search on the time column, which rises along the ring
            mid = (lo + hi) // 2
            t = self._buf[self._physical(mid), 0]
            if t > t_s or (not strict and t == t_s):
                hi = mid
            else:
                lo = mid + 1
        return lo


def to_csv(columns: Sequence[str], rows: np.ndarray) -> str:
    """Rows as CSV text with a header line, 6 significant digits."""
    out = io.StringIO()
    out.write(",".join(columns) + "\n")
    np.savetxt(out, rows, fmt="%.6g", delimiter=",")
    return out.getvalue()
