"""The packages' layers (DESIGN.md, "The flow of data"): each imports only the layers below it,
and no module imports itself back through others. Read from the source, so an import inside a
function counts as much as one at the top."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TOPS = ("core", "sim", "controllers", "app")

# What each layer may import besides itself, lowest first.
MAY_IMPORT: dict[str, tuple[str, ...]] = {
    "core": (),
    "sim": ("core",),
    "controllers": ("core",),
    "app.rig": ("core", "sim", "controllers"),
    "app.batch": ("core", "sim", "controllers", "app.rig"),
    "app.experiments": ("core", "sim", "controllers", "app.rig", "app.batch"),
    "app.live": ("core", "sim", "controllers", "app.rig", "app.batch"),
    "app.export": ("core", "sim", "controllers", "app.rig", "app.batch", "app.live"),
    "app.viewer": ("core", "sim", "controllers", "app.rig", "app.batch", "app.live", "app.export"),
    "app.web": (
        *("core", "sim", "controllers", "app.rig", "app.batch"),
        *("app.experiments", "app.live", "app.viewer", "app.export"),
    ),
    "app.cli": ("core", "sim", "controllers", "app"),
    "app": ("core", "sim", "controllers"),  # app/__init__.py
}


def _modules() -> dict[str, Path]:
    out = {}
    for top in TOPS:
        for f in (ROOT / top).rglob("*.py"):
            parts = (top, *f.relative_to(ROOT / top).with_suffix("").parts)
            out[".".join(parts).removesuffix(".__init__")] = f
    return out


def _imports(f: Path, known: dict[str, Path]) -> set[str]:
    deps = set()
    for node in ast.walk(ast.parse(f.read_text())):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom) and node.module:
            names = [f"{node.module}.{a.name}" for a in node.names] + [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        for n in names:
            if n.startswith("grasplab."):
                mod = n.removeprefix("grasplab.")
                if mod in known:
                    deps.add(mod)
                    if isinstance(node, ast.ImportFrom):
                        break  # the most specific name that is a module
    return deps


def _graph() -> dict[str, set[str]]:
    known = _modules()
    return {m: _imports(f, known) - {m} for m, f in known.items()}


def _layer(module: str) -> str:
    parts = module.split(".")
    if parts[0] != "app":
        return parts[0]
    return ".".join(parts[:2]) if len(parts) > 1 else "app"


def test_each_layer_imports_only_the_layers_below_it() -> None:
    upward = []
    for m, deps in _graph().items():
        own = _layer(m)
        allowed = MAY_IMPORT[own]
        for d in deps:
            theirs = _layer(d)
            if theirs == own:
                continue
            if not any(theirs == a or theirs.startswith(a + ".") for a in allowed):
                upward.append(f"{m} -> {d}")
    assert not upward, "imports against the layers:\n" + "\n".join(sorted(upward))


def test_no_module_imports_itself_back() -> None:
    graph = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in graph:
        if v not in index:
            visit(v)
    assert not cycles, f"import cycles: {cycles}"


def test_no_module_is_over_400_lines() -> None:
    long = {
        str(f.relative_to(ROOT)): n
        for f in [*_modules().values(), *(ROOT / "tests").glob("*.py")]
        if (n := len(f.read_text().splitlines())) > 400
    }
    assert not long, f"modules over 400 lines: {long}"


def test_every_module_that_declares_register_entries_is_listed() -> None:
    """`grasplab assumptions` imports the listed modules to fill the register: one that
    declares and is not listed shows its entries only when something else imports it."""
    from grasplab.app.experiments.declaring import DECLARING

    declaring = {
        m
        for m, f in _modules().items()
        if m.split(".")[0] != "core"
        and any(f"{call}(" in f.read_text() for call in ("declare", "register_params"))
        and not m.endswith("declaring")
    }
    listed = {d.removeprefix("grasplab.") for d in DECLARING}
    assert declaring == listed, {
        "unlisted": declaring - listed,
        "declare nothing": listed - declaring,
    }
