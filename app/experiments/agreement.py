"""Whether the sim agrees with a paper, cell by cell and claim by claim, and how sure that is.

Each metric cell with a paper value gets one test (scipy.stats), chosen by what the metric
counts and what the paper gives:

- fisher: a rate or a count (failures of n, held of n): Fisher's exact test, two-sided, on
  the sim's count of its n against the paper's count of the paper's declared n. Assumes the
  trials of a cell are independent with one success probability.
- welch: a mean: Welch's t-test from the summary statistics (sim mean, SD, n against the
  paper's mean, SD and declared n). Assumes roughly normal means. Where the paper gives no SD
  its value is taken as exact (SD 0): the test is then the one-sample t-test of the sim's
  trials against it, and needs no paper n.
- direction: a cell with no paper number that a claim is about: the claim's one-sided test.
- none: not tested, with the reason (one sim trial, no paper n, a value in another
  simulator's units).

A cell differs when p < ALPHA and agrees otherwise. A claim is tested one-sided both ways:
it holds when the sim shows the paper's direction (p < ALPHA), is contradicted when it shows
the opposite one (p < ALPHA the other way), and is inconclusive when it shows neither (too
few trials to tell: not evidence against the paper). The tests: Fisher's exact test on the
pooled counts of its two selections (a rate or a count; pooling assumes one rate across the
pooled cells), Welch's t-test on their pooled trials (a mean), or against a value the
binomial test (a rate) or the one-sample t-test (a mean). Where no trial of a claim varies
(a deterministic protocol: the seeds change nothing), the comparison is exact (p 0 or 1).
A direction cell takes its claim's verdict: agrees (holds), differs (contradicted) or
inconclusive.
"""

from __future__ import annotations

import math
from typing import Any

from scipy import stats

from grasplab.app.experiments.claims import Claim, Selection
from grasplab.app.experiments.experiment import Experiment
from grasplab.app.experiments.metrics import ORDER_STATS, Metric

ALPHA = 0.05  # the verdicts' threshold, declared once
VERDICTS = ("agrees", "differs", "inconclusive", "no paper value", "untested")
CLAIM_VERDICTS = ("holds", "contradicted", "inconclusive", "untested")
_OPPOSITE = {"less": "greater", "greater": "less"}
TESTS = ("fisher", "welch", "direction", "none")

CellValues = dict[tuple[int, int], dict[str, list[float]]]  # cell -> metric -> trial values


def fisher_p(k1: int, n1: int, k2: int, n2: int, alternative: str = "two-sided") -> float:
    """Fisher's exact test on k1 of n1 against k2 of n2 ("less": the first rate lower)."""
    table = [[k1, n1 - k1], [k2, n2 - k2]]
    return float(stats.fisher_exact(table, alternative=alternative).pvalue)


def welch_p(
    m1: float,
    s1: float,
    n1: int,
    m2: float,
    s2: float,
    n2: int,
    alternative: str = "two-sided",
) -> float:
    """Welch's t-test from summary statistics (means, SDs with ddof 1, counts)."""
    r = stats.ttest_ind_from_stats(m1, s1, n1, m2, s2, n2, equal_var=False, alternative=alternative)
    return float(r.pvalue)


def verdict(p: float | None) -> str:
    """agrees or differs at ALPHA (untested without a p)."""
    if p is None or not math.isfinite(p):
        return "untested"
    return "differs" if p < ALPHA else "agrees"


def _none(reason: str, verdict_: str = "untested") -> dict[str, Any]:
    return {"test": "none", "p": None, "verdict": verdict_, "assumed": reason}


def _count(metric: Metric, xs: list[float]) -> int:
    """The sim's count: successes of a 0/1 value (percent) or the sum (count)."""
    return round(sum(xs) / metric.scale)


