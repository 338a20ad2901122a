"""The import graph of ``seg_env`` (the ``agents/`` folder installs as ``seg_env.agents``): no
loops, and the env side never imports the lab.

Edges come from the source with :mod:`ast`, imports inside functions included. ``from a.b import
c`` is an edge to ``a.b.c`` when that is a module and to ``a.b`` otherwise, never to the parent
packages; a package's ``__init__`` importing its own children is no loop.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: top-level folder -> the dotted name it installs as
SOURCES = {"seg_env": "seg_env", "agents": "seg_env.agents"}
ENV_SIDE = "seg_env.envs"
LAB = "seg_env.lab"


def modules() -> dict[str, tuple[Path, bool]]:
    """Dotted module name -> (file, is a package's ``__init__``)."""
    found = {}
    for folder, dotted in SOURCES.items():
        for path in (ROOT / folder).rglob("*.py"):
            parts = list(path.relative_to(ROOT / folder).with_suffix("").parts)
            init = parts[-1] == "__init__"
            if init:
                parts = parts[:-1]
            found[".".join([dotted, *parts])] = (path, init)
    return found


def edges(mods: dict[str, tuple[Path, bool]]) -> dict[str, set[str]]:
    """Module -> the modules of ours it imports (anywhere in the file)."""
    graph: dict[str, set[str]] = {}
    for name, (path, init) in mods.items():
        package = name if init else name.rpartition(".")[0]
        out: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = package.split(".")
                    anchor = anchor[: len(anchor) - node.level + 1]
                    base = ".".join([*anchor, base] if base else anchor)
                for alias in node.names:
                    child = f"{base}.{alias.name}"
                    targets.append(child if child in mods else base)
            for target in targets:
                while target and target not in mods:  # `import a.b.c` of a non-module tail
                    target = target.rpartition(".")[0]
                if not target or target == name:
                    continue
                if init and target.startswith(name + "."):
                    continue  # a package handing on its own children
                out.add(target)
        graph[name] = out
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of modules, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                return [*stack[stack.index(nxt) :], nxt]
            if nxt not in state:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_graph_sees_the_packages() -> None:
    graph = edges(modules())
    assert "seg_env.envs.env" in graph and "seg_env.agents.cli" in graph
    assert "seg_env.engine.simulation" in graph["seg_env.envs.beds"]


def test_no_import_loops() -> None:
    cycle = find_cycle(edges(modules()))
    assert cycle is None, "import loop: " + " -> ".join(cycle or [])


def test_the_env_side_does_not_import_the_lab() -> None:
    graph = edges(modules())
    bad = {
        (m, t)
        for m, targets in graph.items()
        if m == ENV_SIDE or m.startswith(ENV_SIDE + ".")
        for t in targets
        if t == LAB or t.startswith(LAB + ".")
    }
    assert not bad, f"env-side modules import the lab: {sorted(bad)}"


def test_the_loop_finder_finds_loops() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set(), "c": {"b"}}) is None
