"""Gesture template files (perception.gesture_templates): damaged ones fail with a clear error."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collab.sim.gesture_generator import generate
from perception.errors import CollabError
from perception.gesture_templates import (
    TEMPLATE_FEATURES,
    GestureTemplate,
    enrol,
    read_templates,
    templates_to_json,
    write_templates,
)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("templates")


@pytest.fixture(scope="module")
def shipped(folder: Path) -> bytes:
    """A real template file: a gesture enrolled from three generated performances."""
    rng = np.random.default_rng(5)
    tracks = [generate("circle", rng=rng, speed=rng.uniform(0.8, 1.2)).track for _ in range(3)]
    path = folder / "enrolled.json"
    write_templates(path, [enrol("circle", tracks)])
    return path.read_bytes()


def valid(templates: tuple[GestureTemplate, ...]) -> None:
    names = [t.name for t in templates]
    assert len(set(names)) == len(names)
    for template in templates:
        assert 0 < template.threshold < np.inf and 0 < template.rate_hz < np.inf
        for example in template.examples:
            assert example.shape[1] == len(TEMPLATE_FEATURES) and len(example) >= 2
            assert np.all(np.isfinite(example))


@settings(max_examples=40, deadline=None)
@given(raw=st.one_of(st.binary(max_size=300), st.text(max_size=300).map(str.encode)))
def test_arbitrary_bytes_are_refused(
    raw: bytes, folder: Path, reads_or_refuses: Callable[..., Any]
) -> None:
    path = folder / "any.json"
    path.write_bytes(raw)
    reads_or_refuses(lambda: read_templates(path), path, valid)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_a_damaged_template_file_is_refused_or_read(
    data: st.DataObject,
    shipped: bytes,
    folder: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    path = folder / "damaged.json"
    path.write_bytes(garble(data, shipped))
    reads_or_refuses(lambda: read_templates(path), path, valid)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_odd_values_in_a_template_file_are_refused_or_read(
    data: st.DataObject,
    shipped: bytes,
    folder: Path,
    reads_or_refuses: Callable[..., Any],
    edit_toml: Callable[[st.DataObject, dict[str, Any]], dict[str, Any]],
) -> None:
    """Wrong types, missing and unknown keys, NaN, inf, huge and negative numbers, unicode."""
    path = folder / "odd.json"
    path.write_text(json.dumps(edit_toml(data, json.loads(shipped)), default=str))
    reads_or_refuses(lambda: read_templates(path), path, valid)


def header(gestures: str) -> bytes:
    document = templates_to_json([])
    return json.dumps(document).replace('"gestures": []', f'"gestures": {gestures}').encode()


GESTURE = '[{"name": "g", "threshold": %s, "examples": [[[0, 0, 0, 0, 0, 0, 0, 0], %s]]}]'


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (b"[" * 100_000 + b"]" * 100_000, "nested too deep"),
        (b'{"version": ' + b"1" * 5000 + b"}", "Exceeds the limit"),
        (header("5"), '"gestures" must be a list'),
        (header("[5]"), "gesture 1: expected an object"),
        (header(GESTURE % ("NaN", "[0, 0, 0, 0, 0, 0, 0, 0]")), "NaN is not a number JSON"),
        (header(GESTURE % ("1e400", "[0, 0, 0, 0, 0, 0, 0, 0]")), "threshold: expected a finite"),
        (header(GESTURE % ("1", "[0, 0, 0, 0, 0, 0, 0, 1e999]")), "example 1: expected a finite"),
        (header(GESTURE % ("1", "[0, 0, 0, 0, 0, 0, 0, true]")), "example 1: expected a number"),
        (header(GESTURE % ("1", "[0, 0]")), "example 1: expected a list of frames of 8"),
    ],
)
def test_what_the_fuzzing_found_is_a_clear_error(folder: Path, text: bytes, message: str) -> None:
    path = folder / "bad.json"
    path.write_bytes(text)
    with pytest.raises(CollabError, match=message) as info:
        read_templates(path)
    assert str(path) in str(info.value)
