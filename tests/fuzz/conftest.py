"""What the fuzz tests of the file readers share: the property, the mutations, a TOML writer.

The property every reader must hold, whatever bytes it is given: it returns a valid object or
raises a `CollabError` whose message (one line) names the file and says what is wrong; it raises
nothing else and it does not hang. Mutations turn a real file into a damaged one: truncated,
bytes garbled, inserted or deleted, lines duplicated, dropped, swapped or replaced, numbers
replaced by odd ones.

The helpers are fixtures (test modules cannot import one another under --import-mode=importlib);
each is a plain function, so a hypothesis test may use it.
"""

from __future__ import annotations

import copy
import datetime
import re
import signal
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, TypeVar

import pytest
from hypothesis import strategies as st

from perception.errors import CollabError

T = TypeVar("T")

HANG_S = 10.0  # [s] a reader that takes longer than this on a small file hangs

ODD_NUMBERS = (
    b"nan",
    b"inf",
    b"-inf",
    b"1e400",
    b"-1e400",
    b"1e-400",
    b"-1",
    b"0",
    b"-0",
    b"99999999999999999999999999999999999999",
    b"9" * 400,
    b"",
    b"abc",
    b"0x10",
    b"true",
    b'"1"',
    b"[]",
    b"1.5.5",
    "\u0661".encode(),  # an Arabic-Indic digit one
    b"\x00",
)


class Hang(BaseException):
    """A reader ran past HANG_S (a BaseException, so no `except Exception` swallows it)."""


@contextmanager
def time_limit(seconds: float) -> Iterator[None]:
    def hang(signum: int, frame: Any) -> None:
        raise Hang(f"the reader took more than {seconds} s")

    previous = signal.signal(signal.SIGALRM, hang)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _reads_or_refuses(
    read: Callable[[], T], path: Path, valid: Callable[[T], None]
) -> T | CollabError:
    """read() returns an object that passes valid(), or raises a CollabError naming path."""
    with time_limit(HANG_S):
        try:
            result = read()
        except CollabError as exc:
            message = str(exc)
            assert path.name in message, f"the error does not name {path.name}: {message}"
            assert "\n" not in message and "\r" not in message, f"not one line: {message!r}"
            assert len(message) > len(str(path)) + 10, f"the error says nothing: {message}"
            return exc
    valid(result)
    return result


@pytest.fixture(scope="session")
def reads_or_refuses() -> Callable[..., Any]:
    """The property of every reader (see the module docstring)."""
    return _reads_or_refuses


def _garble_once(data: st.DataObject, raw: bytes) -> bytes:
    kind = data.draw(
        st.sampled_from(
            ["truncate", "bytes", "insert", "delete", "line", "number"] if raw else ["insert"]
        ),
        label="mutation",
    )
    n = len(raw)
    if kind == "truncate":
        return raw[: data.draw(st.integers(0, n - 1), label="truncate at")]
    if kind == "bytes":
        out = bytearray(raw)
        for _ in range(data.draw(st.integers(1, 8), label="garbled bytes")):
            out[data.draw(st.integers(0, n - 1))] = data.draw(st.integers(0, 255))
        return bytes(out)
    if kind == "insert":
        at = data.draw(st.integers(0, n), label="insert at")
        return raw[:at] + data.draw(st.binary(min_size=1, max_size=40), label="inserted") + raw[at:]
    if kind == "delete":
        start = data.draw(st.integers(0, n - 1), label="delete from")
        return raw[:start] + raw[start + data.draw(st.integers(1, 200), label="deleted") :]
    if kind == "line":
        lines = raw.split(b"\n")
        i = data.draw(st.integers(0, len(lines) - 1), label="line")
        j = data.draw(st.integers(0, len(lines) - 1), label="other line")
        how = data.draw(st.sampled_from(["duplicate", "drop", "swap", "copy", "text"]))
        if how == "duplicate":
            lines.insert(j, lines[i])
        elif how == "drop":
            del lines[i]
        elif how == "swap":
            lines[i], lines[j] = lines[j], lines[i]
        elif how == "copy":
            lines[i] = lines[j]
        else:
            lines[i] = data.draw(st.text(max_size=60), label="line text").encode()
        return b"\n".join(lines)
    numbers = list(re.finditer(rb"-?[0-9]+(\.[0-9]+)?(e-?[0-9]+)?", raw))
    if not numbers:
        return raw
    match = numbers[data.draw(st.integers(0, len(numbers) - 1), label="number")]
    odd = data.draw(st.sampled_from(ODD_NUMBERS), label="odd number")
    return raw[: match.start()] + odd + raw[match.end() :]


def _garble(data: st.DataObject, raw: bytes) -> bytes:
    """One to three mutations of raw, drawn from data."""
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        raw = _garble_once(data, raw)
    return raw


@pytest.fixture(scope="session")
def garble() -> Callable[[st.DataObject, bytes], bytes]:
    """A damaged copy of a file's bytes (see the module docstring)."""
    return _garble


# --- structurally valid TOML with odd values ----------------------------------------------------

