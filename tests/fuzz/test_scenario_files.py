"""Scenario files (collab.config): garbled, truncated and odd ones fail with a clear CollabError."""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collab.config import SessionConfig, from_mapping, load_session_config, scenario_names
from collab.config import scenario_path as shipped_path
from perception.errors import CollabError

SHIPPED = {name: shipped_path(name).read_bytes() for name in scenario_names()}


def check_config(value: Any) -> None:
    """Every number finite, every integer 64-bit, no NUL in a string, all the way down."""
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            check_config(getattr(value, f.name))
    elif isinstance(value, tuple):
        for item in value:
            check_config(item)
    elif isinstance(value, float):
        assert math.isfinite(value)
    elif isinstance(value, int):
        assert -(2**63) <= value < 2**63
    elif isinstance(value, str):
        assert "\0" not in value


def valid(config: SessionConfig) -> None:
    assert isinstance(config, SessionConfig)
    check_config(config)
    dataclasses.replace(config)  # validates again


@pytest.fixture(scope="module")
def scenario(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("scenario") / "fuzzed.toml"


@settings(max_examples=60, deadline=None)
@given(raw=st.one_of(st.binary(max_size=400), st.text(max_size=400).map(str.encode)))
def test_arbitrary_bytes_are_refused_or_read(
    raw: bytes, scenario: Path, reads_or_refuses: Callable[..., Any]
) -> None:
    scenario.write_bytes(raw)
    reads_or_refuses(lambda: load_session_config(str(scenario)), scenario, valid)


@settings(max_examples=150, deadline=None)
@given(name=st.sampled_from(sorted(SHIPPED)), data=st.data())
def test_a_damaged_shipped_scenario_is_refused_or_read(
    name: str,
    data: st.DataObject,
    scenario: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    scenario.write_bytes(garble(data, SHIPPED[name]))
    reads_or_refuses(lambda: load_session_config(str(scenario)), scenario, valid)


@settings(max_examples=150, deadline=None)
@given(name=st.sampled_from(sorted(SHIPPED)), data=st.data())
def test_odd_values_in_a_shipped_scenario_are_refused_or_read(
    name: str,
    data: st.DataObject,
    scenario: Path,
    reads_or_refuses: Callable[..., Any],
    edit_toml: Callable[[st.DataObject, dict[str, Any]], dict[str, Any]],
    to_toml: Callable[[dict[str, Any]], str],
) -> None:
    """Wrong types, missing and unknown keys, NaN, inf, huge and negative numbers, unicode."""
    document = edit_toml(data, tomllib.loads(SHIPPED[name].decode()))
    scenario.write_text(to_toml(document), encoding="utf-8")
    reads_or_refuses(lambda: load_session_config(str(scenario)), scenario, valid)
    # from_mapping, the loader's second half, holds the same property on the mapping itself
    reads_or_refuses(
        lambda: from_mapping(SessionConfig, document, where=str(scenario)), scenario, valid
    )


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (b"\xff\xfe[robot]", r"not a UTF-8 text file \(byte 0"),
        (b"x = " + b"[" * 5000 + b"]" * 5000, "nested too deep"),
        (b"duration_s = " + b"9" * 400, r"duration_s: expected a finite number, got an integer"),
        (b"seed = " + b"9" * 5000, "not valid TOML"),
        (b"seed = 9223372036854775808", "seed: expected a 64-bit integer"),
        (b"seed = -1", "seed must be >= 0"),
        (b'[human]\ntrack = "a\\u0000b"', "human: track: a string may not hold a NUL"),
        (b"[task]\nposture_deg = [1.0, 2.0]", "task posture_deg needs 7 angles"),
        (b"[sim]\ncoulomb_friction_nm = []", "coulomb_friction_nm need 7 numbers"),
        (
            b"[sim]\ncoulomb_friction_nm = [-1, 0, 0, 0, 0, 0, 0]",
            "friction coefficients must be >= 0",
        ),
        (b'[[events]]\nt_s = 1.0\nevent = "explode"', "event 'explode': valid: sensor_fault"),
        (b"[camera]\nwidth = 100000\nheight = 100000", "camera image must be at most"),
        (b"[camera]\nposition_m = [1, 1, 1]\ntarget_m = [1, 1, 1]", "must differ from"),
        (b"[camera]\nposition_m = [0, 0, 3]\ntarget_m = [0, 0, 0]", "straight above or below"),
    ],
)
def test_what_the_fuzzing_found_is_a_clear_error(tmp_path: Path, text: bytes, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_bytes(text)
    with pytest.raises(CollabError, match=message) as info:
        load_session_config(str(path))
    assert str(path) in str(info.value)
