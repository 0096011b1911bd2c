"""Loggers: one that raises is dropped and the others go on; the session makes it a fault."""

from __future__ import annotations

import errno
import json
from pathlib import Path

import pytest

from collab.config import ScriptedEvent, SessionConfig
from collab.loggers import Loggers, NullLogger
from collab.modes import ModeChange
from collab.session import build_simulated_session
from perception.errors import CollabError


class Lines(NullLogger):
    """Keeps the lines of the log."""

    def __init__(self) -> None:
        self.lines: list[tuple[float, str, str]] = []
        self.closed = False

    def log_text(self, t: float, tick: int, text: str, level: str = "INFO") -> None:
        self.lines.append((t, level, text))

    def close(self, summary: object = None) -> None:
        self.closed = True


class FullDisk(Lines):
    """A logger on a disk that fills at `full_t` [s] (the device boundary)."""

    def __init__(self, full_t: float) -> None:
        super().__init__()
        self.full_t = full_t

    def _write(self, t: float) -> None:
        if t >= self.full_t:
            raise OSError(errno.ENOSPC, "No space left on device")

    def log_text(self, t: float, tick: int, text: str, level: str = "INFO") -> None:
        self._write(t)
        super().log_text(t, tick, text, level)

    def log_change(self, change: ModeChange, tick: int) -> None:
        self._write(change.t)


def test_a_logger_that_raises_is_dropped_and_the_others_get_every_call() -> None:
    full, good = FullDisk(full_t=1.0), Lines()
    loggers = Loggers(full, good)
    for t in (0.0, 1.0, 2.0):
        loggers.log_text(t, 0, f"at {t}")
    assert [text for _, _, text in good.lines] == ["at 0.0", "at 1.0", "at 2.0"]
    assert [text for _, _, text in full.lines] == ["at 0.0"]
    [failure] = loggers.take()
    assert (failure.logger, failure.call) == ("FullDisk", "log_text")
    assert "No space left on device" in failure.error and loggers.take() == []
    loggers.close()
    assert good.closed and full.closed  # the dropped one closes too (it keeps what it wrote)


def test_a_logger_that_cannot_close_is_an_error_naming_it_after_the_others_closed() -> None:
    class Unclosable(Lines):
        def close(self, summary: object = None) -> None:
            raise OSError(errno.EIO, "Input/output error")

    good = Lines()
    with pytest.raises(CollabError, match=r"a logger could not finish: Unclosable: OSError"):
        Loggers(Unclosable(), good).close()
    assert good.closed


def test_the_session_turns_a_dropped_logger_into_a_fault_it_never_resumes_from() -> None:
    """The disk fills at 0.5 s, when the stop is logged: the run goes on, `fault` at the next
    tick, and the resume at 1 s is refused."""
    config = SessionConfig(
        duration_s=1.2,
        events=(ScriptedEvent(t_s=0.5, event="stop"), ScriptedEvent(t_s=1.0, event="resume")),
    )
    full, good = FullDisk(full_t=0.5), Lines()
    summary = build_simulated_session(config, logger=Loggers(full, good)).run()
    assert summary.ticks == 1200
    faults = [f for f in summary.faults if f["change"] == "fault"]
    assert [f["sensor"] for f in faults] == ["logger"] and faults[0]["t"] == 0.501
    assert "FullDisk dropped, log_change raised OSError" in faults[0]["cause"]
    assert [m["mode"] for m in summary.modes] == ["coexistence", "stopped", "fault"]
    assert [r["event"] for r in summary.refused] == ["resume"]
    assert any(level == "ERROR" and "fault: logger" in text for _, level, text in good.lines)


def test_spawn_opens_the_viewer_for_the_session_recording(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """`rr.spawn` without the recording is skipped ("Rerun is disabled"): the viewer never came.
    The viewer is a device here (no display): spawning it and its sink are stood in for."""
    import rerun as rr
    from rerun.sinks import is_recording_enabled

    from collab.config import VizConfig
    from collab.viz import RerunLogger

    spawned: list[dict[str, object]] = []
    monkeypatch.setattr(rr, "spawn", lambda **kwargs: spawned.append(kwargs))
    monkeypatch.setattr(rr, "GrpcSink", lambda: rr.FileSink(str(tmp_path / "viewer.rrd")))
    logger = RerunLogger(config=VizConfig(), control_period_s=0.001, spawn=True)
    logger.close()
    [call] = spawned
    assert call["recording"] is logger.rec and call["connect"] is False
    assert is_recording_enabled(logger.rec)  # what rr.spawn checks


def test_a_run_whose_loggers_a_full_disk_dropped_says_its_outputs_are_incomplete(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A scripted logger fault drops every logger at once: the run's line says the recording
    and the .rrd are incomplete (not "replay it with"), the fault names both loggers, and a
    replay is refused up front (its own recorder would be dropped the same way)."""
    from collab.cli import main

    scenario = tmp_path / "full.toml"
    scenario.write_text(
        'duration_s = 5.0\n[[faults]]\nsensor = "logger"\nkind = "full"\nat_s = 3.7\n'
        "duration_s = 0.5\n",
        encoding="utf-8",
    )
    record, save, summary = tmp_path / "rec", tmp_path / "s.rrd", tmp_path / "s.json"
    argv = ["run", str(scenario), "--record", str(record), "--save", str(save), "--quiet"]
    assert main([*argv, "--summary", str(summary)]) == 0
    out, err = capsys.readouterr()
    assert "replay it with" not in out and "review it with" not in out
    assert f"recording {record} is incomplete" in err and f"rerun file {save} is incomplete" in err
    [fault] = json.loads(summary.read_text())["faults"]
    assert "RerunLogger dropped" in fault["cause"] and "SessionRecorder dropped" in fault["cause"]
    assert main(["replay", str(record), "--quiet"]) == 2
    # (refused though its last recorded input, where a replay would end, came before 3.7 s)
    assert "scripts a logger fault at 3.7 s, which dropped the recorder" in capsys.readouterr().err


def test_a_logger_fault_scripted_after_the_run_ended_does_not_stop_its_replay(
    tmp_path: Path,
) -> None:
    from collab.cli import main

    scenario = tmp_path / "late.toml"
    scenario.write_text(
        '[[faults]]\nsensor = "logger"\nkind = "full"\nat_s = 5.0\nduration_s = 0.5\n',
        encoding="utf-8",
    )
    record = tmp_path / "rec"
    assert main(["run", str(scenario), "--duration", "1", "--record", str(record), "--quiet"]) == 0
    assert main(["replay", str(record), "--quiet"]) == 0
