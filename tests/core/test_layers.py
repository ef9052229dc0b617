"""The package's layers, read from the code's own imports (every import, at module level or
inside a function): each module imports only from its own layer or the layers below it, no
import chain comes back to where it started, and no module takes another's private name."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import squeal

SRC = Path(squeal.__file__).parent

#: Layer of each top-level name of the package, lowest first. ``stats`` and ``physics`` share a
#: rank but may not import each other; ``book``, ``plotting`` and, above them, ``report`` and
#: ``cli`` sit on top.
RANK = {"errors": 0, "paper": 0, "models": 0, "results": 0, "paths": 0, "__init__": 0,
        "cache": 1, "io": 2, "stats": 3, "physics": 3, "analysis": 4, "studies": 5,
        "book": 6, "plotting": 6, "report": 7, "cli": 7, "__main__": 8}
#: Pairs of packages of one rank that must not import each other.
APART = {("stats", "physics"), ("physics", "stats")}


def module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def imports(path: Path):
    """(imported module, names taken) of every import of a squeal module in ``path``."""
    tree = ast.parse(path.read_text())
    here = module_name(path).split(".")
    package = here if path.name == "__init__.py" else here[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "squeal":
                    yield alias.name, []
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package[:len(package) - node.level + 1] + ([base] if base else []))
            if base.split(".")[0] != "squeal":
                continue
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if (SRC.parent / (sub.replace(".", "/") + ".py")).exists() or \
                        (SRC.parent / sub.replace(".", "/")).is_dir():
                    yield sub, []
                else:
                    yield base, [alias.name]


def layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


MODULES = sorted(SRC.rglob("*.py"))
GRAPH = {module_name(p): {m for m, _ in imports(p)} - {module_name(p)} for p in MODULES}


def test_every_module_is_in_a_known_layer():
    assert {layer(m) for m in GRAPH} <= set(RANK)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_imports_only_go_down(path):
    here = module_name(path)
    wrong = []
    for target, _ in imports(path):
        a, b = layer(here), layer(target)
        if target == "squeal" or b == "__init__":
            continue
        if RANK[b] > RANK[a] or (a, b) in APART:
            wrong.append(target)
    assert not wrong, f"{here} imports upwards: {wrong}"


def private_uses(path: Path) -> list[str]:
    """Private names of other squeal modules that ``path`` takes: imported by name, or read as
    an attribute of a module it imported (``passes.squeal_column``)."""
    taken = [f"{m}.{n}" for m, names in imports(path) for n in names
             if n.startswith("_") and not n.startswith("__")]
    tree = ast.parse(path.read_text())
    aliases = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("squeal"):
            for alias in node.names:
                aliases[alias.asname or alias.name] = f"{node.module}.{alias.name}"
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("squeal") and alias.asname:
                    aliases[alias.asname] = alias.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                and node.value.id in aliases and node.attr.startswith("_")
                and not node.attr.startswith("__")):
            taken.append(f"{aliases[node.value.id]}.{node.attr}")
    return sorted(set(taken))


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_no_private_name_is_imported_from_another_module(path):
    taken = private_uses(path)
    assert not taken, f"{module_name(path)} imports private names: {taken}"


def test_no_import_circles():
    state, circles = {}, []

    def visit(node, stack):
        state[node] = "open"
        for nxt in sorted(GRAPH.get(node, ())):
            if nxt not in GRAPH:
                continue
            if state.get(nxt) == "open":
                circles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = "done"

    for node in sorted(GRAPH):
        if node not in state:
            visit(node, [node])
    # a package's __init__ importing its own submodules is no circle of ideas
    circles = [c for c in circles if not any(m.rsplit(".", 1)[0] == n or n.rsplit(".", 1)[0] == m
                                             for m, n in zip(c, c[1:], strict=False))]
    assert not circles, circles


def test_at_most_ten_modules_at_the_top():
    top = [p.name for p in SRC.glob("*.py")]
    assert len(top) <= 10, top
