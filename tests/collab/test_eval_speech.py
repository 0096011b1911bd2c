"""`collab eval speech`: labelled WAVs with a custom vocabulary, the JSON results, errors."""

from __future__ import annotations

import json
import shutil
import wave
from pathlib import Path

import numpy as np
import pytest

from collab.cli import main
from collab.evals.speech import speech_end_s
from speech.wav import read_wav

CORPUS = Path(__file__).resolve().parents[2] / "recordings" / "speech"


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Speech Commands layout: a folder per label, a noise folder that is not a label."""
    root = tmp_path_factory.mktemp("commands")
    for label, clip in [
        ("stop", "stop/flite-slt.wav"),
        ("stop", "stop/festival-kal_diphone.wav"),
        ("yes", "yes/flite-slt.wav"),
        ("bed", "bed/flite-slt.wav"),
        ("house", "house/flite-rms.wav"),
    ]:
        (root / label).mkdir(exist_ok=True)
        shutil.copy(CORPUS / clip, root / label / clip.replace("/", "_"))
    (root / "_background_noise_").mkdir()
    shutil.copy(CORPUS / "_background_noise_" / "cell.wav", root / "_background_noise_")
    (root / "vocab.toml").write_text('[intents]\nstop = ["stop"]\nyes = ["yes"]\nleft = ["left"]\n')
    return root


def test_a_custom_vocabulary_gives_the_documented_json(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert (
        main(["eval", "speech", str(folder), "--vocab", str(folder / "vocab.toml"), "--json"]) == 0
    )
    results = json.loads(capsys.readouterr().out)
    for key in ("recall", "recall_overall", "false_accept_rate", "confusions", "latency_ms_median",
                "real_time_factor", "real_time_factor_wall", "clips"):  # fmt: skip
        assert key in results
    assert results["clips"] == 5
    assert results["positive_clips"] == 3 and results["negative_clips"] == 2
    assert results["recall"] == {"stop": 1.0, "yes": 1.0}
    assert results["false_accept_rate"] == 0.0
    assert results["confusions"]["none"] == {"none": 2}
    assert results["intents_without_clips"] == ["left"]
    # from the end of speech: at least the endpointer's 0.2 s hangover
    assert 200 <= results["latency_ms_median"] < 1000 and results["real_time_factor"] > 0


def test_noise_is_mixed_from_the_noise_folder(
    folder: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["eval", "speech", str(folder), "--snr", "20", "--per-label", "1"]) == 0
    out = capsys.readouterr().out
    assert "(4 clips, pocketsphinx, noise at 20 dB SNR)" in out
    assert "false accepts" in out


def test_a_split_takes_only_its_voices(folder: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (folder / "splits.toml").write_text('dev = ["yes_flite-slt", "bed_flite-slt"]\n')
    assert main(["eval", "speech", str(folder), "--split", "dev", "--json"]) == 0
    results = json.loads(capsys.readouterr().out)
    assert results["clips"] == 2 and results["recall"] == {"yes": 1.0}
    assert main(["eval", "speech", str(folder), "--split", "test"]) == 2
    assert "--split test: not a list of clip names" in capsys.readouterr().err
    (folder / "splits.toml").unlink()


def test_bad_folders_are_clear_errors(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["eval", "speech", str(tmp_path / "none")]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert main(["eval", "speech", str(tmp_path)]) == 2
    assert "no WAV files in label folders" in capsys.readouterr().err
    (tmp_path / "stop").mkdir()
    (tmp_path / "stop" / "a.wav").write_bytes(b"not a wav")
    assert main(["eval", "speech", str(tmp_path), "--snr", "10"]) == 2
    assert "--snr needs noise" in capsys.readouterr().err
    assert main(["eval", "speech", str(tmp_path)]) == 2
    assert "a.wav: not a WAV file" in capsys.readouterr().err


def test_the_end_of_speech_is_found_in_the_clip_itself() -> None:
    """Latency counts from the clip's own end of speech, not from the endpointer's: found in the
    clean clip, whatever silence or room tone pads it."""
    clip = read_wav(CORPUS / "stop" / "espeak-en-gb-m3-s150-p40.wav").astype(np.float64)
    rng = np.random.default_rng(0)
    for pad in (np.zeros(8000), rng.normal(0.0, 10.0, 8000)):  # digital silence, room tone
        padded = np.round(np.concatenate([pad, clip, pad])).astype(np.int16)
        assert speech_end_s(padded) == pytest.approx(0.5 + len(clip) / 16000, abs=0.011)
    assert speech_end_s(np.zeros(16000, dtype=np.int16)) == 0.0


def test_unknown_and_silence_folders_are_labels_and_the_noise_folder_is_not(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The Speech Commands test set keeps its negatives in `_unknown_` and `_silence_`."""
    for label, clip in [("stop", "stop/flite-slt.wav"), ("_unknown_", "bed/flite-slt.wav")]:
        (tmp_path / label).mkdir()
        shutil.copy(CORPUS / clip, tmp_path / label / "a.wav")
    (tmp_path / "_silence_").mkdir()
    silence = np.zeros(16000, dtype=np.int16)
    with wave.open(str(tmp_path / "_silence_" / "a.wav"), "wb") as wav:
        wav.setnchannels(1)
        wav.setsampwidth(2)
        wav.setframerate(16000)
        wav.writeframes(silence.tobytes())
    (tmp_path / "_background_noise_").mkdir()
    shutil.copy(CORPUS / "_background_noise_" / "cell.wav", tmp_path / "_background_noise_")
    assert main(["eval", "speech", str(tmp_path), "--json"]) == 0
    results = json.loads(capsys.readouterr().out)
    assert results["clips"] == 3 and results["negative_clips"] == 2
    assert results["recall"] == {"stop": 1.0} and results["false_accept_rate"] == 0.0
