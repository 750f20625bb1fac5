"""The house's layering, read from the source: no import circle, no upward import.

Each package of ``consensus/`` and ``app/`` is a layer; a module may import its own
layer and those below it, never one above (the order is the list below, the same as
each package's docstring says). Imports inside functions count too: a lazy import
saves start-up, it does not make an upward dependency right. ``consensus`` never
imports ``app`` or ``benchmarks``. Module-level imports form no circle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx
import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Lowest first. ``consensus/__init__.py`` (the lazy public names) and
#: ``app/__init__.py`` (``create_app``) stand above their packages and are left out.
CONSENSUS_LAYERS = [("errors",), ("limits", "display", "twin_threads", "decided"), ("network",),
                    ("centralised",), ("distributed",), ("analysis",), ("drawing",),
                    ("readwrite",), ("cli",)]
APP_LAYERS = [("ids", "messages", "bundled", "memory", "preload"), ("jobs",), ("limits",), ("state",), ("editor",),
              ("compute",), ("components",), ("callbacks",), ("layout",), ("server",), ("entry", "wsgi")]


def _modules():
    """``{dotted name: (path, is_package)}`` of every module of both packages."""
    out = {}
    for top in ("consensus", "app"):
        for path in (ROOT / top).rglob("*.py"):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            init = parts[-1] == "__init__"
            out[".".join(parts[:-1] if init else parts)] = (path, init)
    return out


MODULES = _modules()


def _lazy_names() -> dict:
    """``consensus``'s public names -> the module that defines them (its ``_LAZY`` map)."""
    tree = ast.parse((ROOT / "consensus" / "__init__.py").read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "_LAZY":
            return {k: "consensus" + v for k, v in ast.literal_eval(node.value).items()}
    raise AssertionError("consensus/__init__.py has no _LAZY map")


LAZY = _lazy_names()


def _imports(name: str):
    """``(target module, at module level)`` for every import of module ``name``."""
    path, init = MODULES[name]
    package = name if init else name.rsplit(".", 1)[0]
    tree = ast.parse(path.read_text())
    top_level = {id(n) for n in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, id(node) in top_level
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                full = f"{base}.{alias.name}"
                if full in MODULES:
                    yield full, id(node) in top_level
                elif base == "consensus" and alias.name in LAZY:
                    yield LAZY[alias.name], id(node) in top_level
                else:
                    yield base, id(node) in top_level


#: The upward imports allowed, each inside a function only (never at import time): the
#: results' ``figure()`` methods (issue 22, the plot-accessor pattern of pandas'
#: ``DataFrame.plot`` and python-control's ``response.plot()``) draw through
#: :mod:`consensus.drawing` on first use, so a result stays a plain record.
LAZY_UPWARD = {
    ("consensus.centralised.result", "consensus.drawing.figures"),
    ("consensus.centralised.result", "consensus.analysis.bounds"),   # V(t)'s guaranteed rate line
    ("consensus.distributed.engine", "consensus.drawing.raster"),
}


def _layer(name: str):
    """``(package, rank)`` of a module, or None for the two packages' own ``__init__``."""
    parts = name.split(".")
    if len(parts) == 1:
        return None
    layers = CONSENSUS_LAYERS if parts[0] == "consensus" else APP_LAYERS
    return parts[0], next(i for i, names in enumerate(layers) if parts[1] in names)


def test_every_module_has_a_layer_and_every_package_a_docstring():
    for name, (path, init) in MODULES.items():
        if "." in name:
            assert _layer(name) is not None, name
        if init:
            assert ast.get_docstring(ast.parse(path.read_text())), f"{path} has no docstring"


@pytest.mark.parametrize("name", sorted(n for n in MODULES if "." in n))
def test_no_upward_import(name):
    top, rank = _layer(name)
    for target, top_level in _imports(name):
        if (name, target) in LAZY_UPWARD:
            assert not top_level, f"{name} imports {target} at import time: only inside figure()"
            continue
        root = target.split(".")[0]
        if top == "consensus":
            assert root not in ("app", "benchmarks", "tests"), f"{name} imports {target}"
        if root != top or target == top:
            continue
        layer = _layer(target)
        assert layer is None or layer[1] <= rank, (
            f"{name} (layer {rank}) imports {target} (layer {layer[1]}), a layer above it")


def test_no_import_circle_at_module_level():
    graph = nx.DiGraph()
    for name in MODULES:
        for target, top_level in _imports(name):
            if top_level and target in MODULES and target != name:
                graph.add_edge(name, target)
    cycles = list(nx.simple_cycles(graph))
    # a package's __init__ importing its own submodules is not a circle of concepts
    cycles = [c for c in cycles if not all(m.startswith(min(c, key=len)) for m in c)]
    assert not cycles, f"import circles: {cycles[:3]}"


def test_the_top_levels_stay_small():
    """Issue 19: at most about 12 modules at the top of ``consensus/`` and ``app/``."""
    for top in ("consensus", "app"):
        modules = [p for p in (ROOT / top).glob("*.py")]
        assert len(modules) <= 12, (top, sorted(p.name for p in modules))


def test_every_internal_import_names_something_that_exists():
    """Lazy imports inside functions fail only when the function runs; this finds them at
    once (a module moved or split, a name renamed)."""
    import importlib

    missing = []
    for name, (path, init) in sorted(MODULES.items()):
        package = name if init else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.ImportFrom):
                continue
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[:len(parts) - node.level + 1] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            if base.split(".")[0] not in ("consensus", "app"):
                continue
            module = importlib.import_module(base)
            missing += [f"{name}: from {base} import {a.name}" for a in node.names
                        if not hasattr(module, a.name) and f"{base}.{a.name}" not in MODULES]
    assert not missing, missing
