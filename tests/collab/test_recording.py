"""Recordings: every stream reads back exactly, a killed writer leaves a readable folder."""

from __future__ import annotations

import os
import runpy
import shutil
import signal
import subprocess
import sys
import tomllib
import wave
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from collab.recording import (
    Recording,
    RecordingWarning,
    RecordingWriter,
    TimelineEntry,
    compare_timelines,
    load_timeline,
)
from collab.recording_files import camera_to_kinect, depth_to_mm, kinect_to_camera, mm_to_depth
from perception.camera import Camera
from perception.errors import CollabError
from perception.skeleton import Skeleton, T_camera_kinect, read_skeleton_csv

ROOT = Path(__file__).resolve().parents[2]

CHILD = Path(__file__).with_name("recording_child.py")
#: The data of every tick, shared with the child process of the crash test.
DATA = runpy.run_path(str(CHILD))
CAMERA: Camera = DATA["CAMERA"]
skeleton_at = DATA["skeleton_at"]
audio_at = DATA["audio_at"]
depth_at = DATA["depth_at"]
write_tick = DATA["write_tick"]


def scenario() -> dict[str, Any]:
    text = resources.files("collab.scenarios").joinpath("demo.toml").read_text()
    return tomllib.loads(text)


def new_writer(directory: Path, **kwargs: Any) -> RecordingWriter:
    return RecordingWriter(
        directory,
        config=kwargs.pop("config", scenario()),
        robot="lwr4",
        camera=kwargs.pop("camera", CAMERA),
        calibration="perception/models/lwr4_contact.toml",
        **kwargs,
    )


def open_quietly(directory: Path) -> Recording:
    with pytest.warns(RecordingWarning):
        return Recording.open(directory)


# --- round trips --------------------------------------------------------------------------------


def test_every_stream_reads_back_exactly(tmp_path: Path) -> None:
    """Config, camera, skeletons (bit for bit), audio, depth (NaN too), events and timeline."""
    ticks = range(0, 1000)
    with new_writer(tmp_path / "rec") as writer:
        for tick in ticks:
            write_tick(writer, tick)
        writer.timeline(
            1.0, 1000, "fault", 'a "quoted", multi-line\nmessage: é', {"x": [0.1, None]}
        )
        writer.close({"ticks": 1000})
    rec = Recording.open(tmp_path / "rec")
    assert rec.complete and rec.warnings == ()
    assert rec.config == scenario()
    assert rec.info["robot"] == "lwr4" and rec.info["format"] == 1
    assert rec.info["streams"] == ["skeleton", "audio", "depth", "events", "timeline"]
    assert rec.summary is not None and rec.summary["session"] == {"ticks": 1000}

    camera = rec.camera()
    assert camera is not None and camera.intrinsics == CAMERA.intrinsics
    assert np.array_equal(camera.T_world_camera, CAMERA.T_world_camera)

    skeleton_ticks = [tick for tick in ticks if tick % 33 == 0]
    assert [tick for tick, _ in rec.skeletons] == skeleton_ticks
    for tick, got in rec.skeletons:
        want = skeleton_at(tick)
        assert got.frame == "camera" and got.tracked == want.tracked and got.t == want.t
        assert got.positions.tobytes() == np.asarray(want.positions, dtype=float).tobytes()
        assert got.confidence.tobytes() == want.confidence.tobytes()

    assert rec.audio is not None
    chunks = rec.audio.chunks()
    assert [t for t, _ in chunks] == [tick * 0.001 for tick in ticks if tick % 20 == 0]
    for (_, samples), tick in zip(chunks, range(0, 1000, 20), strict=True):
        assert np.array_equal(samples, audio_at(tick))
    assert rec.audio.samples.dtype == np.int16 and not rec.audio.samples.flags.writeable

    assert rec.depth_ticks == tuple(range(0, 1000, 100))
    assert rec.depth_times == tuple(tick * 0.001 for tick in range(0, 1000, 100))
    for tick in rec.depth_ticks:
        got_depth, want_depth = rec.depth(tick), depth_at(tick)
        assert got_depth.dtype == np.float32
        assert np.array_equal(got_depth, want_depth, equal_nan=True)
    frame = rec.depth_frame(100)
    assert frame.t == 0.1 and frame.camera.intrinsics == CAMERA.intrinsics

    assert [(e.t, e.kind, e.label, e.data) for e in rec.truth_events] == [
        (tick * 0.001, "scripted", "mark", {"n": tick}) for tick in range(0, 1000, 250)
    ]
    assert rec.timeline[-1] == TimelineEntry(
        t=1.0,
        tick=1000,
        kind="fault",
        text='a "quoted", multi-line\nmessage: é',
        data={"x": [0.1, None]},
    )
    assert [e.tick for e in rec.timeline] == [0, 250, 500, 750, 1000]