def cell(
    metric: Metric, xs: list[float], paper: tuple[float, float | None] | None, paper_n: int | None
) -> dict[str, Any]:
    """One cell's agreement: xs are the sim's trial values (scaled, finite)."""
    if paper is None:
        return _none("the paper gives no value", "no paper value")
    if not metric.compare:
        return _none(metric.why)
    if not xs:
        return _none("no sim trial gave a value")
    mean, sd = paper
    if metric.stat in ORDER_STATS:
        return _none("one trial's value on each side (an order statistic): no spread to test")
    if metric.stat in ("percent", "count"):
        if paper_n is None:
            return _none("the paper's n is not declared")
        k2 = round(mean * paper_n / 100.0) if metric.stat == "percent" else round(mean)
        n1 = len(xs)
        k1 = _count(metric, xs)
        if not (0 <= k2 <= paper_n and 0 <= k1 <= n1):
            return _none(f"counts out of range ({k1} of {n1}, {k2} of {paper_n})")
        p = fisher_p(k1, n1, k2, paper_n)
        return {
            "test": "fisher",
            "p": p,
            "verdict": verdict(p),
            "sim": [k1, n1],
            "paper": [k2, paper_n],
            "assumed": "independent trials with one success probability per cell",
        }
    n1 = len(xs)
    if n1 < 2:
        return _none("one sim trial: no spread to test against")
    m1 = float(sum(xs) / n1)
    s1 = math.sqrt(sum((x - m1) ** 2 for x in xs) / (n1 - 1))
    exact = sd is None
    if not exact and paper_n is None:
        return _none("the paper's n is not declared")
    s2, n2 = (0.0, 2) if exact else (float(sd), int(paper_n or 0))  # type: ignore[arg-type]
    if s1 == 0.0 and s2 == 0.0:
        return _none("no spread on either side")
    if n2 < 2:
        return _none("the paper's n is under 2")
    p = welch_p(m1, s1, n1, float(mean), s2, n2)
    assumed = "roughly normal means"
    if exact:
        assumed += "; the paper gives no SD: its value taken as exact (one-sample t-test)"
    return {"test": "welch", "p": p, "verdict": verdict(p), "paper_n": paper_n, "assumed": assumed}


def _pooled(sel: Selection, values: CellValues, shape: tuple[int, int]) -> list[float]:
    out: list[float] = []
    for c in sel.cells(shape):
        out += values.get(c, {}).get(sel.metric, [])
    return out


def claim_verdict(p: float | None, p_opposite: float | None) -> str:
    """holds (p < ALPHA), contradicted (the opposite direction at p < ALPHA), inconclusive
    (neither), untested (no p)."""
    if p is None or p_opposite is None:
        return "untested"
    if p < ALPHA:
        return "holds"
    return "contradicted" if p_opposite < ALPHA else "inconclusive"


def _exact(x: float, y: float, alt: str) -> tuple[float, float]:
    """The claim's p both ways where neither side varies (a deterministic trial: seeds that
    change nothing): 0 in the direction that holds exactly, 1 in the other; 1 and 1 for a
    tie (inconclusive)."""
    if x == y:
        return 1.0, 1.0
    shown = "less" if x < y else "greater"
    return (0.0, 1.0) if shown == alt else (1.0, 0.0)


def _directions(test: Any, alt: str) -> tuple[float, float]:
    """A one-sided test's p in the claimed direction and in the opposite one."""
    return float(test(alt)), float(test(_OPPOSITE[alt]))


