"""Scenario files: shipped ones load, bad ones fail with errors that say what is valid."""

from __future__ import annotations

from pathlib import Path

import pytest

from collab.config import SessionConfig, load_session_config, scenario_names
from perception.errors import CollabError


@pytest.mark.parametrize("name", scenario_names())
def test_every_shipped_scenario_loads(name: str) -> None:
    config = load_session_config(name)
    assert isinstance(config, SessionConfig)
    assert config.name == name


def test_no_scenario_means_the_default() -> None:
    assert load_session_config(None).name == "demo"


def test_an_unknown_key_lists_the_valid_ones(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text("[task]\nspeed = 0.2\n")
    with pytest.raises(
        CollabError, match=r"s.toml: task: unknown key\(s\) \['speed'\]; valid keys: .*speed_m_s"
    ):
        load_session_config(str(path))


def test_a_wrong_type_names_the_key(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text('duration_s = "long"\n')
    with pytest.raises(CollabError, match=r"duration_s: expected a finite number, got 'long'"):
        load_session_config(str(path))


def test_an_out_of_range_value_says_the_range(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    path.write_text("[task]\nspeed_m_s = 5.0\n")
    with pytest.raises(CollabError, match=r"speed_m_s must be in \(0, 1\] \[m/s\]"):
        load_session_config(str(path))


def test_waypoints_are_read_as_a_list_of_tables(tmp_path: Path) -> None:
    path = tmp_path / "s.toml"
    a = '[[task.waypoints]]\nname = "a"\nposition_m = [0.5, 0.0, 0.3]\ndwell_s = 1\n'
    path.write_text(a + '[[task.waypoints]]\nname = "b"\nposition_m = [0.5, 0.2, 0.3]\n')
    config = load_session_config(str(path))
    assert [w.name for w in config.task.waypoints] == ["a", "b"]
    assert config.task.waypoints[0].dwell_s == 1.0
    path.write_text(a)  # one waypoint had counted a cycle every tick
    with pytest.raises(CollabError, match=r"task has 1 waypoint\(s\): it needs at least two"):
        load_session_config(str(path))
    path.write_text(a + 'grip = "shut"\n')
    with pytest.raises(CollabError, match=r"waypoint a: grip 'shut': valid: 'close', 'open'"):
        load_session_config(str(path))
    path.write_text(a + a.replace('"a"', '"b"'))  # two at one place: a cycle every 2 ticks
    with pytest.raises(
        CollabError, match=r"task waypoints a and b, one after the other, are 0.000"
    ):
        load_session_config(str(path))


def test_an_unknown_scenario_name_lists_the_shipped_ones() -> None:
    with pytest.raises(CollabError, match=r"no scenario named 'nope'; shipped: .*demo"):
        load_session_config("nope")


def test_overrides_are_validated() -> None:
    with pytest.raises(CollabError, match=r"duration_s"):
        load_session_config().with_overrides(duration_s=-1.0)
    assert load_session_config().with_overrides(seed=7).seed == 7


def test_the_files_a_scenario_names_are_found_beside_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = tmp_path / "cell"
    folder.mkdir()
    (folder / "scenario.toml").write_text(
        '[robot]\nmodel = "arms/mine.toml"\n'
        '[human]\ntrack = "person.csv"\n'
        '[collaboration]\ncontact_calibration = "cal.toml"\ngesture_templates = "g.json"\n'
        '[voice]\nvocabulary = "../words.toml"\nvosk_model = "model"\n'
        '[[speech]]\nat_s = 1.0\nwav = "voice/hello.wav"\n'
    )
    for name in ("arms/mine.toml", "person.csv", "cal.toml", "g.json", "../words.toml"):
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).touch()  # a named file must be there (read later, when used)
    monkeypatch.chdir(tmp_path / "..")  # not where the scenario is
    config = load_session_config(str(folder / "scenario.toml"))
    assert config.robot.model == str(folder / "arms" / "mine.toml")
    assert config.human.track == str(folder / "person.csv")
    assert config.collaboration.contact_calibration == str(folder / "cal.toml")
    assert config.collaboration.gesture_templates == str(folder / "g.json")
    assert config.voice.vocabulary == str(tmp_path / "words.toml")
    assert config.voice.vosk_model == str(folder / "model")
    assert config.speech[0].wav == str(folder / "voice" / "hello.wav")
    shipped = load_session_config("coexistence")  # a shipped model's name is no path
    assert shipped.robot.model == "lwr4" and shipped.voice.vocabulary == ""


def test_a_named_file_that_is_not_there_is_an_error_naming_its_key(tmp_path: Path) -> None:
    (tmp_path / "scenario.toml").write_text('[voice]\nvocabulary = "words.toml"\n')
    with pytest.raises(CollabError, match=r"\[voice\] vocabulary: cannot read .*words\.toml"):
        load_session_config(str(tmp_path / "scenario.toml"))


def test_a_shipped_model_is_a_plain_name() -> None:
    from collab.config import shipped_model

    found = shipped_model("lwr4")
    assert found is not None and found.name == "lwr4.toml"
    assert shipped_model(str(found)) is None  # a path is a body description file, not a name
    assert shipped_model("lwr" + "9" * 400) is None  # too long for a file name: no model
    assert shipped_model("") is None
