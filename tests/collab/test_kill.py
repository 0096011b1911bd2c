"""A `collab run --record DIR --save X.rrd` stopped mid-run by SIGINT, by SIGTERM, or dying of an
exception leaves a whole recording of everything up to the end and a readable `.rrd`."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

from collab.recording import Recording
from collab.viz import read_recording

ROOT = Path(__file__).resolve().parents[2]
CRASHING = Path(__file__).with_name("session_child.py")
RUN = ["run", "coexistence", "--duration", "60", "--quiet"]
STOP_AT_S = 2.0  # [s] of session time recorded (flushed) before the signal is sent
CRASH_S = 2.5  # [s] the crashing run's fusion raises
WAIT_S = 300.0  # [s] a child that has not got there by then hangs


@dataclass
class Ended:
    code: int
    stderr: str
    record: Path
    rrd: Path


def _start(how: str, tmp_path: Path) -> tuple[subprocess.Popen[str], Path, Path]:
    record, rrd = tmp_path / how / "rec", tmp_path / how / "run.rrd"
    rrd.parent.mkdir(parents=True)
    outputs = ["--record", str(record), "--save", str(rrd)]
    if how == "exception":
        command = [sys.executable, str(CRASHING), str(CRASH_S), *RUN, *outputs]
    else:
        command = [sys.executable, "-m", "collab", *RUN, *outputs]
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    child = subprocess.Popen(
        command, cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    return child, record, rrd


def _recorded_s(record: Path) -> float:
    """[s] the session time of the last skeleton row flushed to the recording."""
    path = record / "skeleton_ticks.csv"
    if not path.exists():
        return 0.0
    rows = [line.split(",") for line in path.read_text().split("\n")[1:-1]]
    return float(rows[-1][1]) if rows else 0.0


@pytest.fixture(scope="module")
def ended(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Ended]:
    """The three runs, side by side: each stopped its way once 2 s are recorded."""
    tmp_path = tmp_path_factory.mktemp("kill")
    children = {how: _start(how, tmp_path) for how in ("SIGINT", "SIGTERM", "exception")}
    deadline = time.monotonic() + WAIT_S
    waiting = {"SIGINT", "SIGTERM"}
    while waiting and time.monotonic() < deadline:
        for how in sorted(waiting):
            child, record, _ = children[how]
            if child.poll() is not None or _recorded_s(record) >= STOP_AT_S:
                child.send_signal(getattr(signal, how))
                waiting.discard(how)
        time.sleep(0.05)
    out = {}
    for how, (child, record, rrd) in children.items():
        try:
            _, stderr = child.communicate(timeout=max(1.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            child.kill()
            _, stderr = child.communicate()
        out[how] = Ended(code=child.returncode, stderr=stderr, record=record, rrd=rrd)
    return out


def _open(record: Path) -> Recording:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing torn: the run closed every stream
        return Recording.open(record)


@pytest.mark.parametrize(("how", "code"), [("SIGINT", 130), ("SIGTERM", 143)])
def test_a_signal_stops_the_run_at_a_tick_with_everything_recorded(
    ended: dict[str, Ended], how: str, code: int
) -> None:
    run = ended[how]
    assert run.code == code, run.stderr
    assert f"collab: stopped by {how} at" in run.stderr
    recording = _open(run.record)
    assert recording.complete and recording.summary is not None
    session = recording.summary["session"]
    assert session["stopped_by"] == how and session["sim_time_s"] >= STOP_AT_S
    end_s = session["sim_time_s"]
    # every tracker frame to the end (30 Hz), every one of them in the file
    last_t = recording.skeletons[-1][1].t
    assert end_s - 0.04 < last_t < end_s
    assert len(recording.skeletons) == recording.summary["counts"]["skeleton"]
    rrd = read_recording(run.rrd)
    assert rrd.lines[-1].text == f"session end: {session['ticks']} ticks, {end_s:.3f} s"


def test_a_run_that_dies_of_an_exception_leaves_what_it_did_up_to_the_exception(
    ended: dict[str, Ended],
) -> None:
    run = ended["exception"]
    assert run.code == 1 and "RuntimeError: scripted crash at 2.500 s" in run.stderr
    recording = _open(run.record)
    assert recording.complete and recording.summary is not None
    # no summary (the run did not end), but what ended it
    assert recording.summary["session"] == {"error": "RuntimeError: scripted crash at 2.500 s"}
    last_t = recording.skeletons[-1][1].t
    assert CRASH_S - 0.04 < last_t <= CRASH_S
    rrd = read_recording(run.rrd)
    assert rrd.lines[-1].text == f"session end: 2500 ticks, {CRASH_S:.3f} s"
