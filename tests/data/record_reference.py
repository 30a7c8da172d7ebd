"""Writes tests/data/reference.json, what tests/test_reproducibility.py holds the lab to.

    python tests/data/record_reference.py

Re-record when a change is meant to change trials (the hand, an object, a law, the trial
protocol, the variability, the pinned versions of MuJoCo, numpy, scipy or numba), in the
commit that makes the change, and say why there: the test then holds later commits to it.
"""

from __future__ import annotations

import csv
import json
import tempfile
from pathlib import Path

from grasplab.app.batch import fingerprint as fp
from grasplab.app.experiments.runner import run
from grasplab.app.experiments.spec import load

OUT = Path(__file__).with_name("reference.json")
SEEDS = 5  # trials a reference spec, for the comparison in distribution
METRICS = ("mean_force_error_n", "mean_position_error_m", "max_slip_distance_m", "peak_force_n")
CHECKPOINT_COLUMNS = (
    "force_thumb_n",
    "force_index_n",
    "force_middle_n",
    "pos_index",
    "pos_thumb_fe",
)
CHECKPOINT_EVERY = 20  # a row every 10 ms of the first ticks, to say where a trial departs


def main() -> None:
    from grasplab.app.batch.trial import run_trial
    from grasplab.app.batch.trialspec import TrialSpec

    trials: dict[str, object] = {}
    for name, fields in fp.TRIALS.items():
        s = fp.trial_series(name)
        seeds = [
            run_trial(TrialSpec(**{**fields, "seed": k})).metrics  # type: ignore[arg-type]
            for k in range(SEEDS)
        ]
        trials[name] = {
            "spec": fields,
            "first_ticks": fp.first_ticks_digest(s),
            "whole": fp.digest(s),
            "checkpoints": {
                c: s[c][: fp.FIRST_TICKS : CHECKPOINT_EVERY].tolist() for c in CHECKPOINT_COLUMNS
            },
            "seeds": {
                "outcome": [m.outcome for m in seeds],
                **{k: [getattr(m, k) for m in seeds] for k in METRICS},
            },
        }
    with tempfile.TemporaryDirectory() as tmp:
        run(load("seed000-table6"), Path(tmp), workers=2)
        with open(Path(tmp) / "trials.csv") as fh:
            rows = list(csv.DictReader(fh))
    table6 = {f"{r['row']},{r['column']},{r['repetition']}": r["outcome"] for r in rows}
    doc = {
        "about": "recorded by tests/data/record_reference.py",
        "versions": fp.versions(),
        "mujoco": fp.digest(fp.fixed_control_run()),
        "checkpoint_every": CHECKPOINT_EVERY,
        "trials": trials,
        "table6": table6,
    }
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
