"""A trial's law parameters as the command line names them: NAME=VALUE items, the law's own
and slip prevention's as slip.NAME."""

from __future__ import annotations

from grasplab.app.batch.trialspec import SLIP_PREFIX
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamError, ParamInfo, ParamValue, param_infos, parse_value


def param_catalogue(law: str) -> dict[str, ParamInfo]:
    """Every name `--param` takes for a law: its parameters, and slip prevention's as
    slip.NAME."""
    out = {i.name: i for i in param_infos(CONTROLLERS[law].params_type)}
    out |= {SLIP_PREFIX + i.name: i for i in param_infos(SlipParams)}
    return out


def parse_params(law: str, items: list[str]) -> tuple[dict[str, ParamValue], dict[str, ParamValue]]:
    """NAME=VALUE items (the command line's --param) as (law overrides, slip overrides).

    Raises:
        ParamError: one line naming the item and what it allows.
    """
    known = param_catalogue(law)
    law_over: dict[str, ParamValue] = {}
    slip_over: dict[str, ParamValue] = {}
    for item in items:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep:
            raise ParamError(f"param: {item!r} is not NAME=VALUE")
        if name not in known:
            raise ParamError(f"param: unknown {name!r} for {law}; known: {', '.join(known)}")
        if name.startswith(SLIP_PREFIX):
            slip_over[name.removeprefix(SLIP_PREFIX)] = parse_value(
                known[name], text.strip(), prefix=SLIP_PREFIX
            )
        else:
            law_over[name] = parse_value(known[name], text.strip(), prefix="param ")
    return law_over, slip_over
