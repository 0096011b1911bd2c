"""A small TOML writer for configuration values: what `tomllib.loads` reads back equal."""

from __future__ import annotations

import datetime as dt
import math
import os
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")
_ESCAPES = {
    '"': '\\"',
    "\\": "\\\\",
    "\b": "\\b",
    "\t": "\\t",
    "\n": "\\n",
    "\f": "\\f",
    "\r": "\\r",
}


def dumps_toml(table: Mapping[str, Any]) -> str:
    """TOML text of a nested mapping.

    Values: str, int, float (nan and inf too), bool, date, time and datetime, lists and tuples of
    those, mappings (tables) and lists of mappings (arrays of tables, `[[human.motions]]`); numpy
    scalars and arrays become their Python values and paths strings. TOML has no null, so a key
    whose value is None is left out (a reader then sees its default); None inside a list is an
    error. Floats are written with `repr`, the shortest text that parses back to the same float.
    """
    lines: list[str] = []
    _table(lines, (), _normalise(table, ()))
    return "\n".join(lines).lstrip("\n") + "\n"


def _table(
    lines: list[str], path: tuple[str, ...], table: dict[str, Any], array: bool = False
) -> None:
    plain = [(k, v) for k, v in table.items() if not _is_table(v) and not _is_table_array(v)]
    tables = [(k, v) for k, v in table.items() if _is_table(v)]
    arrays = [(k, v) for k, v in table.items() if _is_table_array(v)]
    dotted = ".".join(_key(k) for k in path)
    if array:
        lines += ["", f"[[{dotted}]]"]
    elif path and (plain or not (tables or arrays)):
        # a table holding only sub-tables needs no header; an empty one does, to exist at all
        lines += ["", f"[{dotted}]"]
    lines += [f"{_key(k)} = {_value(v)}" for k, v in plain]
    for key, sub in tables:
        _table(lines, (*path, key), sub)
    for key, items in arrays:
        for item in items:
            _table(lines, (*path, key), item, array=True)


def _is_table(value: Any) -> bool:
    return isinstance(value, dict)


def _is_table_array(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _normalise(value: Any, path: tuple[str, ...]) -> Any:
    """Plain Python values: dicts, lists, str, bool, int, float, dates; None where left out."""
    where = ".".join(path) or "the top level"
    if isinstance(value, np.generic | np.ndarray):  # before float: np.float64 is a float
        return _normalise(value.tolist(), path)
    if value is None or isinstance(value, str | bool | int | float | dt.date | dt.time):
        if isinstance(value, dt.time) and value.tzinfo is not None:
            raise ValueError(f"{where}: TOML has no time of day with a time zone")
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, Mapping):
        out = {}
        for key, item in value.items():
            if not isinstance(key, str):
                raise ValueError(f"{where}: TOML keys are strings, not {type(key).__name__}")
            normal = _normalise(item, (*path, key))
            if normal is not None:
                out[key] = normal
        return out
    if isinstance(value, Sequence):
        items = [_normalise(item, (*path, f"[{i}]")) for i, item in enumerate(value)]
        if any(item is None for item in items):
            raise ValueError(f"{where}: TOML has no null, so a list cannot hold None")
        return items
    raise ValueError(
        f"{where}: a {type(value).__name__} has no TOML form (valid: str, int, float, bool, "
        "date/time, lists and tables of those)"
    )


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _string(key)


def _string(text: str) -> str:
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _value(value: Any) -> str:
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, dt.date | dt.time):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    raise AssertionError(f"not normalised: {value!r}")  # pragma: no cover
