"""The simulator's modules import each other without cycles (issue 14: sim/cables.py and
sim/dynamics.py imported each other, one of them inside a function). Function-level imports
count: a cycle hidden in a function is still a cycle."""

from __future__ import annotations

import ast
from pathlib import Path

import cable_transport.sim as sim_pkg

SIM_DIR = Path(sim_pkg.__file__).resolve().parent


def sim_import_graph() -> dict[str, set[str]]:
    """module -> the sibling modules of cable_transport.sim it imports (anywhere in it)."""
    names = {p.stem for p in SIM_DIR.glob("*.py")}
    graph: dict[str, set[str]] = {}
    for p in SIM_DIR.glob("*.py"):
        deps: set[str] = set()
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module:
                    deps.add(node.module.split(".")[0])
                else:  # from . import x
                    deps.update(a.name for a in node.names)
            elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("cable_transport.sim."):
                deps.add(node.module.split(".")[2])
        graph[p.stem] = {d for d in deps if d in names and d != p.stem}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 visiting, 2 done
    stack: list[str] = []

    def visit(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph.get(u, ())):
            if state.get(v) == 1:
                return stack[stack.index(v):] + [v]
            if v not in state:
                found = visit(v)
                if found:
                    return found
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state and u != "__init__":
            found = visit(u)
            if found:
                return found
    return None


def test_sim_modules_have_no_import_cycle():
    graph = sim_import_graph()
    assert "cables" in graph and "dynamics" in graph and "layout" in graph
    assert "dynamics" not in graph["cables"] and "layout" in graph["cables"]
    assert find_cycle({k: v for k, v in graph.items() if k != "__init__"}) is None


def test_cycle_finder_finds_one():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_dynamics_still_exports_the_state_layout():
    from cable_transport.sim import dynamics, layout

    assert dynamics.unpack is layout.unpack and dynamics.pack is layout.pack
    assert dynamics.state_size(8) == 18 + 22 * 8
