"""The package's import graph is layered: every import (inside functions too) goes to the same or a lower
layer, there is no import cycle, and no private name crosses a module's border, into the tests neither.

``LAYERS`` is the architecture (CONTRIBUTING.md, "How the package is layered"): lowest first; a module
matches the first pattern that fits it. A plant module (``dynmodels.plants.<name>``) and a suite domain
(``dynmodels.suite.<name>``) fit a pattern, so a new plant needs no edit here; a new top-level module does.
"""

from __future__ import annotations

import ast
import fnmatch
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "dynmodels"

LAYERS = [
    ["dynmodels.errors", "dynmodels.version"],
    ["dynmodels.limits", "dynmodels.params", "dynmodels.files", "dynmodels.hooks", "dynmodels.mjwarn",
     "dynmodels.plugins", "dynmodels.namespace"],
    ["dynmodels.inputs", "dynmodels.trajectory", "dynmodels.stability", "dynmodels.datasets"],
    ["dynmodels.reference", "dynmodels.reference.*", "dynmodels.sim", "dynmodels.autodiff", "dynmodels.mjx"],
    ["dynmodels.plant"],
    ["dynmodels.checkspec", "dynmodels.drawspec", "dynmodels.population"],
    ["dynmodels.plants.*"],
    ["dynmodels.plants"],
    ["dynmodels.videoargs", "dynmodels.check"],
    ["dynmodels.plot"],
    ["dynmodels.render"],
    ["dynmodels.suite.base", "dynmodels.suite.control"],
    ["dynmodels.suite.*"],
    ["dynmodels.suite"],
    ["dynmodels.baselines"],
    ["dynmodels.gym", "dynmodels.sweeps", "dynmodels.docs", "dynmodels.identify", "dynmodels.functional"],
    ["dynmodels.gallery"],
    ["dynmodels.tour"],
    ["dynmodels.cli", "dynmodels.__main__"],
    ["dynmodels"],
]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def layer(name: str) -> int | None:
    for i, patterns in enumerate(LAYERS):
        if any(fnmatch.fnmatchcase(name, p) for p in patterns):
            return i
    return None


def owner(name: str) -> str | None:
    """The package module that ``name`` (a module or an object inside one) lives in."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def imports(path: Path, name: str):
    """(line, imported module, imported names, bindings) for every import of a dynmodels module in ``path``;
    bindings maps a local name to the module it is bound to."""
    is_package = path.name == "__init__.py"
    tree = ast.parse(path.read_text(), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                target = owner(a.name)
                if target:  # `import dynmodels.sim` binds dynmodels; `import dynmodels.sim as sim` binds sim
                    local = a.asname or a.name.split(".")[0]
                    yield node.lineno, target, [], {local: target if a.asname else "dynmodels"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_package else name.split(".")[:-1]
                base = base[:len(base) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            if not owner(source):
                continue
            for a in node.names:
                full = f"{source}.{a.name}"
                if full in MODULES:  # `from . import sim`: the module itself
                    yield node.lineno, full, [], {a.asname or a.name: full}
                else:
                    yield node.lineno, owner(source), [a.name], {}


def private(attr: str) -> bool:
    return attr.startswith("_") and not (attr.startswith("__") and attr.endswith("__"))


def graph():
    edges, problems = {}, []
    for name, path in MODULES.items():
        edges[name] = set()
        bound = {}
        for line, target, names, bindings in imports(path, name):
            bound.update(bindings)
            if target != name:
                edges[name].add((target, line))
                problems += [f"{name}:{line} imports the private name {target}.{n}" for n in names if private(n)]
        problems += _private_attributes(path, name, bound)
    return edges, problems


def _private_attributes(path: Path, name: str, bound: dict) -> list[str]:
    """``sim._split``-style uses of another package module's private name through a module binding."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Attribute) and private(node.attr):
            chain, value = [node.attr], node.value
            while isinstance(value, ast.Attribute):
                chain.append(value.attr)
                value = value.value
            if isinstance(value, ast.Name) and value.id in bound and bound[value.id] != name:
                dotted = ".".join([bound[value.id]] + chain[::-1][:-1])
                if owner(dotted) == dotted or dotted == bound[value.id]:  # the module itself, not an object in it
                    found.append(f"{name or path.name}:{node.lineno} uses the private name {dotted}.{node.attr}")
    return found


def cycles(edges) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w, _ in edges.get(v, ()):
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
                out.append(sorted(comp))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_the_walk_sees_function_level_imports(tmp_path):
    """The graph counts an import inside a function: the walk is not only of a module's top."""
    edges, _ = graph()
    text = MODULES["dynmodels.cli"].read_text()
    assert "\n    from ." in text or "\n        from ." in text, "cli no longer imports inside a function: pick another"
    inner = {t for t, _ in edges["dynmodels.cli"]}
    assert len(inner) >= 8, inner


def test_every_module_has_a_layer():
    assert [n for n in MODULES if layer(n) is None] == [], "place the new module in LAYERS (and CONTRIBUTING.md)"


def test_no_import_cycle():
    edges, _ = graph()
    assert cycles(edges) == []


def test_no_upward_import():
    edges, _ = graph()
    upward = [f"{a}:{line} imports {b} (layer {layer(b)} above {layer(a)})"
              for a, targets in edges.items() for b, line in sorted(targets) if layer(b) > layer(a)]
    assert upward == []


def test_no_private_name_crosses_a_module():
    _, problems = graph()
    assert problems == []


TESTS = sorted((ROOT / "tests").rglob("*.py")) + sorted((ROOT / "benchmarks").rglob("*.py"))


@pytest.mark.parametrize("path", TESTS, ids=lambda p: str(p.relative_to(ROOT)))
def test_tests_use_public_names(path):
    found = []
    bound = {}
    for line, target, names, bindings in imports(path, "tests"):
        bound.update(bindings)
        found += [f"{line}: imports {target}.{n}" for n in names if private(n)]
    found += _private_attributes(path, "", bound)
    assert found == []


def test_the_layers_are_documented():
    """CONTRIBUTING.md lists the layers as LAYERS has them, one line a layer."""
    text = (ROOT / "CONTRIBUTING.md").read_text()
    for patterns in LAYERS:
        line = ", ".join(f"`{p}`" for p in patterns)
        assert line in text, f"CONTRIBUTING.md's layer list lacks the line {line}"
