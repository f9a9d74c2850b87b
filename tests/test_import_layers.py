"""The import graph of tcl_sb3: no circle, and no import from a lower layer up to a higher one.

Every ``import`` of every module counts, at module level or inside a function (and under
``TYPE_CHECKING``), and so does every entry point named by path (``"tcl_sb3.x:attr"``, what
the registry and the benchmark import by string).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: The layers, low to high: a module may import its own layer and the ones below it.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("tcl_sb3.common",),  # shared pieces: constraint files, reward nets, checks, costs
    ("tcl_sb3.demonstrations",),
    ("tcl_sb3.sac_lag", "tcl_sb3.tqc_lag", "tcl_sb3.crossq_lag"),  # the constrained learners
    ("tcl_sb3.tcl", "tcl_sb3.baselines"),  # the constraint learners and their registry
    ("tcl_sb3.transfer", "tcl_sb3.evaluation", "tcl_sb3.experts", "tcl_sb3.pipeline"),
    ("tcl_sb3.benchmark",),
    ("tcl_sb3.cli", "tcl_sb3"),  # the command line; the package's lazy top-level names
)

_ENTRY_POINT = re.compile(r"^(tcl_sb3(?:\.\w+)+):[\w.]+$")


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted((ROOT / "tcl_sb3").rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _module_of(name: str) -> str:
    """The module ``name`` lies in (a dotted name may go on into a module's attributes)."""
    while name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def _imports(module: str) -> tuple[set[str], set[str]]:
    """The tcl_sb3 modules ``module`` imports, and those it names as entry points."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    imported, by_path = set(), set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            imported |= {_module_of(a.name) for a in node.names if a.name.startswith("tcl_sb3")}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1])
                base = f"{parent}.{base}" if base else parent
            if base.split(".")[0] == "tcl_sb3":
                for alias in node.names:
                    full = f"{base}.{alias.name}"
                    imported.add(full if full in MODULES else _module_of(base))
        elif isinstance(node, ast.Constant) and isinstance(node.value, str):
            match = _ENTRY_POINT.match(node.value)
            if match:
                by_path.add(_module_of(match.group(1)))
    return imported - {module}, by_path - {module}


GRAPH = {module: _imports(module) for module in MODULES}


def layer(module: str) -> int:
    """The index in :data:`LAYERS` of the layer ``module`` belongs to."""
    for index, packages in enumerate(LAYERS):
        for package in packages:
            if module == package or (package != "tcl_sb3" and module.startswith(package + ".")):
                return index
    raise AssertionError(f"{module} is in no layer: add it to LAYERS in {__file__}.")


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_import_goes_up_a_layer(module: str) -> None:
    imported, by_path = GRAPH[module]
    upward = sorted(m for m in imported | by_path if layer(m) > layer(module))
    assert not upward, f"{module} (layer {layer(module)}) imports the higher {upward}"


def test_no_import_circle() -> None:
    # Tarjan's strongly connected components of the import graph
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    circles: list[list[str]] = []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        for other in GRAPH[module][0]:
            if other not in index:
                visit(other)
                low[module] = min(low[module], low[other])
            elif other in stack:
                low[module] = min(low[module], index[other])
        if low[module] == index[module]:
            component = [stack.pop()]
            while component[-1] != module:
                component.append(stack.pop())
            if len(component) > 1:
                circles.append(sorted(component))

    for module in MODULES:
        if module not in index:
            visit(module)
    assert not circles, f"import circles: {circles}"


def test_the_graph_sees_function_level_and_path_imports() -> None:
    # the benchmark's jobs import evaluation inside a function; the registry names TCL by path
    assert "tcl_sb3.evaluation" in GRAPH["tcl_sb3.benchmark.jobs"][0]
    assert "tcl_sb3.tcl" in GRAPH["tcl_sb3.baselines.registry"][1]
    assert layer("tcl_sb3.common.reward_nets") < layer("tcl_sb3.tcl.tcl")


def test_transfer_and_evaluation_know_no_method() -> None:
    # They read any constraint through its interface (tcl_sb3.common.constraint.Constraint)
    for module in ("tcl_sb3.transfer", "tcl_sb3.evaluation"):
        imported, by_path = GRAPH[module]
        methods = sorted(m for m in imported | by_path if layer(m) == layer("tcl_sb3.tcl"))
        assert not methods, f"{module} imports {methods}"
