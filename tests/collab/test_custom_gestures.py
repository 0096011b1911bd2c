"""An enrolled gesture in a session: the scenario names the template file and what the gesture
asks for, the simulated person performs it (a skeleton track of the generator's), the session
recognises it and acts on it; a recording keeps a copy of the file and replays from anywhere."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from collab.cli import main
from collab.config import load_session_config
from collab.recording import Recording
from collab.replay import replay_config
from collab.session import build_simulated_session
from collab.sim.gesture_body import Person
from collab.sim.gesture_generator import generate, random_person
from collab.sim.settings import TrackerConfig
from collab.sim.tracker import SimulatedSkeletonTracker
from perception.camera import Camera, Intrinsics, look_at
from perception.errors import CollabError
from perception.skeleton import N_JOINTS, Joint, T_zup_kinect, format_skeleton_rows

SCENARIO = """
name = "circle"
duration_s = {duration_s}
[human]
enabled = true
track = "circle.csv"
track_position_m = [1.6, 0.0, 0.0]
track_loop = false
[collaboration]
gesture_templates = "gestures.json"
gesture_commands = [{commands}]
"""


def write_example(path: Path, rng: np.random.Generator, person: Person) -> str:
    """One generated circle seen by a tracker like the cell's (its noise, no dropouts: enrolled
    from the sensor that will recognise it), as the project's skeleton.csv (z-up); its path."""
    track = generate("circle", rng=rng, person=person, noise_m=0.0).track
    hips = np.nanmean(track.positions[:, Joint.HIP_CENTER], axis=0)
    camera = Camera(intrinsics=Intrinsics(), T_world_camera=look_at(np.zeros(3), hips))
    config = TrackerConfig(dropout_rate_hz=0.0)
    tracker = SimulatedSkeletonTracker(camera=camera, config=config, rng=rng)
    seen = [
        tracker.observe(t, p if ok else None).transformed(camera.T_world_camera, "zup")
        for t, p, ok in zip(track.t, track.positions, track.tracked, strict=True)
    ]
    path.write_text(
        format_skeleton_rows(
            np.array([s.t for s in seen]),
            np.stack([s.positions for s in seen]),
            np.stack([s.confidence for s in seen]),
            np.array([s.tracked for s in seen]),
        )
    )
    return str(path)


