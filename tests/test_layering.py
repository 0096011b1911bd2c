"""The three floors: an import only ever points down, and only viz imports rerun."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ("perception", "speech", "behaviours", "collab")
#: What each package may import from the project (itself always).
ALLOWED = {
    "perception": {"perception"},
    "speech": {"speech", "perception"},  # only perception.errors, checked below
    "behaviours": {"behaviours", "perception", "speech"},
    "collab": set(PROJECT),
}
LIBRARY_FLOORS = ("perception", "speech", "behaviours")
NO_IO_IN_LIBRARIES = {"rerun", "threading", "time", "subprocess", "socket", "collab"}


def imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


@pytest.mark.parametrize("package", PROJECT)
def test_imports_point_down(package: str) -> None:
    for path in modules(package):
        for name in imports(path):
            top = name.split(".")[0]
            if top in PROJECT:
                assert top in ALLOWED[package], f"{path.relative_to(ROOT)} imports {name}"
                if package == "speech" and top == "perception":
                    assert name == "perception.errors", f"{path.relative_to(ROOT)} imports {name}"


@pytest.mark.parametrize("package", LIBRARY_FLOORS)
def test_libraries_do_no_io_threads_or_viewer(package: str) -> None:
    for path in modules(package):
        bad = {name.split(".")[0] for name in imports(path)} & NO_IO_IN_LIBRARIES
        assert not bad, f"{path.relative_to(ROOT)} imports {bad}"


def test_only_viz_imports_rerun() -> None:
    for package in PROJECT:
        for path in modules(package):
            if "rerun" in {name.split(".")[0] for name in imports(path)}:
                assert path == ROOT / "collab" / "viz.py", f"{path.relative_to(ROOT)} imports rerun"