#: Values that break readers: non-finite, huge, negative, zero, empty, the wrong type.
BREAKERS: tuple[Any, ...] = (
    float("nan"),
    float("inf"),
    -float("inf"),
    10**400,
    -(10**400),
    2**63,
    -(2**63) - 1,
    1e308,
    -1e308,
    5e-324,
    -1,
    -1.0,
    0,
    -0.0,
    True,
    "",
    "\x00",
    "x",
    "\u00e9\U0001f916",
    "../../etc/passwd",
    [],
    {},
    [1.0],
    [[]],
    datetime.datetime(1979, 5, 27, 7, 32),
)
_SCALARS = st.one_of(
    st.booleans(),
    st.integers(),
    st.floats(),
    st.text(max_size=20),
    st.datetimes(min_value=datetime.datetime(1, 1, 1, 0, 0, 1)),
    st.dates(),
    st.times(),
)
ODD_VALUES: st.SearchStrategy[Any] = st.one_of(
    st.sampled_from(BREAKERS),
    st.recursive(
        _SCALARS,
        lambda inner: st.one_of(
            st.lists(inner, max_size=4),
            st.dictionaries(st.text(max_size=8), inner, max_size=3),
        ),
        max_leaves=8,
    ),
)


def _children(node: Any) -> list[Any]:
    if isinstance(node, dict):
        return list(node)
    if isinstance(node, list):
        return list(range(len(node)))
    return []


def _depth(node: Any) -> int:
    return 1 + max((_depth(node[k]) for k in _children(node)), default=0)


def _place(data: st.DataObject, document: dict[str, Any]) -> tuple[Any, ...]:
    """A place in the document: first a depth, uniformly, then a child at each level down to it,
    so that a top-level key is as likely as a number deep inside a list of lists."""
    depth = data.draw(st.integers(1, max(1, _depth(document) - 1)), label="depth")
    path: tuple[Any, ...] = ()
    node: Any = document
    for _ in range(depth):
        children = _children(node)
        if not children:
            break
        key = children[data.draw(st.integers(0, len(children) - 1), label="child")]
        path, node = (*path, key), node[key]
    return path


def _edit(data: st.DataObject, document: dict[str, Any]) -> dict[str, Any]:
    """A copy of a parsed TOML document with one to four values replaced, removed or added."""
    document = copy.deepcopy(document)
    for _ in range(data.draw(st.integers(1, 4), label="edits")):
        how = data.draw(st.sampled_from(["replace", "remove", "add"]), label="edit")
        place = _place(data, document)
        if not place:
            how = "add"
        if how == "add":
            while place and not isinstance(_at(document, place), dict):
                place = place[:-1]
            key = data.draw(st.text(min_size=1, max_size=12), label="key")
            # a copy: the drawn value may be one of BREAKERS, which later edits must not change
            _at(document, place)[key] = copy.deepcopy(data.draw(ODD_VALUES, label="added"))
            continue
        parent = _at(document, place[:-1])
        if how == "remove":
            del parent[place[-1]]
        else:
            value = parent[place[-1]]
            odd = data.draw(st.one_of(_like(value), ODD_VALUES), label="value")
            parent[place[-1]] = copy.deepcopy(odd)
    return document


NUMBER_BREAKERS = (float("nan"), float("inf"), -float("inf"), 10**400, -(10**400), 2**63)
NUMBER_BREAKERS += (-(2**63) - 1, 1e308, -1e308, 5e-324, 1e-300, -1, -1.0, 0, -0.0, 1e6)
STRING_BREAKERS = ("", " ", "\x00", "x", "\u00e9\U0001f916", "../../etc/passwd", "a\nb")


def _like(value: Any) -> st.SearchStrategy[Any]:
    """Values of the same kind as value that break readers: a huge number for a number, an
    empty string for a string, a list one too short, too long or of NaN for a list."""
    if isinstance(value, bool):
        return st.sampled_from([0, 1, "true"])
    if isinstance(value, int | float):
        return st.sampled_from(NUMBER_BREAKERS)
    if isinstance(value, str):
        return st.sampled_from(STRING_BREAKERS)
    if isinstance(value, list):
        variants: list[Any] = [[], value[:-1], value + value[-1:], [float("nan")] * len(value)]
        variants += [[10**400] * len(value), [-1] * len(value), [value]]
        return st.sampled_from(variants)
    return ODD_VALUES


def _at(document: Any, path: tuple[Any, ...]) -> Any:
    for key in path:
        document = document[key]
    return document


@pytest.fixture(scope="session")
def edit_toml() -> Callable[[st.DataObject, dict[str, Any]], dict[str, Any]]:
    """A parsed TOML document with odd values: wrong types, NaN, huge numbers, unicode, gaps."""
    return _edit


def _toml_string(text: str) -> str:
    out = []
    for ch in text:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if value != value:
            return "nan"
        if value in (float("inf"), -float("inf")):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return _toml_string(value)
    if isinstance(value, datetime.date | datetime.time):
        return value.isoformat()
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return (
            "{" + ", ".join(f"{_toml_string(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
        )
    raise TypeError(f"no TOML for {value!r}")


def _to_toml(document: dict[str, Any]) -> str:
    """A TOML document of the mapping: one `key = value` line per key, inline tables below."""
    return "".join(f"{_toml_string(k)} = {_toml_value(v)}\n" for k, v in document.items())


@pytest.fixture(scope="session")
def to_toml() -> Callable[[dict[str, Any]], str]:
    """TOML text of a mapping (tomllib reads, but does not write)."""
    return _to_toml
