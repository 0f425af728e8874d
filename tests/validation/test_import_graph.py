"""The package map (docs/architecture.md) as a test: no import cycle, no arrow against the map.

Every ``import`` in every module counts, also those inside functions, so a cycle cannot be
hidden behind a function-level import.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("model", "geometry", "fea", "hardware", "validation")
#: Which of our packages each package may import (besides itself).
ALLOWED = {
    "model": set(),
    "geometry": {"model"},
    "fea": set(),
    "hardware": {"model"},
    "validation": {"model", "geometry", "fea", "hardware"},
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            found[_module_name(path)] = path
    return found


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """Our modules that ``name`` imports (resolved to the longest known module name)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    is_package = path.name == "__init__.py"
    targets: set[str] = set()
    for node in ast.walk(tree):
        candidates: list[str] = []
        if isinstance(node, ast.Import):
            candidates = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = name.split(".") if is_package else name.split(".")[:-1]
                anchor = anchor[: len(anchor) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            candidates = [f"{base}.{alias.name}" for alias in node.names] + [base]
        for cand in candidates:
            parts = cand.split(".")
            while parts and ".".join(parts) not in known:
                parts.pop()
            if parts:
                target = ".".join(parts)
                if target != name:
                    targets.add(target)
                    break
    return targets


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules)
    return {name: _imports(name, path, known) for name, path in modules.items()}


def _is_ancestor(package: str, module: str) -> bool:
    return module.startswith(package + ".")


def test_no_import_against_the_map():
    wrong = []
    for module, targets in _graph().items():
        top = module.split(".")[0]
        for target in targets:
            other = target.split(".")[0]
            if other != top and other not in ALLOWED[top]:
                wrong.append(f"{module} -> {target}")
    assert not wrong, "imports against the map: " + ", ".join(sorted(wrong))


def test_no_import_cycle():
    graph = _graph()
    # A package's __init__ importing its own submodules (re-exports) is not a cycle when the
    # submodule imports a sibling through the package path; count only module-to-module
    # arrows that are not child -> ancestor package.
    edges = {m: {t for t in ts if not _is_ancestor(t, m)} for m, ts in graph.items()}
    state: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                cycles.append([*stack[stack.index(nxt):], nxt])
            elif state.get(nxt) is None:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if state.get(node) is None:
            visit(node)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles[:5])


def _modules_importing(name: str) -> list[str]:
    users = []
    for module, path in _modules().items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            if any(n == name or n.startswith(name + ".") for n in names):
                users.append(module)
                break
    return sorted(users)


@pytest.mark.parametrize(
    ("library", "only"),
    [("tomllib", ["validation.edge.files"]), ("rich", ["validation.edge.progress"])],
)
def test_library_has_one_home(library, only):
    assert _modules_importing(library) == only


def test_validation_uses_plain_imports():
    offenders = [
        str(path.relative_to(ROOT))
        for path in (ROOT / "validation").rglob("*.py")
        if "import_module" in path.read_text(encoding="utf-8")
    ]
    assert not offenders


def test_the_graph_sees_function_level_imports(tmp_path):
    """The walker must count an import inside a function (the way cycles used to hide)."""
    src = tmp_path / "m.py"
    src.write_text("def f():\n    from fea.newton import solve_problem\n")
    assert _imports("fea.problem", src, {"fea.problem", "fea.newton"}) == {"fea.newton"}
