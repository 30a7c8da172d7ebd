"""`grasplab assumptions`: the register (core.register) with the shipped experiments
that rest on each entry, and the entries the experiment files declare themselves."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from grasplab.app.batch.learning import LAW_PRESET, ROLLOUT_PARAMS
from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.declaring import entries
from grasplab.app.experiments.spec import Experiment, catalogue, load
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import get_preset
from grasplab.core.params import param_infos
from grasplab.core.register import Entry


@dataclass(frozen=True)
class _Profile:
    """What decides whether a job rests on an entry; an experiment's jobs, deduplicated."""

    learning: bool
    object: str
    law: str
    preset: str | None
    own: frozenset[str]  # the parameters it sets itself (slip.NAME: slip prevention's)
    has: frozenset[str]  # what Uses.when can ask for
    fields: tuple[tuple[str, Any], ...]  # the TrialSpec fields that entries are defaults of


_DEFAULTS = TrialSpec()


def _profiles(exp: Experiment, field_names: tuple[str, ...]) -> set[_Profile]:
    out = set()
    for job in exp.jobs():
        spec = job.spec
        if isinstance(spec, LearningSpec):
            # A rollout is a CPG grasp with the trial's defaults (app.batch.learning).
            law = get_preset(LAW_PRESET).law
            own = frozenset(ROLLOUT_PARAMS)
            fields = tuple((f, getattr(_DEFAULTS, f)) for f in field_names)
            out.add(_Profile(True, spec.object, law, LAW_PRESET, own, frozenset({"cpg"}), fields))
            continue
        assert isinstance(spec, TrialSpec)
        has = {
            "push": spec.pushes > 0 and spec.distance_m > 0,
            "shake": spec.shake,
            "cpg": spec.cpg is not None,
            "fold": spec.reference_profile == "fold",
            "slip": spec.slip,
            "variability": spec.variability != "none",
            "random-start": spec.start_grasp == "random",
            "identify": spec.drive_step_m != 0.0,
            "base-ft": spec.force_sensor == "base-ft",
            "links": spec.force_sensor == "links",
            "skin": spec.soft_model == "skin",
        }
        own = frozenset(spec.controller_params) | {f"slip.{k}" for k in spec.slip_params}
        fields = tuple((f, getattr(spec, f)) for f in field_names)
        flags = frozenset(k for k, v in has.items() if v)
        out.add(_Profile(False, spec.object, spec.law, spec.preset, own, flags, fields))
    return out


def _sets(law: str, preset: str | None) -> tuple[set[str], set[str]]:
    """The law's parameter names, and those its preset sets (slip.NAME for slip's)."""
    names = {i.name for i in param_infos(CONTROLLERS[law].params_type)}
    if preset is None:
        return names, set()
    p = get_preset(preset)
    return names, set(p.params) | {f"slip.{k}" for k in p.slip}


def _rests_on(entry: Entry, job: _Profile) -> bool:
    """Whether a job runs the entry's value: a preset's entry when it runs that preset, a
    law's default when neither its preset nor the job itself sets the parameter."""
    u = entry.uses
    if not set(u.when) <= job.has:
        return False
    fields = dict(job.fields)
    if u.field is not None and fields[u.field] != entry.value:
        return False
    if any(fields[f] is not None for f in u.unless):
        return False
    if u.presets and job.preset not in u.presets:
        return False
    if u.param is not None:
        names, by_preset = _sets(job.law, job.preset)
        if u.param in job.own or (not u.presets and u.param in by_preset):
            return False
        if not u.param.startswith("slip.") and u.param not in names:
            return False
    return (not u.objects or job.object in u.objects) and (not u.laws or job.law in u.laws)


def _value(v: Any) -> Any:
    """JSON-ready: tuples as lists."""
    if isinstance(v, tuple):
        return [_value(x) for x in v]
    return v


def register_rows() -> list[dict[str, Any]]:
    """Every entry: name, value, unit, source (kind), why (the source's text) and the
    shipped experiments that use it; the experiment files' own entries after the code's."""
    exps = [load(n) for n in catalogue()]
    every = entries()
    field_names = tuple(
        sorted({f for e in every for f in (e.uses.field, *e.uses.unless) if f is not None})
    )
    jobs = {x.name: _profiles(x, field_names) for x in exps}

    def uses(e: Entry, x: Experiment) -> bool:
        return x.kind in e.uses.kinds and any(_rests_on(e, j) for j in jobs[x.name])

    rows = [
        {
            "name": e.name,
            "value": _value(e.value),
            "unit": e.unit,
            "source": e.source.kind,
            "why": e.source.text,
            "experiments": [x.name for x in exps if uses(e, x)],
        }
        for e in every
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
