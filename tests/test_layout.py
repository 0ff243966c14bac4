"""The package reads top-down: the method's core imports no measurement, measurements import no scene,
scenes import no study or tool; and no two modules import each other at module level."""
from __future__ import annotations

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1] / "sphlab"


def module_name(path: pathlib.Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: pathlib.Path, top_level_only: bool) -> set[str]:
    """Absolute names of the sphlab modules ``path`` imports."""
    tree = ast.parse(path.read_text())
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    out = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("sphlab")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.startswith("sphlab"):
                out.add(mod)
                out |= {f"{mod}.{a.name}" for a in node.names}
    known = {module_name(p) for p in ROOT.rglob("*.py")}
    return {m for m in out if m in known and m != me}


def layer(mod: str) -> int:
    parts = mod.split(".")
    sub = parts[1] if len(parts) > 1 else ""
    if sub in ("measure",):
        return 1
    if sub in ("scenes",):
        return 2
    if sub in ("studies", "tools", "exercises", "cli", "viz"):
        return 3
    return 0


MODULES = sorted(ROOT.rglob("*.py"))
#: the longest a module may be (lines), so that each reads as one piece of the method
MAX_LINES = 600


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_no_import_reaches_a_layer_above(path):
    me = module_name(path)
    above = sorted(m for m in imports(path, top_level_only=False) if layer(m) > layer(me))
    assert not above, f"{me} (layer {layer(me)}) imports {above}"


def test_no_module_level_import_cycle():
    graph = {module_name(p): imports(p, top_level_only=True) for p in MODULES}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph.get(m, ())):
            # a package's __init__ importing its own submodules is not a cycle of the method
            if n.startswith(m + ".") or m.startswith(n + ".") and n == m.rpartition(".")[0]:
                continue
            if state.get(n) == 1:
                raise AssertionError(" -> ".join(stack[stack.index(n):] + [n]))
            if state.get(n) is None:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if state.get(m) is None:
            visit(m)


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_every_relative_import_names_a_module_of_the_package(path):
    """``from .x import y`` inside functions too: a module moved to another folder must not leave a stale one."""
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    missing = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.level and node.module:
            base = package.split(".")
            base = base[:len(base) - node.level + 1]
            rel = pathlib.Path(*base[1:], *node.module.split("."))
            if not ((ROOT / rel).with_suffix(".py").exists() or (ROOT / rel / "__init__.py").exists()):
                missing.append(f"line {node.lineno}: from {'.' * node.level}{node.module}")
    assert not missing, f"{me}: {missing}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: module_name(p))
def test_no_module_is_longer_than_the_limit(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{module_name(path)} has {n} lines (limit {MAX_LINES}): split it along a seam"
