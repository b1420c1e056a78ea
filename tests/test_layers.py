"""The package's shape: lower folders never import higher ones, no import cycle, light imports.

Imports are read from the source (every ``import`` statement, at module level or inside a
function, except those under ``if TYPE_CHECKING:``, which never run).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT

PACKAGE = ROOT / "qpcoord"

#: Rank of each top-level part: a part may import only parts of a lower rank (and itself).
RANKS = {
    "geometry": 0, "errors": 0, "version": 0,
    "world": 1, "robots": 1,
    "scenario": 2, "chords": 2,
    "updates": 3, "motion": 3,
    "planning": 4, "results": 4,
    "safety": 5,
    "agents": 6,
    "run": 7,
    "output": 8, "adapters": 8,
    "batch": 9,
    "cli": 10, "__init__": 10,
}  # fmt: skip
#: The public API keeps ``RunResult.plot()``: a thin call into output, made on demand.
ALLOWED = {("qpcoord.results.run", "qpcoord.output.plots_paths")}


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def runtime_imports(path: Path) -> set[str]:
    """The ``qpcoord`` modules a file imports when it runs."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for branch in node.orelse:
                visit(branch)
            return
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("qpcoord"):
            found.add(node.module)
        elif isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("qpcoord"))
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    return found


def graph() -> dict[str, set[str]]:
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    return {
        name: {m for m in runtime_imports(path) if m in files and m != name}
        for name, path in files.items()
    }


def part(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_part_has_a_rank() -> None:
    assert {part(m) for m in graph()} <= set(RANKS)


def test_lower_parts_never_import_higher_ones() -> None:
    wrong = [
        (a, b)
        for a, deps in graph().items()
        for b in deps
        if part(a) != part(b) and RANKS[part(b)] >= RANKS[part(a)] and (a, b) not in ALLOWED
    ]
    assert not wrong, wrong


def test_no_import_cycle() -> None:
    g = graph()
    state: dict[str, int] = {}
    cycle: list[str] = []

    def dfs(node: str, stack: list[str]) -> bool:
        state[node] = 1
        for nxt in sorted(g[node]):
            if state.get(nxt) == 1:
                cycle.extend([*stack[stack.index(nxt) :], nxt] if nxt in stack else [node, nxt])
                return True
            if nxt not in state and dfs(nxt, [*stack, nxt]):
                return True
        state[node] = 2
        return False

    for node in sorted(g):
        if node not in state and dfs(node, [node]):
            break
    assert not cycle, " -> ".join(cycle)


def test_the_reader_sees_lazy_imports_and_skips_type_only_ones(tmp_path: Path) -> None:
    source = tmp_path / "m.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "import qpcoord.geometry\n"
        "if TYPE_CHECKING:\n"
        "    from qpcoord.run.coordinator import solve\n"
        "def f():\n"
        "    from qpcoord.output.files import save_run\n"
    )
    assert runtime_imports(source) == {"qpcoord.geometry", "qpcoord.output.files"}


@pytest.mark.parametrize(
    ("statement", "heavy"),
    [
        ("import qpcoord", ("mujoco", "pinocchio", "casadi", "control")),
        (
            "from qpcoord import load_scenario, solve; "
            "solve(load_scenario('problems/paper/fig7_basic.yaml'), 'qp')",
            ("mujoco", "pinocchio", "casadi"),
        ),
        (
            "from qpcoord import solve; from qpcoord.scenario.generate import scenario; "
            "solve(scenario('random', 4, 0, model='xavier'), 'qp')",
            ("mujoco", "pinocchio", "casadi", "control"),
        ),
    ],
    ids=["import", "planar-run", "holonomic-run"],
)
def test_heavy_libraries_load_only_on_demand(statement: str, heavy: tuple[str, ...]) -> None:
    code = f"{statement}; import sys; print([m for m in {heavy!r} if m in sys.modules])"
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().splitlines()[-1] == "[]"
