"""No input file can load code: nothing in the project unpickles, evaluates or executes data."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("collab", "perception", "speech", "behaviours", "bench", "recordings", "tests")
#: Modules whose loading runs code from the data.
UNSAFE_MODULES = {"pickle", "_pickle", "cPickle", "dill", "cloudpickle", "joblib", "marshal"}
UNSAFE_MODULES |= {"shelve", "jsonpickle", "torch"}
#: Built-ins that run code given as data.
UNSAFE_BUILTINS = {"eval", "exec", "compile", "__import__"}
#: module.function calls that unpickle or construct arbitrary objects.
UNSAFE_CALLS = {
    ("yaml", "load"),
    ("yaml", "unsafe_load"),
    ("yaml", "full_load"),
    ("yaml", "load_all"),
    ("pd", "read_pickle"),
    ("pandas", "read_pickle"),
}


def sources() -> list[Path]:
    return sorted(p for folder in FOLDERS for p in (ROOT / folder).rglob("*.py"))


def unsafe(path: Path) -> list[str]:
    """What in the file could run code taken from data, as 'line: what'."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        line = getattr(node, "lineno", 0)
        if isinstance(node, ast.Import):
            found += [f"{line}: import {a.name}" for a in node.names if _unsafe_module(a.name)]
        elif isinstance(node, ast.ImportFrom) and node.module and _unsafe_module(node.module):
            found.append(f"{line}: from {node.module} import ...")
        elif isinstance(node, ast.Call):
            func = node.func
            if isinstance(func, ast.Name) and func.id in UNSAFE_BUILTINS:
                found.append(f"{line}: {func.id}(...)")
            if (
                isinstance(func, ast.Attribute)
                and isinstance(func.value, ast.Name)
                and (func.value.id, func.attr) in UNSAFE_CALLS
            ):
                found.append(f"{line}: {func.value.id}.{func.attr}(...)")
            for keyword in node.keywords:
                # np.load(..., allow_pickle=True), or anything that is not a plain False
                if keyword.arg == "allow_pickle" and not (
                    isinstance(keyword.value, ast.Constant) and keyword.value.value is False
                ):
                    found.append(f"{line}: allow_pickle={ast.unparse(keyword.value)}")
    return found


def _unsafe_module(name: str) -> bool:
    return name.split(".")[0] in UNSAFE_MODULES


def test_the_scan_sees_every_package() -> None:
    names = {p.relative_to(ROOT).parts[0] for p in sources()}
    assert {"collab", "perception", "behaviours", "tests"} <= names


@pytest.mark.parametrize(
    "code",
    [
        "import pickle",
        "from marshal import loads",
        "eval(text)",
        "exec(text)",
        "yaml.load(stream)",
        "np.load(path, allow_pickle=True)",
        "np.load(path, allow_pickle=flag)",
    ],
)
def test_the_scan_finds_what_it_looks_for(tmp_path: Path, code: str) -> None:
    path = tmp_path / "module.py"
    path.write_text(code + "\n")
    assert unsafe(path)


def test_nothing_loads_code_from_data() -> None:
    """No pickle, marshal, eval, exec, yaml.load or np.load(allow_pickle=True) anywhere."""
    found = {str(p.relative_to(ROOT)): unsafe(p) for p in sources()}
    assert not {path: what for path, what in found.items() if what}
