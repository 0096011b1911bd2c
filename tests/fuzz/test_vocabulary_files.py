"""Vocabulary files (speech.vocabulary): a damaged one fails with a clear error naming it."""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from speech.vocabulary import Vocabulary, load_vocabulary, normalize_phrase

SHIPPED_PATH = Path(__file__).resolve().parents[2] / "speech" / "commands.toml"
SHIPPED = SHIPPED_PATH.read_bytes()


def valid(vocabulary: Vocabulary) -> None:
    """Every phrase is heard as its intent, and every word of it is in the vocabulary."""
    assert vocabulary.phrases
    for phrase, intent in vocabulary.phrases.items():
        assert vocabulary.intent_of(phrase) == intent
        assert set(normalize_phrase(phrase).split()) <= set(vocabulary.words)


@pytest.fixture(scope="module")
def path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("vocabulary") / "commands.toml"


def test_the_shipped_vocabulary_is_valid() -> None:
    valid(load_vocabulary(SHIPPED_PATH))


@settings(max_examples=40, deadline=None)
@given(raw=st.one_of(st.binary(max_size=300), st.text(max_size=300).map(str.encode)))
def test_arbitrary_bytes_are_refused_or_read(
    raw: bytes, path: Path, reads_or_refuses: Callable[..., Any]
) -> None:
    path.write_bytes(raw)
    reads_or_refuses(lambda: load_vocabulary(path), path, valid)


@settings(max_examples=120, deadline=None)
@given(data=st.data())
def test_a_damaged_shipped_vocabulary_is_refused_or_read(
    data: st.DataObject,
    path: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    path.write_bytes(garble(data, SHIPPED))
    reads_or_refuses(lambda: load_vocabulary(path), path, valid)


@settings(max_examples=120, deadline=None)
@given(data=st.data())
def test_odd_values_in_the_shipped_vocabulary_are_refused_or_read(
    data: st.DataObject,
    path: Path,
    reads_or_refuses: Callable[..., Any],
    edit_toml: Callable[[st.DataObject, dict[str, Any]], dict[str, Any]],
    to_toml: Callable[[dict[str, Any]], str],
) -> None:
    path.write_text(to_toml(edit_toml(data, tomllib.loads(SHIPPED.decode()))), encoding="utf-8")
    reads_or_refuses(lambda: load_vocabulary(path), path, valid)
