"""What `grasplab bench` adds to app.batch.bench: seed 000's Table 6 experiment (72 trials)
run on all cores, here because it runs an experiment (app.batch imports no experiment)."""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

TABLE6 = "seed000-table6"


def table6_throughput(workers: int | None = None) -> dict[str, float]:
    """Seed 000's Table 6 experiment (72 trials) on `workers` processes (all cores), from an
    empty cache: trials per minute and the run's wall time."""
    from grasplab.app.experiments.runner import run
    from grasplab.app.experiments.spec import load

    exp = load(TABLE6)
    n = workers or os.cpu_count() or 1
    with tempfile.TemporaryDirectory(prefix="grasplab-bench-") as tmp:
        t0 = time.perf_counter()
        results = run(exp, Path(tmp), workers=n)
        wall = time.perf_counter() - t0
    count = int(results["trials"])
    return {"table6_trials": count, "table6_s": wall, "trials_per_min": 60.0 * count / wall}
