"""Robot body descriptions and their URDFs (perception.robot): damaged ones fail clearly."""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from perception.errors import CollabError
from perception.models import LWR4
from perception.robot import RobotModel

BODY = LWR4.read_bytes()
URDF = (LWR4.parent / "lwr4.urdf").read_bytes()


def valid(robot: RobotModel) -> None:
    """Finite limits the right way round, a positive definite mass matrix, finite geometry."""
    for limits in (robot.dq_max, robot.tau_max, robot.ddq_max, robot.dddq_max):
        assert np.all(np.isfinite(limits)) and np.all(limits > 0)
    assert np.all(np.isfinite(robot.q_min)) and np.all(robot.q_min < robot.q_max)
    q = 0.5 * (robot.q_min + robot.q_max)
    np.linalg.cholesky(robot.mass_matrix(q))
    assert np.all(np.isfinite(robot.gravity(q)))
    assert np.all(np.isfinite(robot.tool_pose(q)))
    assert robot.control_points and np.all(np.isfinite(robot.control_point_positions(q)))
    capsules = robot.capsules_world(q)
    assert np.all(np.isfinite(capsules.a)) and np.all(np.isfinite(capsules.b))
    radii = np.concatenate([robot.control_point_radius, robot.capsule_radius])
    assert np.all(np.isfinite(radii)) and np.all(radii > 0)


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("robot")


def write(folder: Path, *, body: bytes = BODY, urdf: bytes = URDF) -> Path:
    (folder / "lwr4.urdf").write_bytes(urdf)
    (folder / "arm.toml").write_bytes(body)
    return folder / "arm.toml"


@settings(max_examples=40, deadline=None)
@given(raw=st.one_of(st.binary(max_size=300), st.text(max_size=300).map(str.encode)))
def test_arbitrary_bytes_as_the_body_or_the_urdf_are_refused(
    raw: bytes, folder: Path, reads_or_refuses: Callable[..., Any]
) -> None:
    body = write(folder, body=raw)
    reads_or_refuses(lambda: RobotModel.load(body), body, valid)
    body = write(folder, urdf=raw)
    reads_or_refuses(lambda: RobotModel.load(body), folder / "lwr4.urdf", valid)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_a_damaged_shipped_body_is_refused_or_read(
    data: st.DataObject,
    folder: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    body = write(folder, body=garble(data, BODY))
    reads_or_refuses(lambda: RobotModel.load(body), body, valid)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_a_damaged_shipped_urdf_is_refused_or_read(
    data: st.DataObject,
    folder: Path,
    reads_or_refuses: Callable[..., Any],
    garble: Callable[[st.DataObject, bytes], bytes],
) -> None:
    body = write(folder, urdf=garble(data, URDF))
    reads_or_refuses(lambda: RobotModel.load(body), folder / "lwr4.urdf", valid)


@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_odd_values_in_the_shipped_body_are_refused_or_read(
    data: st.DataObject,
    folder: Path,
    reads_or_refuses: Callable[..., Any],
    edit_toml: Callable[[st.DataObject, dict[str, Any]], dict[str, Any]],
    to_toml: Callable[[dict[str, Any]], str],
) -> None:
    document = edit_toml(data, tomllib.loads(BODY.decode()))
    body = write(folder, body=to_toml(document).encode())
    reads_or_refuses(lambda: RobotModel.load(body), body, valid)


def edited_urdf(old: str, new: str) -> bytes:
    text = URDF.decode()
    assert old in text
    return text.replace(old, new, 1).encode()


@pytest.mark.parametrize(
    ("body", "urdf", "message"),
    [
        (b"\xff", URDF, r"arm.toml: not a UTF-8 text file"),
        (b'urdf = "lwr4.urdf"\nlimits = 3', URDF, r"\[limits\] must be a table"),
        (
            b'control_points = "x"\n' + BODY.split(b"# Control points")[0],
            URDF,
            r"control_points must be an array of tables \[\[control_points\]\]",
        ),
        (
            BODY.replace(b"radius_m = 0.08", b"radius_m = inf", 1),
            URDF,
            "upper_arm_1 radius_m: expected a finite number",
        ),
        (
            BODY.replace(b"offset_m = [0.0, 0.0, 0.13]", b"offset_m = [nan, 0.0, 0.13]", 1),
            URDF,
            "upper_arm_1 offset_m: expected a finite number",
        ),
        (
            BODY.replace(b'name = "upper_arm_2"', b'name = "upper_arm_1"', 1),
            URDF,
            "the name 'upper_arm_1' appears twice",
        ),
        (
            BODY.replace(b"radius_m = 0.08", b"radius = 0.08", 1),
            URDF,
            r"unknown keys \['radius'\]",
        ),
        (BODY, b"\xff<robot/>", r"lwr4.urdf: not a UTF-8 text file"),
        (
            BODY,
            edited_urdf('lower="-2.967060"', 'lower="3.5"'),
            "joint joint_1: <limit lower upper> must be finite with lower < upper",
        ),
        (
            BODY,
            edited_urdf('velocity="1.919862"', 'velocity="0"'),
            r"joint joint_1: <limit velocity> must be a finite number > 0",
        ),
        (
            BODY,
            edited_urdf('type="revolute"', 'type="continuous"'),
            "every movable joint must be revolute or prismatic",
        ),
        (
            BODY,
            edited_urdf('<mass value="2.7"/>', '<mass value="-inf"/>'),
            "expected 1 finite number",
        ),
        (BODY, edited_urdf('<mass value="2.7"/>', '<mass value="-2.7"/>'), "with mass >= 0"),
        (BODY, URDF[:3000], "lwr4.urdf: not valid XML"),
    ],
)
def test_what_the_fuzzing_found_is_a_clear_error(
    tmp_path: Path, body: bytes, urdf: bytes, message: str
) -> None:
    path = write(tmp_path, body=body, urdf=urdf)
    with pytest.raises(CollabError, match=message):
        RobotModel.load(path)