def test_positions_of_any_float_read_back_bit_for_bit(tmp_path: Path) -> None:
    """Not only 0.1 mm steps: arbitrary floats (and -0.0) survive the text and the frame change."""
    rng = np.random.default_rng(1)
    frames = [rng.normal(0.0, 2.0, size=(20, 3)) for _ in range(20)]
    frames[0][0] = (-0.0, 0.0, 1e-300)
    with new_writer(tmp_path / "rec") as writer:
        for tick, positions in enumerate(frames):
            conf = rng.random(20)
            writer.skeleton(
                tick,
                Skeleton(
                    t=tick / 30, positions=positions, confidence=conf, tracked=True, frame="camera"
                ),
            )
    rec = Recording.open(tmp_path / "rec")
    for (tick, got), want in zip(rec.skeletons, frames, strict=True):
        assert got.positions.tobytes() == want.tobytes()
        assert got.t == tick / 30


def test_kinect_space_is_a_signed_permutation_applied_exactly() -> None:
    """camera -> Kinect -> camera is the identity bit for bit, and agrees with T_camera_kinect."""
    rng = np.random.default_rng(2)
    camera = np.round(rng.normal(0, 2, size=(20, 3)) * 1e4) / 1e4
    kinect = camera_to_kinect(camera)
    assert np.array_equal(kinect @ T_camera_kinect[:3, :3].T, camera)
    assert kinect_to_camera(kinect).tobytes() == camera.tobytes()


def test_skeleton_csv_stays_readable_by_read_skeleton_csv(tmp_path: Path) -> None:
    """The project's 102-column layout: a recording's skeleton.csv doubles as a human track."""
    with new_writer(tmp_path / "rec") as writer:
        for tick in range(0, 400, 33):
            writer.skeleton(tick, skeleton_at(tick))
    track = read_skeleton_csv(tmp_path / "rec" / "skeleton.csv")
    for i, tick in enumerate(range(0, 400, 33)):
        want = skeleton_at(tick)
        assert track.tracked[i] == want.tracked
        assert np.array_equal(track.positions[i], camera_to_kinect(want.positions))
        assert np.array_equal(track.confidence[i], want.confidence)
        assert track.t[i] == pytest.approx(want.t, abs=1e-12)


def test_depth_millimetres_round_trip_over_the_whole_uint16_range() -> None:
    """np.float32(k / 1000) -> k mm -> np.float32(k / 1000) for every k; NaN <-> 0."""
    mm = np.arange(65536, dtype=np.uint16).reshape(256, 256)
    depth = mm_to_depth(mm)
    assert np.isnan(depth[0, 0]) and np.array_equal(depth_to_mm(depth), mm)
    k = np.arange(1, 65536)
    assert np.array_equal(depth.ravel()[1:], (k / 1000.0).astype(np.float32))


# --- crashes ------------------------------------------------------------------------------------


