"""`collab eval gestures` and `collab gestures enrol` end to end, on files written here (Kinect
CSV and tagstream, as MSRC-12 publishes them) and, where it is beside the project, on real data."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

from collab.cli import main
from collab.evals.gestures import evaluate, find_sequences, parse_map
from collab.sim.gesture_generator import GeneratedGesture, generate
from perception.errors import CollabError
from perception.gesture_templates import read_templates
from perception.skeleton import (
    N_JOINTS,
    TAG_TICKS_PER_US,
    T_zup_kinect,
    format_skeleton_rows,
    read_skeleton_csv,
)

MSRC = Path(__file__).resolve().parents[3] / "shared" / "data" / "msrc12-dev"
T0_S = 600.0  # [s] MSRC-12 clocks do not start at zero


def write_kinect(folder: Path, stem: str, sequence: GeneratedGesture, label: str, gz: bool) -> None:
    """The sequence as a Kinect CSV (skeleton space, y up) and a tagstream with `label`."""
    track = sequence.track.transformed(np.linalg.inv(T_zup_kinect), "kinect")
    lines = []
    for t, p, ok in zip(track.t, track.positions, track.tracked, strict=True):
        joints = np.concatenate([p, np.ones((N_JOINTS, 1))], axis=1) if ok else np.zeros((20, 4))
        lines.append(
            " ".join([str(round((t + T0_S) * 1e6)), *(f"{v:.6f}" for v in joints.ravel())])
        )
    csv = ("\r\n".join(lines) + "\r\n").encode()
    names = {"G1": "lift outstretched arms", "G9": "Had enough", "G4": "Goggles"}
    tags = "XQPCTick;Tag\r\n" + "".join(
        f"{round((t + T0_S) * 1e6 * TAG_TICKS_PER_US)};{label}  {names[label]}\r\n"
        for t, _ in (sequence.labels or ((sequence.track.t[len(sequence.track) // 2], ""),))
    )
    if gz:
        (folder / f"{stem}.csv.gz").write_bytes(gzip.compress(csv))
        (folder / f"{stem}.tagstream.gz").write_bytes(gzip.compress(tags.encode()))
    else:
        (folder / f"{stem}.csv").write_bytes(csv)
        (folder / f"{stem}.tagstream").write_text(tags)


def write_example(path: Path, kind: str, rng: np.random.Generator) -> str:
    """One generated performance as the project's skeleton.csv (z-up); its path."""
    track = generate(kind, rng=rng).track
    path.write_text(format_skeleton_rows(track.t, track.positions, track.confidence, track.tracked))
    return str(path)


