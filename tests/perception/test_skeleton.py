"""Skeleton files: the Kinect CSV and tagstream as published, the project's own CSV, bad files."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest

from perception.errors import CollabError
from perception.skeleton import (
    BONES,
    JOINT_NAMES,
    N_JOINTS,
    Joint,
    SkeletonTrack,
    T_camera_kinect,
    T_zup_kinect,
    format_skeleton_rows,
    read_skeleton_csv,
    read_tagstream,
)

MSRC = Path(__file__).resolve().parents[3] / "shared" / "data" / "msrc12-dev"


def kinect_rows(n: int, *, untracked: int = 0, crlf: bool = False) -> str:
    rng = np.random.default_rng(0)
    lines = []
    for i in range(n):
        stamp = 1_000_000 + i * 33_333
        if i < untracked:
            values = [0.0] * (4 * N_JOINTS)
        else:
            xyz = rng.normal(size=(N_JOINTS, 3)) * 0.3 + [0.0, 0.0, 2.5]
            values = np.concatenate([xyz, np.ones((N_JOINTS, 1))], axis=1).ravel().tolist()
        lines.append(" ".join([str(stamp), *(f"{v:.6f}" for v in values)]))
    end = "\r\n" if crlf else "\n"
    return end.join(lines) + end


def test_the_joint_order_is_the_kinect_sdk_order() -> None:
    assert JOINT_NAMES[:4] == ("hip_center", "spine", "shoulder_center", "head")
    assert JOINT_NAMES[7] == "hand_left" and JOINT_NAMES[11] == "hand_right"
    assert JOINT_NAMES[-1] == "foot_right" and N_JOINTS == 20
    assert len(BONES) == N_JOINTS - 1  # a tree over all joints
    assert {j for bone in BONES for j in bone} == set(Joint)


@pytest.mark.parametrize("crlf", [False, True])
@pytest.mark.parametrize("gz", [False, True])
def test_a_kinect_csv_reads_with_untracked_rows(tmp_path: Path, crlf: bool, gz: bool) -> None:
    text = kinect_rows(10, untracked=3, crlf=crlf)
    path = tmp_path / ("s.csv.gz" if gz else "s.csv")
    path.write_bytes(gzip.compress(text.encode()) if gz else text.encode())
    track = read_skeleton_csv(path)
    assert len(track) == 10
    assert track.tracked.tolist() == [False] * 3 + [True] * 7
    assert track.t[1] - track.t[0] == pytest.approx(0.033333)
    np.testing.assert_allclose(track.confidence[3:], 1.0)
    np.testing.assert_allclose(track.confidence[:3], 0.0)
    assert track.positions.shape == (10, 20, 3)


def test_the_project_csv_round_trips(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    n = 5
    track = SkeletonTrack(
        t=np.arange(n) / 30.0,
        positions=rng.normal(size=(n, 20, 3)),
        confidence=rng.uniform(size=(n, 20)).round(3),
        tracked=np.array([True, True, False, True, True]),
        frame="kinect",
    )
    path = tmp_path / "skeleton.csv"
    path.write_text(format_skeleton_rows(track.t, track.positions, track.confidence, track.tracked))
    back = read_skeleton_csv(path)
    assert back.tracked.tolist() == track.tracked.tolist()
    np.testing.assert_allclose(back.t, track.t, atol=1e-6)
    np.testing.assert_allclose(
        back.positions[track.tracked], track.positions[track.tracked], atol=1e-6
    )
    np.testing.assert_allclose(back.confidence[track.tracked], track.confidence[track.tracked])


def test_the_kinect_frame_maps_to_the_optical_frame() -> None:
    up_in_kinect = np.array([0.0, 1.0, 0.0, 1.0])
    np.testing.assert_allclose(T_camera_kinect @ up_in_kinect, [0.0, -1.0, 0.0, 1.0])  # y down
    assert np.linalg.det(T_camera_kinect[:3, :3]) == pytest.approx(1.0)


def test_the_kinect_frame_maps_to_a_z_up_frame() -> None:
    """Kinect up (y) becomes z, away from the sensor (z) becomes x: a proper rotation."""
    np.testing.assert_allclose(T_zup_kinect @ [0.0, 1.0, 0.0, 1.0], [0.0, 0.0, 1.0, 1.0])
    np.testing.assert_allclose(T_zup_kinect @ [0.0, 0.0, 2.0, 1.0], [2.0, 0.0, 0.0, 1.0])
    assert np.linalg.det(T_zup_kinect[:3, :3]) == pytest.approx(1.0)
    assert not T_zup_kinect.flags.writeable


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "no skeleton frames"),
        ("1 2 3\n", "line 1 has 3 columns"),
        (kinect_rows(2) + "5 6\n", "line 3 has 2 columns"),
        (kinect_rows(2).replace("1.000000", "one", 1), "not a number"),
        (kinect_rows(2).replace("1.000000", "nan", 1), "not finite"),
    ],
)
def test_bad_csv_files_say_what_is_wrong(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(CollabError, match=message) as info:
        read_skeleton_csv(path)
    assert "bad.csv" in str(info.value)


def test_backwards_timestamps_are_refused(tmp_path: Path) -> None:
    lines = kinect_rows(3).splitlines()
    path = tmp_path / "back.csv"
    path.write_text("\n".join([lines[1], lines[0], lines[2]]) + "\n")
    with pytest.raises(CollabError, match="line 2: timestamps go backwards"):
        read_skeleton_csv(path)


def test_a_damaged_gzip_is_a_clear_error(tmp_path: Path) -> None:
    path = tmp_path / "s.csv.gz"
    path.write_bytes(gzip.compress(kinect_rows(5).encode())[:40])
    with pytest.raises(CollabError, match="damaged gzip"):
        read_skeleton_csv(path)


def test_a_tagstream_reads_with_its_spacing_and_clock(tmp_path: Path) -> None:
    path = tmp_path / "s.tagstream"
    path.write_text(
        "XQPCTick;Tag\r\n32328528185;G1  lift outstretched arms\r\n49875000;G9 had  enough\r\n"
    )
    tags = read_tagstream(path)
    assert [(t.gesture, t.name) for t in tags] == [
        ("G9", "had enough"),
        ("G1", "lift outstretched arms"),
    ]
    assert tags[0].t == pytest.approx(1.0)
    assert tags[1].t == pytest.approx(32328528185 / 49.875 * 1e-6)


def test_a_tagstream_without_its_header_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "s.tagstream"
    path.write_text("123;G1 start\n")
    with pytest.raises(CollabError, match="header 'XQPCTick;Tag'"):
        read_tagstream(path)


@pytest.mark.skipif(
    not MSRC.is_dir(), reason="the MSRC-12 development data is not beside the project"
)
def test_real_msrc12_files_read_and_their_labels_fall_inside_them() -> None:
    csv = MSRC / "P1_1_1_p06.csv.gz"
    track = read_skeleton_csv(csv)
    tags = read_tagstream(MSRC / "P1_1_1_p06.tagstream.gz")
    assert len(track) > 500 and not track.tracked[0] and track.tracked.mean() > 0.8
    assert np.median(np.diff(track.t)) == pytest.approx(1 / 30, abs=0.003)
    assert tags and all(tag.gesture == "G1" for tag in tags)
    assert all(track.t[0] < tag.t < track.t[-1] for tag in tags)
    # A standing person: the head above the hips (y up), about 2-4 m from the sensor.
    frame = track[int(np.argmax(track.tracked))]
    assert frame.joint(Joint.HEAD)[1] > frame.joint(Joint.HIP_CENTER)[1] + 0.3
    assert 1.5 < frame.joint(Joint.HIP_CENTER)[2] < 4.5
