"""The `--set` path language: one setting of an experiment's declared tables changed by
`PATH=VALUE` (a scanned value is one such assignment)."""

from __future__ import annotations

import copy
import json
import tomllib
from typing import Any

from grasplab.core.params import ParamError


def override(declared: dict[str, Any], assignment: str) -> dict[str, Any]:
    """The declared tables with one setting changed: `PATH=VALUE`, PATH dotted with list
    indexes (`seeds`, `trial.preset`, `rows[0].trial.object`), VALUE in TOML syntax (a bare
    word is a string). The result is checked again by parse.

    Raises:
        ParamError: no `=`, or a path through something that is not a table or a list.
    """
    path, eq, text = assignment.partition("=")
    if not eq or not path:
        raise ParamError(f"set: {assignment!r} is not PATH=VALUE")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    out = copy.deepcopy(declared)
    node: Any = out
    parts = path.replace("]", "").replace("[", ".").split(".")
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ParamError(f"set: {path}: no entry {part!r} (it has {len(node)})")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            raise ParamError(f"set: {path}: {'.'.join(parts[:i])} is not a table")
    return out


def scan_assignment(path: str, value: Any) -> str:
    """The --set assignment of one scanned value (a JSON literal is a TOML one here)."""
    return f"{path}={json.dumps(value)}"
