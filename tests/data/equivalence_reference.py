"""Writes tests/data/equivalence.json: what the lab computed before issue 13's speed work
(commit 05cb0a4), for tests/test_equivalence.py to hold the faster code to.

Run from a checkout of that commit, with this file copied there:
    python tests/data/equivalence_reference.py OUT.json TABLE6_TRIALS.csv
TABLE6_TRIALS.csv: that commit's `grasplab experiment run seed000-table6` trials.csv.
"""

from __future__ import annotations

import csv
import json
import sys

from grasplab.app.batch.trial import TrialSpec, run_trial

# The reference trials: Table 6's cup with one probe push under the published law, and
# three holds without a push.
TRIALS = {
    "cup-push": {"object": "cup", "grasp": "tri", "preset": "seed000", "speed_mps": 0.04},
    "cup-hold": {"object": "cup", "grasp": "tri", "preset": "seed000", "pushes": 0},
    "egg-hold": {"object": "egg", "grasp": "bi", "preset": "seed000", "pushes": 0},
    "highlighter-hold": {"object": "highlighter", "grasp": "bi", "preset": "seed000", "pushes": 0},
}
COLUMNS = (
    "time_s",
    "force_thumb_n",
    "force_index_n",
    "force_middle_n",
    "true_normal_thumb_n",
    "true_normal_index_n",
    "true_normal_middle_n",
    "pos_index",
    "pos_middle",
    "pos_thumb_fe",
)
EVERY = 20  # a row every 10 ms
METRICS = ("mean_force_error_n", "mean_position_error_m", "max_slip_distance_m", "peak_force_n")


def main(out: str, table6_csv: str) -> None:
    trials = {}
    for name, fields in TRIALS.items():
        r = run_trial(TrialSpec(**fields), record=True)  # type: ignore[arg-type]
        assert r.series is not None
        trials[name] = {
            "spec": fields,
            "outcome": r.metrics.outcome,
            "metrics": {k: getattr(r.metrics, k) for k in METRICS},
            "series": {c: [float(f"{x:.6g}") for x in r.series[c][::EVERY]] for c in COLUMNS},
        }
    with open(table6_csv) as fh:
        rows = list(csv.DictReader(fh))
    table6 = {f"{r['row']},{r['column']},{r['repetition']}": r["outcome"] for r in rows}
    doc = {"commit": "05cb0a4", "every": EVERY, "trials": trials, "table6": table6}
    with open(out, "w") as fh:
        json.dump(doc, fh, indent=0)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