def claim(exp: Experiment, c: Claim, values: CellValues) -> dict[str, Any]:
    """A claim's one-sided tests (both ways) over the pooled trials of its selections."""
    metric = exp.metric(c.a.metric)
    a = _pooled(c.a, values, exp.shape)
    out: dict[str, Any] = {"name": c.name, "expect": c.expect, "text": c.text}

    def untested(why: str) -> dict[str, Any]:
        return {**out, "holds": None, "verdict": "untested", "p": None, "test": "none", "why": why}

    alt = c.expect
    if not a:
        return untested("no trials")
    rate = metric.stat in ("percent", "count")
    if c.b is None:
        assert c.than is not None
        if rate:
            n, k = len(a), _count(metric, a)
            if not 0 <= k <= n:
                return untested(f"a count of {k} in {n} trials is not a rate")
            target = c.than / 100.0 if metric.stat == "percent" else c.than / n
            x = min(max(target, 0.0), 1.0)
            p, q = _directions(lambda d: stats.binomtest(k, n, x, alternative=d).pvalue, alt)
            test = "binomial"
        elif len(set(a)) == 1:  # every trial the same: the sim's value is exact
            p, q, test = *_exact(a[0], c.than, alt), "exact (the trials do not vary)"
        elif len(a) < 2:
            return untested("one trial")
        else:
            p, q = _directions(lambda d: stats.ttest_1samp(a, c.than, alternative=d).pvalue, alt)
            test = "t (one sample)"
    else:
        b = _pooled(c.b, values, exp.shape)
        if not b:
            return untested("no trials")
        if rate and metric.stat == exp.metric(c.b.metric).stat:
            k1, k2 = _count(metric, a), _count(exp.metric(c.b.metric), b)
            if not (0 <= k1 <= len(a) and 0 <= k2 <= len(b)):
                return untested(f"counts {k1} of {len(a)}, {k2} of {len(b)} are not rates")
            p, q = _directions(lambda d: fisher_p(k1, len(a), k2, len(b), d), alt)
            test = "fisher"
        elif len(set(a)) == 1 and len(set(b)) == 1:  # no trial varies: the difference is exact
            p, q, test = *_exact(a[0], b[0], alt), "exact (the trials do not vary)"
        elif len(a) < 2 or len(b) < 2:
            return untested("one trial")
        else:
            p, q = _directions(
                lambda d: stats.ttest_ind(a, b, equal_var=False, alternative=d).pvalue, alt
            )
            test = "welch"
    v = claim_verdict(p, q)
    holds = {"holds": True, "contradicted": False}.get(v)
    return {**out, "holds": holds, "verdict": v, "p": p, "p_opposite": q, "test": test}


def evaluate(
    exp: Experiment, values: CellValues
) -> tuple[dict[tuple[int, int], dict[str, Any]], list[dict[str, Any]]]:
    """Every cell's agreement per metric, and every claim; a cell without a paper number
    that a claim's first selection names alone takes the claim's direction test. A
    calibration experiment's claims are its criteria (each marked "calibration"): they
    choose a value, so no cell of it counts as agreement with the paper."""
    claims = [claim(exp, c, values) for c in exp.claims]
    if exp.calibrates:
        claims = [{**r, "calibration": True} for r in claims]
    out: dict[tuple[int, int], dict[str, Any]] = {}
    for i in range(len(exp.rows)):
        for j in range(len(exp.columns)):
            if (i, j) in exp.skip:
                continue
            row: dict[str, Any] = {}
            for m in exp.metrics:
                paper = m.paper[i][j] if m.paper is not None else None
                xs = values.get((i, j), {}).get(m.name, [])
                row[m.name] = cell(m, xs, paper, exp.paper_trials(m, i, j))
            out[i, j] = row
    for c, r in zip(exp.claims, claims, strict=True):
        cells = c.a.cells(exp.shape)
        if exp.calibrates:
            break
        if len(cells) != 1 or cells[0] not in out:
            continue
        entry = out[cells[0]][c.a.metric]
        if entry["verdict"] == "no paper value" and r["p"] is not None:
            word = {"holds": "agrees", "contradicted": "differs"}.get(r["verdict"], r["verdict"])
            out[cells[0]][c.a.metric] = {
                "test": "direction",
                "p": r["p"],
                "verdict": word,
                "assumed": f"the paper's claim: {c.name} ({c.expect}; {r['test']}, one-sided)",
            }
    return out, claims


def totals(cells: list[dict[str, Any]]) -> dict[str, int]:
    """How many cells agree, differ, are inconclusive, untested or have no paper value."""
    out = dict.fromkeys(VERDICTS, 0)
    for c in cells:
        for m in c["metrics"].values():
            a = m.get("agreement")
            if a is not None:
                out[a["verdict"]] += 1
    return out
