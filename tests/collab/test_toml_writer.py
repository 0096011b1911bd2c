"""The TOML writer: what it writes, tomllib reads back equal; what TOML cannot hold is refused."""

from __future__ import annotations

import datetime as dt
import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collab.config import scenario_names
from collab.toml_writer import dumps_toml

keys = st.text(min_size=0, max_size=8)
scalars = (
    st.text(max_size=12)
    | st.integers(min_value=-(2**63), max_value=2**63 - 1)
    | st.floats(allow_nan=False)
    | st.booleans()
)
arrays = st.lists(scalars | st.lists(scalars, max_size=3), max_size=4)
tables = st.recursive(
    st.dictionaries(keys, scalars | arrays, max_size=4),
    lambda inner: st.dictionaries(
        keys, inner | st.lists(inner, min_size=1, max_size=3), max_size=4
    ),
    max_leaves=20,
)


@settings(max_examples=100, deadline=None)
@given(tables)
def test_any_table_of_toml_values_reads_back_equal(table: dict[str, Any]) -> None:
    assert tomllib.loads(dumps_toml(table)) == table


@pytest.mark.parametrize("name", scenario_names())
def test_every_shipped_scenario_reads_back_equal(name: str) -> None:
    config = tomllib.loads(resources.files("collab.scenarios").joinpath(f"{name}.toml").read_text())
    assert tomllib.loads(dumps_toml(config)) == config


def test_arrays_of_tables_are_written_as_such() -> None:
    text = dumps_toml({"human": {"enabled": True, "motions": [{"kind": "walk"}, {"kind": "turn"}]}})
    assert text == (
        '[human]\nenabled = true\n\n[[human.motions]]\nkind = "walk"\n\n[[human.motions]]\n'
        'kind = "turn"\n'
    )


def test_floats_keep_every_bit_and_the_special_values_read_back() -> None:
    values = [0.1 + 0.2, -0.0, 1e-300, 5e-324, 1.7976931348623157e308, math.inf, -math.inf]
    back = tomllib.loads(dumps_toml({"v": values, "n": math.nan}))
    assert [x.hex() for x in back["v"]] == [x.hex() for x in values] and math.isnan(back["n"])


def test_numpy_tuples_paths_dates_become_toml_and_none_is_left_out() -> None:
    table = {
        "T": np.eye(2),
        "q": (np.float64(0.5), np.int64(3), np.bool_(True)),
        "path": Path("a/b.toml"),
        "when": dt.datetime(2024, 5, 1, 12, 0, tzinfo=dt.UTC),
        "day": dt.date(2024, 5, 1),
        "posture_deg": None,
        "weird key": {"é": 'line\nbreak\t"quoted" \\ \x01'},
    }
    assert tomllib.loads(dumps_toml(table)) == {
        "T": [[1.0, 0.0], [0.0, 1.0]],
        "q": [0.5, 3, True],
        "path": "a/b.toml",
        "when": dt.datetime(2024, 5, 1, 12, 0, tzinfo=dt.UTC),
        "day": dt.date(2024, 5, 1),
        "weird key": {"é": 'line\nbreak\t"quoted" \\ \x01'},
    }


def test_what_toml_cannot_hold_is_refused_with_its_key() -> None:
    with pytest.raises(ValueError, match=r"a.b: TOML has no null, so a list cannot hold None"):
        dumps_toml({"a": {"b": [1, None]}})
    with pytest.raises(ValueError, match=r"a: a complex has no TOML form"):
        dumps_toml({"a": 1j})