@pytest.fixture(scope="module")
def cell(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder with an enrolled circle, a track of the person drawing one, and a scenario."""
    folder = tmp_path_factory.mktemp("custom") / "cell"
    folder.mkdir()
    rng = np.random.default_rng(5)
    person = random_person(rng)  # who enrols the gesture, and performs it
    examples = [write_example(folder / f"example_{i}.csv", rng, person) for i in range(3)]
    out = str(folder / "gestures.json")
    assert main(["gestures", "enrol", "circle", *examples, "--frame", "zup", "--out", out]) == 0
    sequence = generate("circle", rng=rng, person=person, lead_s=2.0, tail_s=2.0)
    kinect = sequence.track.transformed(np.linalg.inv(T_zup_kinect), "kinect")
    (folder / "circle.csv").write_text(
        format_skeleton_rows(
            kinect.t, kinect.positions, np.ones((len(kinect), N_JOINTS)), kinect.tracked
        )
    )
    duration_s = float(sequence.track.t[-1]) + 1.0
    scenario = SCENARIO.format(duration_s=f"{duration_s:.1f}", commands='"circle=stop"')
    (folder / "circle.toml").write_text(scenario)
    return folder


def test_an_enrolled_gesture_asks_for_its_command_in_a_session(
    cell: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # the scenario's files are found beside it, not here
    summary = build_simulated_session(load_session_config(str(cell / "circle.toml"))).run()
    modes = summary.to_json_dict()["modes"]
    assert [m["mode"] for m in modes] == ["coexistence", "stopped"]
    assert modes[1]["cause"] == "stop (gesture)"


def test_without_its_command_an_enrolled_gesture_is_only_seen(cell: Path, tmp_path: Path) -> None:
    scenario = (cell / "circle.toml").read_text().replace('"circle=stop"', "")
    (cell / "seen.toml").write_text(scenario)
    summary = build_simulated_session(load_session_config(str(cell / "seen.toml"))).run()
    result = summary.to_json_dict()
    assert [m["mode"] for m in result["modes"]] == ["coexistence"]
    assert result["gestures"] >= 1  # the circle was recognised, and asked for nothing


def test_a_recording_keeps_the_template_file_and_replays_from_elsewhere(
    cell: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    folder = tmp_path / "rec"
    assert main(["run", str(cell / "circle.toml"), "--record", str(folder), "--quiet"]) == 0
    recorded = (folder / "session.toml").read_text()
    assert 'gesture_templates = "gesture_templates.json"' in recorded
    assert json.loads((folder / "gesture_templates.json").read_text()) == json.loads(
        (cell / "gestures.json").read_text()
    )
    moved = tmp_path / "elsewhere" / "rec"
    shutil.copytree(folder, moved)
    monkeypatch.chdir(tmp_path / "elsewhere")
    capsys.readouterr()
    assert main(["replay", str(moved), "--quiet"]) == 0
    assert "timeline reproduced" in capsys.readouterr().out
    (moved / "gesture_templates.json").unlink()
    with pytest.raises(CollabError, match=r"gesture_templates names 'gesture_templates\.json'"):
        replay_config(Recording.open(moved))


@pytest.mark.parametrize(
    ("commands", "message"),
    [
        ('"square=stop"', "'square' is not an enrolled gesture of gesture_templates"),
        ('"stop=resume"', "'stop' is a built-in gesture, with its own command"),
        ('"circle=point"', "command 'point'; a gesture can ask for"),
        ('"circle"', "is not NAME=COMMAND"),
        ('"circle=stop", "circle=resume"', "gesture 'circle' appears twice"),
    ],
)
def test_a_wrong_gesture_command_is_a_clear_error(cell: Path, commands: str, message: str) -> None:
    scenario = SCENARIO.format(duration_s="1.0", commands=commands)
    (cell / "wrong.toml").write_text(scenario)
    with pytest.raises(CollabError, match=message):
        build_simulated_session(load_session_config(str(cell / "wrong.toml")))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        # checked whatever else the scenario says: gestures off, nobody in the cell
        (
            '[collaboration]\ngestures = false\ngesture_commands = ["stop=resume"]',
            "'stop' is a built-in gesture",
        ),
        ('[collaboration]\ngesture_commands = ["circle=stop"]', "gesture_templates names none"),
        (
            '[collaboration]\ngesture_templates = "gestures.json"\n'
            'gesture_commands = ["square=stop"]',
            "'square' is not an enrolled gesture",
        ),
        ('[collaboration]\ngesture_templates = "nowhere.json"', r"cannot read .*nowhere\.json"),
    ],
)
def test_gesture_settings_are_checked_without_a_person_too(
    cell: Path, text: str, message: str
) -> None:
    (cell / "nobody.toml").write_text(text + "\n")
    with pytest.raises(CollabError, match=message):
        build_simulated_session(load_session_config(str(cell / "nobody.toml")))


def test_a_recording_with_copies_can_be_overwritten(cell: Path, tmp_path: Path) -> None:
    folder = str(tmp_path / "rec")
    run = ["run", str(cell / "circle.toml"), "--duration", "1", "--quiet", "--record", folder]
    assert main(run) == 0 and (tmp_path / "rec" / "gesture_templates.json").is_file()
    assert main([*run, "--overwrite"]) == 0  # its copies are a recording's files


def test_a_gesture_enrolled_from_recorded_sessions_is_recognised_in_a_session(
    cell: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Three sessions of the person drawing the circle, recorded; enrolled from the recording
    folders (the skeletons put in W by their camera pose, which looks down at the cell): a
    fourth session, another seed of the tracker's noise, is stopped by it."""
    for seed in (1, 2, 3):
        scenario = (cell / "circle.toml").read_text().replace('name = "circle"', f"seed = {seed}")
        (cell / f"seed{seed}.toml").write_text(scenario)
        record = ["run", str(cell / f"seed{seed}.toml"), "--quiet"]
        assert main([*record, "--record", str(tmp_path / f"rec{seed}")]) == 0
    out = str(tmp_path / "recorded.json")
    folders = [str(tmp_path / f"rec{seed}") for seed in (1, 2, 3)]
    copied = []  # the same skeletons copied out of their recordings: no camera pose
    for folder in folders:
        copied.append(str(tmp_path / f"{Path(folder).name}.csv"))
        shutil.copyfile(Path(folder) / "skeleton.csv", copied[-1])
    assert main(["gestures", "enrol", "loop", *copied, "--out", str(tmp_path / "x.json")]) == 0
    assert "the body leans 33 deg from up" in capsys.readouterr().err  # warned
    assert main(["gestures", "enrol", "loop", *folders, "--out", out]) == 0
    assert "leans" not in capsys.readouterr().err
    scenario = (cell / "circle.toml").read_text().replace('name = "circle"', "seed = 4")
    scenario = scenario.replace('"gestures.json"', f'"{out}"').replace("circle=stop", "loop=stop")
    (cell / "seed4.toml").write_text(scenario)
    summary = build_simulated_session(load_session_config(str(cell / "seed4.toml"))).run()
    assert [m["mode"] for m in summary.to_json_dict()["modes"]] == ["coexistence", "stopped"]


def test_examples_in_the_other_frame_than_frame_says_are_refused(
    cell: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The z-up examples read as the Kinect's y-up space lie on their side: refused, where they
    would have enrolled a template with a threshold that matches anything."""
    examples = [str(cell / f"example_{i}.csv") for i in range(3)]
    out = str(cell / "sideways.json")
    assert main(["gestures", "enrol", "circle", *examples, "--out", out]) == 2
    assert "the body is not upright (hips to head 90 deg from up)" in capsys.readouterr().err