@pytest.fixture(scope="module")
def recordings(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("kinect")
    rng = np.random.default_rng(21)
    for i in range(2):
        write_kinect(folder, f"start_{i}", generate("start", rng=rng), "G1", gz=i == 0)
        write_kinect(folder, f"stop_{i}", generate("stop", rng=rng), "G9", gz=i == 1)
    write_kinect(folder, "other", generate("clap", rng=rng, lead_s=20.0), "G4", gz=True)
    return folder


def test_the_eval_scores_recordings_end_to_end(
    recordings: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["eval", "gestures", str(recordings), "--json"]) == 0
    results = json.loads(capsys.readouterr().out)
    assert results["sequences"] == 5
    assert results["frames"] == sum(
        len(read_skeleton_csv(s.csv)) for s in find_sequences([recordings])
    )
    assert results["frames_per_s"] > 0
    for name in ("start", "stop"):
        c = results["classes"][name]
        assert set(c) >= {"precision", "recall", "f1", "latency_ms_median"}
        assert c["recall"] == 1.0 and c["precision"] == 1.0
        assert -300 <= c["latency_ms_median"] <= 1000
    assert results["false_triggers"] == 0 and results["false_triggers_per_min"] == 0.0
    assert results["negative_minutes"] > 0.3  # the clap recording, 20 s lead and all


def test_the_eval_prints_a_table(recordings: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "gestures", str(recordings / "start_0.csv.gz")]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[0].split()[:4] == ["class", "precision", "recall", "F1"]
    assert "1 sequences" in out and "frames/s" in out


def test_a_map_to_an_unknown_class_is_an_error(
    recordings: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["eval", "gestures", str(recordings), "--map", "G1=jump"]) == 2
    assert "class 'jump' is not a gesture" in capsys.readouterr().err
    assert parse_map("G1=start, G9=stop", ["start", "stop"]) == {"G1": "start", "G9": "stop"}
    with pytest.raises(CollabError, match="is not LABEL=CLASS"):
        parse_map("G1:start", ["start"])


def test_the_map_is_given_in_pieces_each_label_once_and_a_label_not_found_is_warned(
    recordings: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = ["eval", "gestures", str(recordings), "--json"]
    assert main([*run, "--map", "G1=start", "--map", "G9=stop,g4=wave"]) == 0
    out = capsys.readouterr()
    result = json.loads(out.out)
    assert set(result["classes"]) == {"start", "stop", "wave"}
    assert result["labels_not_found"] == ["g4"]  # a typo: the label is G4
    assert "--map label 'g4' is in none of the tagstreams" in out.err
    assert main([*run, "--map", "G1=start,G1=stop"]) == 2
    assert "label 'G1' is mapped twice (start, stop)" in capsys.readouterr().err
    # the default map's G9 is in none of the start files' tagstreams: no typo to warn about
    assert main(["eval", "gestures", str(recordings / "start_1.csv"), "--json"]) == 0
    out = capsys.readouterr()
    assert json.loads(out.out)["labels_not_found"] == ["G9"] and "warning" not in out.err


def test_a_recording_without_labels_is_an_error(tmp_path: Path) -> None:
    (tmp_path / "a.csv").write_text("")
    with pytest.raises(CollabError, match=r"a\.csv: no labels beside it"):
        find_sequences([tmp_path])
    with pytest.raises(CollabError, match="no such file or folder"):
        find_sequences([tmp_path / "missing"])


def test_enrol_writes_a_template_file_the_recognizer_reads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(5)
    files = [write_example(tmp_path / f"circle_{i}.csv", "circle", rng) for i in range(3)]
    out = tmp_path / "mine.json"
    assert main(["gestures", "enrol", "circle", *files, "--frame", "zup", "--out", str(out)]) == 0
    assert "circle: 3 examples" in capsys.readouterr().out
    assert [t.name for t in read_templates(out)] == ["circle"]
    # Enrolling again under another name keeps the first.
    assert main(["gestures", "enrol", "loop", *files, "--frame", "zup", "--out", str(out)]) == 0
    assert [t.name for t in read_templates(out)] == ["circle", "loop"]
    assert main(["gestures", "enrol", "stop", *files, "--out", str(out)]) == 2
    assert "'stop' is a built-in gesture" in capsys.readouterr().err
    assert main(["gestures", "enrol", "x", *files[:2], "--out", str(out)]) == 2
    assert main(["gestures", "enrol", "x", *files[:2], files[0], "--out", str(out)]) == 2  # twice
    for bad in (" ", "Goggles-1"):
        assert main(["gestures", "enrol", bad, *files, "--out", str(out)]) == 2
        assert "lower-case letters, digits and _" in capsys.readouterr().err
    mixed = [*files[:2], write_example(tmp_path / "wave.csv", "wave", rng)]
    assert main(["gestures", "enrol", "circle", *mixed, "--frame", "zup", "--out", str(out)]) == 2
    assert "example 3 is far from the others" in capsys.readouterr().err


@pytest.mark.skipif(
    not MSRC.is_dir(), reason="the MSRC-12 development data is not beside the project"
)
def test_the_eval_runs_on_real_msrc12_recordings() -> None:
    sequences = find_sequences([MSRC / "P1_1_1_p06.csv.gz", MSRC / "P1_1_9_p06.csv.gz"])
    results = evaluate(sequences, class_map={"G1": "start", "G9": "stop"}, tolerance_s=0.5)
    assert results["sequences"] == 2
    assert results["frames"] == sum(len(read_skeleton_csv(s.csv)) for s in sequences)
    assert results["classes"]["start"]["recall"] >= 0.8  # arms lifted: seen on real data
    assert results["classes"]["stop"]["true_positives"] >= 1


def test_an_enrolled_gesture_is_evaluated_from_its_template_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rng = np.random.default_rng(5)
    files = [write_example(tmp_path / f"circle_{i}.csv", "circle", rng) for i in range(3)]
    out = tmp_path / "mine.json"
    assert main(["gestures", "enrol", "circle", *files, "--frame", "zup", "--out", str(out)]) == 0
    folder = tmp_path / "kinect"
    folder.mkdir()
    for i in range(3):
        write_kinect(folder, f"circle_{i}", generate("circle", rng=rng), "G4", gz=False)
    capsys.readouterr()
    # a template fires at the end of its performance; the generator labels the circle's middle
    run = ["eval", "gestures", str(folder), "--map", "G4=circle", "--tolerance-s", "1.0"]
    assert main([*run, "--templates", str(out), "--json"]) == 0
    circle = json.loads(capsys.readouterr().out)["classes"]["circle"]
    assert circle["true_positives"] == 3 and circle["false_positives"] == 0
    assert main(run) == 2  # without the template file it is no class
    assert "class 'circle' is not a gesture" in capsys.readouterr().err
