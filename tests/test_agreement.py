"""Whether the sim agrees with a paper: the tests' numbers against hand-worked values, the
verdict threshold, claims under a scan, `experiment agreement`, and the numbers reports write.
The assumption register's checks are in test_register.py."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from scipy import stats

from grasplab.app.experiments import agreement, runner
from grasplab.app.experiments.claims import parse_scan
from grasplab.app.experiments.experiment import check_scan
from grasplab.app.experiments.labels import human, mean_sd
from grasplab.app.experiments.metrics import Metric
from grasplab.app.experiments.spec import load, parse
from grasplab.core.params import ParamError


def test_fisher_p_matches_the_hypergeometric_sums_worked_by_hand() -> None:
    # Seed 000 Table 6's cup without slip control, 3 failures of 6 in the sim against the
    # paper's 83 % of 6 (5 of 6): margins 8 and 4 of 12; P(k) = C(8, k) C(4, 6 - k) / C(12, 6)
    # = 28, 224, 420, 224, 28 over 924 for k = 2..6; the two-sided p sums the k no likelier
    # than the observed k = 3: (28 + 224 + 224 + 28) / 924 = 6/11.
    assert agreement.fisher_p(3, 6, 5, 6) == pytest.approx(504 / 924, rel=1e-12)
    # The egg (tri) with slip control: 6 of 6 against 0 of 6, only the two extremes: 2/924.
    assert agreement.fisher_p(6, 6, 0, 6) == pytest.approx(2 / 924, rel=1e-12)
    # One-sided "less": the first rate lower; P(k <= 3) = (28 + 224) / 924.
    assert agreement.fisher_p(3, 6, 5, 6, "less") == pytest.approx(252 / 924, rel=1e-12)


def test_welch_p_from_summary_statistics_matches_the_formula_worked_by_hand() -> None:
    # 0.5 +- 0.1 (n 6) against 0.3 +- 0.05 (n 6): se^2 = 0.01/6 + 0.0025/6, t = 0.2 / se
    # = 4.3818, Welch-Satterthwaite df = se^4 / ((0.01/6)^2/5 + (0.0025/6)^2/5) = 7.3529.
    se2 = 0.01 / 6 + 0.0025 / 6
    t = 0.2 / math.sqrt(se2)
    df = se2**2 / ((0.01 / 6) ** 2 / 5 + (0.0025 / 6) ** 2 / 5)
    assert t == pytest.approx(4.3818, abs=1e-4)
    assert df == pytest.approx(7.3529, abs=1e-4)
    p = agreement.welch_p(0.5, 0.1, 6, 0.3, 0.05, 6)
    assert p == pytest.approx(2 * stats.t.sf(t, df), rel=1e-9)
    assert 0.002 < p < 0.004  # t tables: t = 4.38 on 7.35 df lies between p = 0.002 and 0.004
    # A paper value without an SD is taken as exact: the one-sample t-test of the trials.
    xs = [0.52, 0.55, 0.47, 0.50]
    m = Metric("e", "mean_force_error_n")
    a = agreement.cell(m, xs, (0.3, None), None)
    assert a["test"] == "welch"
    assert a["p"] == pytest.approx(stats.ttest_1samp(xs, 0.3).pvalue, rel=1e-9)
    # With the paper's SD and n (Table 7's form): the sim 2 +- 1 (n 3) against 2.5 +- 0.5
    # (n 6): se^2 = 1/3 + 0.25/6 = 0.375, t = -0.5 / sqrt(0.375) = -0.8165,
    # df = 0.375^2 / ((1/3)^2 / 2 + (0.25/6)^2 / 5) = 2.5155.
    b = agreement.cell(m, [1.0, 2.0, 3.0], (2.5, 0.5), 6)
    df = 0.375**2 / ((1 / 3) ** 2 / 2 + (0.25 / 6) ** 2 / 5)
    assert df == pytest.approx(2.5155, abs=1e-4)
    assert b["test"] == "welch" and b["paper_n"] == 6
    assert b["p"] == pytest.approx(2 * stats.t.sf(0.5 / math.sqrt(0.375), df), rel=1e-9)


def test_the_verdict_threshold_is_p_below_alpha_declared_once() -> None:
    assert agreement.ALPHA == 0.05
    assert agreement.verdict(0.0499) == "differs"
    assert agreement.verdict(0.05) == "agrees"
    assert agreement.verdict(0.55) == "agrees"
    assert agreement.verdict(None) == "untested"


def test_cells_pick_their_test_and_say_why_when_untested() -> None:
    rate = Metric("failure_pct", "failed", "percent")
    a = agreement.cell(rate, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0], (83.0, None), 6)
    assert (a["test"], a["sim"], a["paper"]) == ("fisher", [3, 6], [5, 6])
    assert a["verdict"] == "agrees" and a["p"] == pytest.approx(6 / 11)
    held = Metric("held", "held", "count")
    b = agreement.cell(held, [1.0] * 20, (11.0, None), 20)  # seed 001 Table I's baseline
    assert b["test"] == "fisher" and b["verdict"] == "differs" and b["p"] < 0.002
    assert agreement.cell(rate, [1.0], (83.0, None), None)["assumed"] == (
        "the paper's n is not declared"
    )
    assert agreement.cell(Metric("e", "epsilon"), [0.1], (0.2, 0.1), 5)["verdict"] == "untested"
    none = Metric("c", "contact_cost", compare=False, why="another simulator's units")
    assert agreement.cell(none, [1.0, 2.0], (3.0, None), None)["assumed"] == (
        "another simulator's units"
    )
    assert agreement.cell(rate, [0.0], None, 6)["verdict"] == "no paper value"


def test_claims_and_scans_are_checked_where_declared() -> None:
    exp = load("seed000-table6")
    declared = copy.deepcopy(exp.declared)
    declared["claims"] = [{"name": "x", "expect": "lower", "a": {"columns": 1}, "than": 1}]
    with pytest.raises(ParamError, match=r"claims\[0\]\.expect: unknown 'lower'; allowed: less"):
        parse(declared, "t")
    declared["claims"] = [{"name": "x", "expect": "less", "a": {"columns": 7}, "than": 1}]
    with pytest.raises(ParamError, match=r"claims\[0\]\.a\.columns: 7 is out of range"):
        parse(declared, "t")
    declared["claims"] = [{"name": "x", "expect": "less", "a": {"columns": 1}}]
    with pytest.raises(ParamError, match=r"claims\[0\]: give b or than, one of them"):
        parse(declared, "t")
    with pytest.raises(ParamError, match=r"scan\.values: expected a list of at least 2 entries"):
        parse_scan("trial.safety_factor=1.3")
    del declared["claims"]
    declared["scan"] = [{"path": "trial.safety_factor", "values": [1.3, 99.0]}]
    with pytest.raises(ParamError, match="safety_factor: 99 is out of range"):
        parse(declared, "t")
    # A scan that changes no trial would make a claim look robust to a value it never saw.
    declared["scan"] = [{"path": "trial.slip", "values": [True, False]}]  # every column sets it
    with pytest.raises(ParamError, match=r"scan\[0\]\.path: trial\.slip changes no trial"):
        parse(declared, "t")
    closure = load("seed002-closure")  # gives its force references: no safety factor used
    with pytest.raises(ParamError, match=r"trial\.safety_factor changes no trial"):
        check_scan(closure, parse_scan("trial.safety_factor=1.3,2.0"))
    sens = load("seed000-table6-sensitivity")  # each scan's declared value is the base run's
    assert sens.scan_trial_count() == 72 * sum(len(sc.values) - 1 for sc in sens.scans)
    declared.pop("scan")
    declared["metrics"][0] = {**declared["metrics"][0], "agreement": "none"}
    with pytest.raises(ParamError, match=r"metrics\[0\]\.why: required"):
        parse(declared, "t")


# A claim that holds for one scanned value only: seed 000's law regulates the thumb at its
# reference, so with the references at 4/2/2 N the grip's peak is above 4 N; at 0.5/0.3/0.3 N
# it is the closing squeeze's (under 2 N on this hand, issue 21). "Over 3 N" lies between.
SCAN: dict[str, Any] = {
    "name": "scan-test",
    "seeds": 3,
    "trial": {"preset": "seed000", "object": "cup", "grasp": "tri", "pushes": 0},
    "rows": [{"label": "cup (tri)", "trial": {"slip": False, "duration_s": 2.5}}],
    "metrics": [{"name": "peak_force_n", "of": "peak_force_n", "label": "peak force (N)"}],
    "claims": [
        {"name": "the grip peaks over 3 N", "expect": "greater", "a": {}, "than": 3.0},
    ],
}


@pytest.fixture(scope="module")
def scanned_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    out = tmp_path_factory.mktemp("scan")
    exp = parse(SCAN, "scan-test")
    scans = (parse_scan("trial.force_ref_n=[0.5, 0.3, 0.3],[4.0, 2.0, 2.0]"),)
    return out, runner.run(exp, out, workers=2, scans=scans)


def test_a_claim_holds_for_one_scanned_value_only(
    scanned_run: tuple[Path, dict[str, Any]],
) -> None:
    _, results = scanned_run
    (claim,) = results["claims"]
    per = {json.dumps(v["value"]): v["holds"] for v in claim["per_value"]}
    assert per == {"[0.5, 0.3, 0.3]": False, "[4.0, 2.0, 2.0]": True}
    assert claim["holds_for_every_value"] is False
    assert claim["holds_for"] == [{"path": "trial.force_ref_n", "value": [4.0, 2.0, 2.0]}]
    (sc,) = results["scans"]
    assert sc["path"] == "trial.force_ref_n" and len(sc["cells"]) == 2
    peaks = [cells[0]["metrics"]["peak_force_n"]["mean"] for cells in sc["cells"]]
    assert peaks[0] < 3.0 < 4.0 < peaks[1]
    # The cell has no paper number: the claim about it is its direction test, per value too.
    verdicts = [c[0]["metrics"]["peak_force_n"]["agreement"]["verdict"] for c in sc["cells"]]
    assert verdicts == ["differs", "agrees"]
    assert [c[0]["metrics"]["peak_force_n"]["agreement"]["test"] for c in sc["cells"]] == [
        "direction",
        "direction",
    ]


def test_a_claim_is_tested_both_ways_holds_contradicted_or_inconclusive() -> None:
    two = {
        **SCAN,
        "rows": [{"label": "a"}, {"label": "b"}],
        "claims": [
            {"name": "a under b", "expect": "less", "a": {"rows": 0}, "b": {"rows": 1}},
            {"name": "a over b", "expect": "greater", "a": {"rows": 0}, "b": {"rows": 1}},
            {"name": "a over 3", "expect": "greater", "a": {"rows": 0}, "than": 3.0},
        ],
    }
    exp = parse(two, "two")
    low = {(0, 0): {"peak_force_n": [1.0, 1.1, 0.9]}, (1, 0): {"peak_force_n": [2.0, 2.1, 1.9]}}
    under, over, above = (agreement.claim(exp, c, low) for c in exp.claims)
    assert (under["verdict"], under["holds"], under["test"]) == ("holds", True, "welch")
    assert (over["verdict"], over["holds"]) == ("contradicted", False)
    assert over["p_opposite"] == pytest.approx(under["p"])
    assert above["verdict"] == "contradicted" and above["test"] == "t (one sample)"
    # Too few and too spread to tell either way: not evidence against the paper.
    noisy = {(0, 0): {"peak_force_n": [1.0, 4.0, 2.0]}, (1, 0): {"peak_force_n": [3.0, 1.5, 2.5]}}
    under = agreement.claim(exp, exp.claims[0], noisy)
    assert under["verdict"] == "inconclusive" and under["holds"] is None
    # A deterministic protocol (seeds that change nothing): the difference is exact.
    fixed = {(0, 0): {"peak_force_n": [1.0, 1.0, 1.0]}, (1, 0): {"peak_force_n": [2.0] * 3}}
    exact = agreement.claim(exp, exp.claims[0], fixed)
    assert (exact["verdict"], exact["p"]) == ("holds", 0.0) and exact["test"].startswith("exact")
    assert agreement.claim(exp, exp.claims[1], fixed)["verdict"] == "contradicted"
    assert agreement.claim_verdict(0.2, 0.8) == "inconclusive"
    assert agreement.claim_verdict(0.01, 0.99) == "holds"
    assert agreement.claim_verdict(0.99, 0.01) == "contradicted"
    # A count over 1 a trial is not a rate: untested with the reason, not a crash.
    rate = {**two, "metrics": [{"name": "n", "of": "peak_force_n", "stat": "count"}]}
    rate["claims"] = [{"name": "fewer", "expect": "less", "a": {"rows": 0}, "b": {"rows": 1}}]
    exp = parse(rate, "rate")
    r = agreement.claim(exp, exp.claims[0], {(0, 0): {"n": [3.0]}, (1, 0): {"n": [1.0]}})
    assert r["verdict"] == "untested" and "not rates" in r["why"]


def test_experiment_agreement_lists_every_judged_cell(
    scanned_run: tuple[Path, dict[str, Any]],
) -> None:
    out, results = scanned_run
    p = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "experiment", "agreement", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    (cell,) = d["cells"]
    assert cell["test"] == "direction" and cell["metric"] == "peak_force_n"
    base = results["cells"][0]["metrics"]["peak_force_n"]["agreement"]
    assert (cell["verdict"], cell["p"]) == (base["verdict"], base["p"])
    assert d["agrees"] + d["differs"] + d["inconclusive"] + d["untested"] == 1
    # The scans are judged again too, from the folder's cached trials: the same verdicts.
    (claim,) = d["claims"]
    run = results["claims"][0]
    assert [v["verdict"] for v in claim["per_value"]] == [v["verdict"] for v in run["per_value"]]
    assert claim["holds_for"] == run["holds_for"]
    (sc,) = d["scans"]
    assert [v["agreement"] for v in sc["values"]] == results["scans"][0]["agreement"]
    bad = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "experiment", "agreement", str(out / "no")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "DIR: no folder" in bad.stderr


def test_reports_write_numbers_and_names_for_readers() -> None:
    assert mean_sd(160.0, 220.4) == "160 +- 220"
    assert mean_sd(0.3912, 0.052) == "0.391 +- 0.052"
    assert mean_sd(2.7, 0.1) == "2.70 +- 0.10"
    assert human("force_thumb_n") == "thumb force (N)"
    assert human("force_ref_index_n") == "index force reference (N)"
    assert human("pos_thumb_aa") == "thumb A/A angle (rad)"
