"""The skeleton track a scenario names (collab.sim.person): a damaged one fails clearly."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from collab.sim.person import Person, build_person
from collab.sim.settings import HumanConfig
from perception.errors import CollabError
from perception.skeleton import N_JOINTS

ROOT = Path(__file__).resolve().parents[2]
TRACKS = {
    path.stem: "".join(path.read_text().splitlines(keepends=True)[:60]).encode()
    for path in sorted((ROOT / "recordings" / "tracks").glob("*.csv"))
}


def valid(person: Person | None) -> None:
    """A person whose joints and body are finite wherever the track has them."""
    assert person is not None and 0.5 <= person.height_m <= 3.0
    for t in np.linspace(0.0, 3.0, 7):
        joints = person.joints(float(t))
        if joints is not None:
            assert joints.shape == (N_JOINTS, 3) and np.all(np.isfinite(joints))
            assert np.all(np.isfinite(person.capsules(joints)))


def person_from(path: Path) -> Person | None:
    return build_person(HumanConfig(enabled=True, track=str(path)), floor_z=-0.75)


@pytest.fixture(scope="module")
def track(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("track") / "track.csv"


@settings(max_examples=120, deadline=None)
@given(name=st.sampled_from(sorted(TRACKS)), data=st.data())
def test_a_damaged_shipped_track_is_refused_or_played(
    name: str,
    data: st.DataObject,
    track: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    track.write_bytes(garble(data, TRACKS[name]))
    reads_or_refuses(lambda: person_from(track), track, valid)


def scaled(factor: float) -> str:
    """The first frames of a shipped track with every joint coordinate times factor."""
    rows = [line.split() for line in TRACKS["waving"].decode().splitlines()[:5]]
    data = np.array(rows, dtype=float)
    xyz = np.ones(data.shape[1], dtype=bool)
    xyz[0], xyz[4::4] = False, False  # the timestamp and every joint's w
    data[:, xyz] *= factor
    return "".join(" ".join(f"{v:.6g}" for v in row) + "\n" for row in data)


@pytest.mark.parametrize(
    ("factor", "message"),
    [
        (0.0, r"body height of 0 m \(valid: 0.5-3 m"),
        (0.01, r"body height of 0.01\d+ m \(valid: 0.5-3 m"),
        (50.0, r"body height of 8\d.\d m \(valid: 0.5-3 m"),
    ],
)
def test_a_track_that_is_not_a_person_is_refused(
    tmp_path: Path, factor: float, message: str
) -> None:
    path = tmp_path / "odd.csv"
    path.write_text(scaled(factor))
    with pytest.raises(CollabError, match=message) as info:
        person_from(path)
    assert str(path) in str(info.value)


def test_a_track_with_nobody_in_it_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "empty.csv"
    path.write_text("".join(f"{i * 33333}" + " 0" * 80 + "\n" for i in range(5)))
    with pytest.raises(CollabError, match=r"empty\.csv: the skeleton track has no frame with"):
        person_from(path)
