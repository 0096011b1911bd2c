"""Contact calibration files (collab.contact_calibration): damaged ones fail with a clear error."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collab.contact_calibration import default_calibration_path, load_contact_calibration
from perception.contact_calibration import ContactCalibration
from perception.errors import CollabError

SHIPPED = default_calibration_path().read_bytes()


def valid(calibration: ContactCalibration) -> None:
    """Finite figures, one per joint everywhere, and the file it writes reads back the same."""
    friction = calibration.friction
    for values in (
        calibration.thresholds_nm,
        calibration.free_motion_max_nm,
        friction.viscous_nm_s_rad,
        friction.coulomb_nm,
    ):
        assert len(values) == len(calibration.thresholds_nm)
        assert all(math.isfinite(v) and v >= 0 for v in values)
    assert math.isfinite(calibration.gain_1_s) and calibration.gain_1_s > 0
    again = ContactCalibration.from_toml(calibration.to_toml(), where="written")
    assert again.robot == calibration.robot and again.source == calibration.source


@pytest.fixture(scope="module")
def path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("calibration") / "contact.toml"


@settings(max_examples=40, deadline=None)
@given(raw=st.one_of(st.binary(max_size=300), st.text(max_size=300).map(str.encode)))
def test_arbitrary_bytes_are_refused(
    raw: bytes, path: Path, reads_or_refuses: Callable[..., Any]
) -> None:
    path.write_bytes(raw)
    reads_or_refuses(lambda: load_contact_calibration(path), path, valid)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_a_damaged_shipped_calibration_is_refused_or_read(
    data: st.DataObject,
    path: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    path.write_bytes(garble(data, SHIPPED))
    reads_or_refuses(lambda: load_contact_calibration(path), path, valid)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_odd_values_in_the_shipped_calibration_are_refused_or_read(
    data: st.DataObject,
    path: Path,
    reads_or_refuses: Callable[..., Any],
    edit_toml: Callable[[st.DataObject, dict[str, Any]], dict[str, Any]],
    to_toml: Callable[[dict[str, Any]], str],
) -> None:
    path.write_text(to_toml(edit_toml(data, tomllib.loads(SHIPPED.decode()))), encoding="utf-8")
    reads_or_refuses(lambda: load_contact_calibration(path), path, valid)


def replaced(old: bytes, new: bytes) -> bytes:
    assert old in SHIPPED
    return SHIPPED.replace(old, new, 1)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (b"\xfe\xff", "not a UTF-8 text file"),
        (b"a = " + b"{b = " * 2000 + b"1" + b"}" * 2000, "nested too deep"),
        (replaced(b"gain_1_s = ", b"gain_1_s = 1" + b"0" * 400 + b" #"), "gain_1_s must be finite"),
        (replaced(b"format = 1", b"format = true"), "format = True is not supported"),
        (replaced(b"source = ", b"source = 3 #"), "source has the wrong type"),
        (
            replaced(b"free_motion_max_nm = [", b"free_motion_max_nm = [-1.0, "),
            "free_motion_max_nm: expected numbers >= 0",
        ),
    ],
)
def test_what_the_fuzzing_found_is_a_clear_error(path: Path, text: bytes, message: str) -> None:
    path.write_bytes(text)
    with pytest.raises(CollabError, match=message) as info:
        load_contact_calibration(path)
    assert str(path) in str(info.value)


def test_a_source_with_control_characters_is_written_back_as_valid_toml(path: Path) -> None:
    path.write_bytes(
        SHIPPED.replace(b'source = "', b'source = "two\\nlines, a tab\\t, a NUL\\u0000 ', 1)
    )
    calibration = load_contact_calibration(path)
    assert "\n" in calibration.source and "\0" in calibration.source
    again = ContactCalibration.from_toml(calibration.to_toml(), where="written")
    assert again.source == calibration.source