def test_a_killed_writer_leaves_everything_flushed_readable(tmp_path: Path) -> None:
    """SIGKILL after 2.9 s of session time: all up to the flush at 2 s is there, bit for bit."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    child = subprocess.Popen(
        [sys.executable, str(CHILD), str(tmp_path / "rec")],
        stdout=subprocess.PIPE,
        env=env,
        text=True,
    )
    try:
        assert child.stdout is not None and child.stdout.readline() == "written\n"
    finally:
        child.send_signal(signal.SIGKILL)
        child.wait()
        child.stdout.close()
    with pytest.warns(RecordingWarning) as caught:
        rec = Recording.open(tmp_path / "rec")
    assert not rec.complete and rec.warnings == tuple(str(w.message) for w in caught)
    flushed = 2000  # [tick] the second flush: all given before the first call at t >= 2 s

    got_ticks = [tick for tick, _ in rec.skeletons]
    assert got_ticks == list(range(0, got_ticks[-1] + 1, 33)) and got_ticks[-1] >= 1980
    for tick, skeleton in rec.skeletons:
        assert skeleton.positions.tobytes() == np.asarray(skeleton_at(tick).positions).tobytes()

    with wave.open(str(tmp_path / "rec" / "audio.wav")) as wav:  # valid as the header stands
        assert (wav.getframerate(), wav.getnchannels(), wav.getsampwidth()) == (16000, 1, 2)
        assert wav.getnframes() >= 320 * (flushed // 20 + 1)
    assert rec.audio is not None
    expected = np.concatenate([audio_at(tick) for tick in range(0, 2900, 20)])
    assert len(rec.audio.samples) >= 320 * (flushed // 20 + 1)
    assert np.array_equal(rec.audio.samples, expected[: len(rec.audio.samples)])
    assert rec.audio.chunk_start[-1] + 320 == len(rec.audio.samples)

    assert rec.depth_ticks[: flushed // 100] == tuple(range(0, flushed, 100))
    assert np.array_equal(rec.depth(1900), depth_at(1900), equal_nan=True)
    assert [e.tick for e in rec.timeline][:8] == list(range(0, flushed, 250))


def test_a_torn_last_line_is_dropped_with_a_warning(tmp_path: Path) -> None:
    """A row cut mid-number, or mid-quoted-field, is dropped; the rows before it are kept."""
    writer = new_writer(tmp_path / "rec")
    for tick in range(0, 100, 33):
        writer.skeleton(tick, skeleton_at(tick))
    writer.timeline(0.0, 0, "mode", "coexistence")
    writer.timeline(0.05, 50, "voice", "stop")
    writer.flush()  # and never closed: the process "died" here
    with open(tmp_path / "rec" / "skeleton.csv", "a") as f:
        f.write("99000 0.12 0.3")
    with open(tmp_path / "rec" / "timeline.csv", "a") as f:
        f.write('0.09,90,fault,"cut in the mid')
    with pytest.warns(RecordingWarning) as caught:
        rec = Recording.open(tmp_path / "rec")
    assert [str(w.message).split("/")[-1] for w in caught] == [
        "skeleton.csv: line 5 is cut short (a torn write); dropped it",
        "timeline.csv: line 4 is cut short (a torn write); dropped it",
    ]
    assert [tick for tick, _ in rec.skeletons] == [0, 33, 66, 99]
    assert [e.text for e in rec.timeline] == ["coexistence", "stop"]
    assert not rec.complete


def test_samples_past_the_header_are_read_with_a_warning(tmp_path: Path) -> None:
    """A writer killed between appending audio and rewriting the header: the data counts."""
    writer = new_writer(tmp_path / "rec")
    writer.audio(0.0, audio_at(0))
    writer.flush()
    with open(tmp_path / "rec" / "audio.wav", "ab") as f:
        f.write(audio_at(20).tobytes())
    with open(tmp_path / "rec" / "audio.csv", "a") as f:
        f.write("0.02,320,320\n")
    with pytest.warns(RecordingWarning, match=r"header counts 320 samples, the file holds 640"):
        rec = Recording.open(tmp_path / "rec")
    assert rec.audio is not None
    assert np.array_equal(rec.audio.samples, np.concatenate([audio_at(0), audio_at(20)]))


def test_a_wav_cut_short_reads_what_is_there(tmp_path: Path) -> None:
    writer = new_writer(tmp_path / "rec")
    writer.audio(0.5, audio_at(0))
    writer.audio(0.52, audio_at(20))
    writer.close()
    path = tmp_path / "rec" / "audio.wav"
    path.write_bytes(path.read_bytes()[: 44 + 2 * 400 + 1])  # 400 samples and half of one
    (tmp_path / "rec" / "summary.json").unlink()
    with pytest.warns(RecordingWarning) as caught:
        rec = Recording.open(tmp_path / "rec")
    assert [str(w.message).split("/")[-1] for w in caught] == [
        "audio.wav: the header promises 640 samples, the file holds 400; reading those "
        "(the file was cut short)",
        "audio.csv places 640 samples, audio.wav holds 400; kept what both hold "
        "(the recording was cut short)",
    ]
    assert rec.audio is not None and rec.audio.t0 == 0.5
    assert np.array_equal(rec.audio.samples, audio_at(0))  # the whole chunks only


# --- errors -------------------------------------------------------------------------------------


def test_a_folder_without_session_toml_says_what_a_recording_holds(tmp_path: Path) -> None:
    with pytest.raises(
        CollabError, match=r"no session.toml; a recording folder holds session.toml"
    ):
        Recording.open(tmp_path)
    with pytest.raises(CollabError, match=r"nope: no such folder"):
        Recording.open(tmp_path / "nope")


def test_a_wav_at_another_rate_is_refused(tmp_path: Path) -> None:
    new_writer(tmp_path / "rec").close()
    with wave.open(str(tmp_path / "rec" / "audio.wav"), "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(44100)
        wav.writeframes(np.zeros(100, dtype=np.int16).tobytes())
    with pytest.raises(CollabError, match=r"audio.wav: 44100 Hz; a recording's audio is 16000 Hz"):
        Recording.open(tmp_path / "rec")


@pytest.mark.parametrize(
    ("name", "line", "match"),
    [
        ("timeline.csv", "0.1,100,mode\n", r"timeline.csv: line 3 has 3 fields; the columns are"),
        ("timeline.csv", "0.1,x,mode,a,{}\n", r"timeline.csv: line 3: tick 'x' is not an integer"),
        ("timeline.csv", "0.1,1,mode,a,[1]\n", r"timeline.csv: line 3: data must be a JSON object"),
        ("events.csv", "zero,scripted,a,{}\n", r"events.csv: line 3: t 'zero' is not a number"),
        ("skeleton.csv", "1 2 3\n", r"skeleton.csv: line 2 has 3 columns; skeleton.csv has 102"),
    ],
)
def test_a_malformed_row_in_the_middle_names_file_and_line(
    tmp_path: Path, name: str, line: str, match: str
) -> None:
    writer = new_writer(tmp_path / "rec")
    writer.skeleton(0, skeleton_at(0))
    writer.truth_event(0.0, "scripted", "a")
    writer.timeline(0.0, 0, "mode", "coexistence")
    writer.flush()
    path = tmp_path / "rec" / name
    path.write_text(path.read_text() + line)
    writer.skeleton(33, skeleton_at(33))
    writer.truth_event(0.2, "scripted", "b")
    writer.timeline(0.2, 200, "mode", "stopped")
    writer.close()
    with pytest.raises(CollabError, match=match):
        Recording.open(tmp_path / "rec")


@pytest.mark.parametrize(
    ("row", "match"),
    [
        (
            "0,0.5",
            r"ticks.csv: line 2: t = 0.5 s, but row 1 of skeleton.csv has the timestamp 0 us",
        ),
        ("40,0.0", r"ticks.csv: line 3: tick 33 after 40; ticks must increase"),
    ],
)
def test_skeleton_ticks_must_match_their_rows(tmp_path: Path, row: str, match: str) -> None:
    with new_writer(tmp_path / "rec") as writer:
        writer.skeleton(0, skeleton_at(0))
        writer.skeleton(33, skeleton_at(33))
    path = tmp_path / "rec" / "skeleton_ticks.csv"
    lines = path.read_text().split("\n")
    path.write_text("\n".join([lines[0], row, *lines[2:]]))
    with pytest.raises(CollabError, match=match):
        Recording.open(tmp_path / "rec")


def test_a_closed_recording_missing_rows_is_an_error(tmp_path: Path) -> None:
    """summary.json counts the rows: a file cut after closing is damage, not a crash."""
    with new_writer(tmp_path / "rec") as writer:
        writer.timeline(0.0, 0, "mode", "coexistence")
        writer.timeline(0.1, 100, "mode", "stopped")
    path = tmp_path / "rec" / "timeline.csv"
    path.write_text("\n".join(path.read_text().split("\n")[:2]) + "\n")
    with pytest.raises(CollabError, match=r"timeline.csv: holds 1 timeline, summary.json counts 2"):
        Recording.open(tmp_path / "rec")


def test_a_non_empty_folder_is_refused_unless_overwriting_a_recording(tmp_path: Path) -> None:
    with new_writer(tmp_path / "rec") as writer:
        writer.depth(0, 0.0, depth_at(0))
    with pytest.raises(CollabError, match=r"rec is not empty \(depth, depth.csv, session.toml"):
        new_writer(tmp_path / "rec")
    with new_writer(tmp_path / "rec", overwrite=True) as writer:
        writer.timeline(0.0, 0, "mode", "coexistence")
    assert sorted(p.name for p in (tmp_path / "rec").iterdir()) == [
        "session.toml",
        "summary.json",
        "timeline.csv",
    ]
    (tmp_path / "rec" / "notes.txt").write_text("mine")
    with pytest.raises(CollabError, match=r"will not overwrite, it holds files that are not a re"):
        new_writer(tmp_path / "rec", overwrite=True)


def test_the_writer_refuses_what_it_cannot_record_exactly(tmp_path: Path) -> None:
    with pytest.raises(CollabError, match=r"cannot have a 'recording' section"):
        new_writer(tmp_path / "a", config={"recording": {}})
    writer = new_writer(tmp_path / "b")
    world = Skeleton(t=0.0, positions=np.zeros((20, 3)), confidence=np.zeros(20), tracked=False)
    with pytest.raises(ValueError, match=r"camera frame, not 'kinect'"):
        writer.skeleton(0, world)
    with pytest.raises(ValueError, match=r"1-D int16 samples, not float64"):
        writer.audio(0.0, np.zeros(320))
    with pytest.raises(ValueError, match=r"a depth of -1.0 m has no uint16 millimetre form"):
        writer.depth(0, 0.0, np.full((24, 32), -1.0, dtype=np.float32))
    with pytest.raises(ValueError, match=r"depth image \(10, 10\); the camera's is \(24, 32\)"):
        writer.depth(0, 0.0, np.ones((10, 10), dtype=np.float32))
    writer.close()
    writer.close()  # again: nothing
    with pytest.raises(ValueError, match=r"closed"):
        writer.timeline(0.0, 0, "mode", "late")


def test_leaving_the_block_on_an_exception_closes_with_the_error(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError), new_writer(tmp_path / "rec") as writer:
        writer.timeline(0.0, 0, "mode", "coexistence")
        raise RuntimeError("boom")
    rec = Recording.open(tmp_path / "rec")
    assert rec.complete and rec.summary is not None
    assert rec.summary["session"] == {"error": "RuntimeError: boom"}


def test_no_camera_no_camera_table(tmp_path: Path) -> None:
    new_writer(tmp_path / "rec", camera=None).close()
    rec = Recording.open(tmp_path / "rec")
    assert rec.camera() is None and "camera" not in rec.info and rec.info["streams"] == []
    assert rec.skeletons == () and rec.audio is None and rec.timeline == ()
    with pytest.raises(CollabError, match=r"session.toml has no \[recording.camera\]"):
        rec.depth_frame(0)


# --- timelines ----------------------------------------------------------------------------------


def entry(tick: int, kind: str, text: str) -> TimelineEntry:
    return TimelineEntry(t=tick * 0.001, tick=tick, kind=kind, text=text, data={})


def test_equal_timelines_have_no_differences_and_one_change_is_one_difference(
    tmp_path: Path,
) -> None:
    run = [
        entry(0, "mode", "coexistence"),
        entry(500, "gesture", "start"),
        entry(510, "mode", "contactless"),
    ]
    with new_writer(tmp_path / "rec") as writer:
        for e in run:
            writer.timeline(e.t, e.tick, e.kind, e.text, e.data)
    loaded = load_timeline(tmp_path / "rec")
    assert list(loaded) == run and compare_timelines(run, loaded) == []

    replay = [run[0], entry(501, "gesture", "start"), run[2], entry(900, "fault", "lost")]
    differences = compare_timelines(run, replay)
    assert [(d.expected, d.actual) for d in differences] == [(run[1], replay[1]), (None, replay[3])]
    assert str(differences[1]) == "extra: tick 900 (t = 0.9 s) fault: lost"
    assert compare_timelines(run, replay, kinds={"mode"}) == []
    assert [str(d) for d in compare_timelines(run, run[:2])] == [
        "missing: tick 510 (t = 0.51 s) mode: contactless"
    ]


# --- recordings made by hand --------------------------------------------------------------------


def test_a_recording_made_by_hand_from_kinect_files_reads(tmp_path: Path) -> None:
    """The minimum of docs/recording-format.md: session.toml, a Kinect CSV, ticks, a plain WAV."""
    rec_dir = tmp_path / "mine"
    rec_dir.mkdir()
    (rec_dir / "session.toml").write_text('name = "mine"\n\n[recording]\nformat = 1\n')
    kinect = "\n".join(
        f"{us} " + " ".join(["0.1 0.2 2.0 1"] * 20) for us in (0, 33333, 66667)
    )  # the Kinect CSV's 81 columns
    (rec_dir / "skeleton.csv").write_text(kinect + "\n")
    (rec_dir / "skeleton_ticks.csv").write_text("tick,t\n0,0.0\n33,0.033333\n67,0.066667\n")
    with wave.open(str(rec_dir / "audio.wav"), "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(16000)
        wav.writeframes(audio_at(0).tobytes())
    rec = Recording.open(rec_dir)
    assert rec.config == {"name": "mine"} and not rec.complete and rec.warnings == ()
    assert [tick for tick, _ in rec.skeletons] == [0, 33, 67]
    first = rec.skeletons[0][1]
    assert first.tracked and np.array_equal(first.confidence, np.ones(20))
    assert np.array_equal(first.positions[0], [-0.1, -0.2, 2.0])  # Kinect space -> optical frame
    assert rec.audio is not None and rec.audio.chunks()[0][0] == 0.0
    assert np.array_equal(rec.audio.samples, audio_at(0))


def test_a_depth_tick_not_recorded_is_an_error_listing_the_recorded_ones(tmp_path: Path) -> None:
    with new_writer(tmp_path / "rec") as writer:
        writer.depth(100, 0.1, depth_at(100))
        writer.depth(200, 0.2, depth_at(200))
    rec = Recording.open(tmp_path / "rec")
    with pytest.raises(CollabError, match=r"no depth image at tick 150 \(ticks: 100..200\)"):
        rec.depth(150)


def test_a_hand_made_wav_without_chunks_is_cut_into_20_ms_chunks(tmp_path: Path) -> None:
    """As the session hears a microphone (one chunk of the whole WAV could not be replayed)."""
    rec_dir = tmp_path / "mine"
    rec_dir.mkdir()
    (rec_dir / "session.toml").write_text('name = "mine"\n\n[recording]\nformat = 1\n')
    samples = np.concatenate([audio_at(0), audio_at(20), audio_at(40), audio_at(60)[:160]])
    with wave.open(str(rec_dir / "audio.wav"), "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(16000)
        wav.writeframes(samples.tobytes())
    rec = Recording.open(rec_dir)
    assert rec.audio is not None
    chunks = rec.audio.chunks()
    assert [t for t, _ in chunks] == [0.0, 0.02, 0.04, 0.06]
    assert [len(c) for _, c in chunks] == [320, 320, 320, 160]
    assert np.array_equal(np.concatenate([c for _, c in chunks]), samples)


def test_audio_whose_wav_never_appeared_is_an_empty_stream(tmp_path: Path) -> None:
    """Cut short before the WAV was written: the chunks listed hold nothing, with a warning."""
    writer = new_writer(tmp_path / "rec")
    writer.audio(0.0, audio_at(0))
    writer.flush()  # what a crash now would leave, less the WAV
    shutil.copytree(tmp_path / "rec", tmp_path / "cut", ignore=shutil.ignore_patterns("*.wav"))
    writer.close()
    with pytest.warns(RecordingWarning) as caught:
        rec = Recording.open(tmp_path / "cut")
    messages = [str(w.message) for w in caught]
    assert any("the audio stream started but wrote nothing" in m for m in messages)
    assert any("audio.csv places 320 samples, audio.wav holds 0" in m for m in messages)
    assert rec.audio is not None and rec.audio.chunks() == []


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("width", '"640"', r"\[recording.camera\]: width must be a whole number of pixels"),
        ("fx", "true", r"\[recording.camera\]: fx must be a finite number, got True"),
        ("width", "1" + "0" * 40, r"\[recording.camera\]: width = 1000.*; valid: 1..100000"),
        ("fx", "1" + "0" * 400, r"\[recording.camera\]: fx must be a finite number"),
    ],
)
def test_a_camera_value_of_the_wrong_type_names_its_key(
    tmp_path: Path, key: str, value: str, message: str
) -> None:
    new_writer(tmp_path / "rec").close()
    toml = tmp_path / "rec" / "session.toml"
    head, camera = toml.read_text().split("[recording.camera]\n")
    lines = [
        f"{key} = {value}" if line.startswith(f"{key} = ") else line for line in camera.split("\n")
    ]
    toml.write_text(head + "[recording.camera]\n" + "\n".join(lines))
    with pytest.raises(CollabError, match=message):
        Recording.open(tmp_path / "rec")


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("colour = 1", r"\[recording\] unknown \['colour'\]; valid: "),
        ("audio_rate_hz = 8000", r"audio_rate_hz = 8000; a recording holds 16000 Hz"),
    ],
)
def test_a_recording_table_key_that_would_be_ignored_is_refused(
    tmp_path: Path, line: str, message: str
) -> None:
    new_writer(tmp_path / "rec").close()
    toml = tmp_path / "rec" / "session.toml"
    text = toml.read_text()
    key = line.split(" = ")[0]
    lines = [entry for entry in text.split("\n") if not entry.startswith(f"{key} = ")]
    at = lines.index("[recording]") + 1
    toml.write_text("\n".join([*lines[:at], line, *lines[at:]]))
    with pytest.raises(CollabError, match=message):
        Recording.open(tmp_path / "rec")
