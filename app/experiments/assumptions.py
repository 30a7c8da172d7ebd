"""`grasplab assumptions`: the register (controllers.register) with the shipped experiments
that rest on each entry, and the entries the experiment files declare themselves."""

from __future__ import annotations

from typing import Any

from grasplab.app.batch.learning_jobs import LearningSpec
from grasplab.app.batch.trial import TrialSpec
from grasplab.app.experiments.spec import Experiment, catalogue, load
from grasplab.controllers.register import Entry, entries

LEARNING_LAW = "parallel"  # a learning rollout's law (app.batch.learning: the seed000 preset)


def _uses(entry: Entry, exp: Experiment) -> bool:
    u = entry.uses
    if exp.kind not in u.kinds:
        return False
    for job in exp.jobs():
        spec = job.spec
        if isinstance(spec, LearningSpec):
            obj, law = spec.object, LEARNING_LAW
            ok = u.field is None and set(u.when) <= {"cpg"}
        else:
            assert isinstance(spec, TrialSpec)
            obj, law = spec.object, spec.law
            has = {
                "push": spec.pushes > 0 and spec.distance_m > 0,
                "shake": spec.shake,
                "cpg": spec.cpg is not None,
                "fold": spec.reference_profile == "fold",
                "slip": spec.slip,
                "variability": spec.variability != "none",
            }
            ok = all(has[w] for w in u.when)
            if u.field is not None:
                ok = ok and getattr(spec, u.field) == entry.value
        if ok and (not u.objects or obj in u.objects) and (not u.laws or law in u.laws):
            return True
    return False


def _value(v: Any) -> Any:
    """JSON-ready: tuples as lists."""
    if isinstance(v, tuple):
        return [_value(x) for x in v]
    return v


def register_rows() -> list[dict[str, Any]]:
    """Every entry: name, value, unit, source (kind), why (the source's text) and the
    shipped experiments that use it; the experiment files' own entries after the code's."""
    exps = [load(n) for n in catalogue()]
    rows = [
        {
            "name": e.name,
            "value": _value(e.value),
            "unit": e.unit,
            "source": e.source.kind,
            "why": e.source.text,
            "experiments": [x.name for x in exps if _uses(e, x)],
        }
        for e in entries()
    ]
    for x in exps:
        for d in x.assumptions:
            rows.append(
                {
                    "name": f"{x.name}.{d.name}",
                    "value": _value(d.value),
                    "unit": d.unit,
                    "source": d.source.kind,
                    "why": d.source.text,
                    "experiments": [x.name],
                }
            )
    return rows


def _text(v: Any) -> str:
    if isinstance(v, list):
        return "(" + ", ".join(_text(x) for x in v) + ")"
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


def markdown(rows: list[dict[str, Any]]) -> str:
    """The register as the README's table (the README's copy is checked against this)."""
    out = ["| name | value | unit | source | why | experiments |", "|---|---|---|---|---|---|"]
    every = len(catalogue())
    for r in rows:
        exps = ", ".join(r["experiments"]) or "(none shipped)"
        if len(r["experiments"]) == every:
            exps = "all"
        cells = (r["name"], _text(r["value"]), r["unit"], r["source"], r["why"], exps)
        out.append("| " + " | ".join(str(c).replace("|", "/") for c in cells) + " |")
    return "\n".join(out)
