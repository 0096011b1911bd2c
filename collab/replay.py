"""`collab replay DIR`: a recorded session's inputs through the same perception and decisions.

The recording's skeletons, audio and (when recorded) depth frames drive a session built from
its session.toml; the robot and the rest of the cell are simulated again. At the end the replay's
timeline (modes, gestures, utterances, commands, contacts, faults) is compared with the one the
recording holds: a recorded simulated session replays to the same timeline, entry for entry.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tempfile
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

from collab.outputs import add_output_arguments, open_loggers, report
from perception.errors import CollabError
from perception.files import is_file
from speech.audio import CHUNK_S

if TYPE_CHECKING:
    from collab.config import SessionConfig
    from collab.recording import Recording

#: What a replay must reproduce; `task` lines (the robot's own cycle) come along but any
#: difference in them is a difference in the robot's motion, which the others would show too.
COMPARED_KINDS = None  # every kind


def replay_config(recording: Recording) -> SessionConfig:
    """The session config a recording was made with, its files found in the recording."""
    from collab.config import NAMED_FILES, SessionConfig, from_mapping, with_named_files

    where = str(recording.directory / "session.toml")
    config = from_mapping(SessionConfig, recording.config, where=where)
    for section, key, _ in NAMED_FILES:
        value = getattr(getattr(config, section), key)
        if value and not is_file(recording.directory / value):
            raise CollabError(
                f"{where}: [{section}] {key} names {value!r} but the recording has no such file"
            )
    config = with_named_files(config, recording.directory, where)
    recorded = recorded_duration_s(recording, config.period_s)
    if recorded is not None and recorded < config.duration_s:
        config = dataclasses.replace(config, duration_s=recorded)
    return config


def recorded_duration_s(recording: Recording, period_s: float) -> float | None:
    """[s] how long the recorded session ran: its summary's `sim_time_s` (a run stopped by a
    signal ends before its scenario's duration), else, for a recording cut short or made by hand,
    the end of its last recorded input; None when it holds neither."""
    session = (recording.summary or {}).get("session")
    if isinstance(session, dict):
        t = session.get("sim_time_s")
        if isinstance(t, int | float) and not isinstance(t, bool) and t > 0:
            return float(t)
    ends = [(tick + 1) * period_s for tick, _ in recording.skeletons[-1:]]
    ends += [(tick + 1) * period_s for tick in recording.depth_ticks[-1:]]
    if recording.audio is not None and len(recording.audio.chunk_t):
        ends.append(float(recording.audio.chunk_t[-1]) + CHUNK_S)
    ends += [entry.t + period_s for entry in recording.timeline[-1:]]
    return max(ends) if ends else None


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "replay",
        help="replay a recorded session (skeleton, audio, depth) through perception and decisions",
        description=(
            "Replay a recording (a folder written by `collab run --record DIR`, or made by hand: "
            "docs/recording-format.md): its skeletons, audio and depth frames go through the "
            "same perception, fusion and mode machine; the robot is simulated again. The "
            "replay's timeline is compared with the recorded one."
        ),
    )
    parser.add_argument("directory", type=Path, metavar="DIR", help="the recording's folder")
    add_output_arguments(parser)
    parser.set_defaults(handler=_replay)


def _replay(args: argparse.Namespace) -> int:
    from collab.progress import ProgressBar
    from collab.recording import Recording, RecordingWarning, compare_timelines, load_timeline
    from collab.session import build_simulated_session
    from collab.stopping import exit_code, stop_on_signals

    if args.record is not None and args.record.resolve() == args.directory.resolve():
        raise CollabError("--record DIR must not be the recording being replayed")
    with warnings.catch_warnings():  # printed below, once, as the command line's own
        warnings.simplefilter("ignore", RecordingWarning)
        recording = Recording.open(args.directory)
    config = replay_config(recording)
    ran_s = float(recording.config.get("duration_s", config.duration_s))  # (config: as recorded)
    full = [f for f in config.faults if f.sensor == "logger" and f.at_s < ran_s]
    if full and not recording.complete:  # the fault dropped the recorder (and every logger)
        raise CollabError(
            f"{args.directory}: its scenario scripts a logger fault at {full[0].at_s:g} s, which "
            "dropped the recorder: the recording is incomplete, and a replay's recorder would be "
            "dropped at the same time, leaving nothing to compare; it cannot be replayed"
        )
    for warning in recording.warnings:
        print(f"collab: warning: {warning}", file=sys.stderr)  # each names its file
    with tempfile.TemporaryDirectory(prefix="collab-replay-") as scratch:
        if args.record is None:  # the replay's own timeline, to compare
            args = argparse.Namespace(**{**vars(args), "record": Path(scratch) / "replay"})
            shown = None
        else:
            shown = args.record
        logger = open_loggers(args, config)
        try:
            session = build_simulated_session(config, logger=logger, replay=recording)
        except CollabError as exc:  # what the recorded scenario names: say which file
            raise CollabError(f"{recording.directory / 'session.toml'}: {exc}") from exc
        label = f"replay {config.name} {config.duration_s:g} s"
        with stop_on_signals(session) as received:
            summary = session.run(progress=None if args.quiet else ProgressBar(label))
        source = session.source  # the ReplaySource, perhaps inside the scripted faults'
        while not hasattr(source, "unreadable") and hasattr(source, "inner"):
            source = source.inner
        unreadable = getattr(source, "unreadable", [])
        for reason in unreadable[:5]:
            print(f"collab: warning: a depth frame was unreadable, replayed as none: {reason}",
                  file=sys.stderr)  # fmt: skip
        if len(unreadable) > 5:
            print(f"collab: warning: {len(unreadable) - 5} more depth frames unreadable",
                  file=sys.stderr)  # fmt: skip
        report(
            argparse.Namespace(**{**vars(args), "record": shown}),
            f"replay of {args.directory}",
            summary.to_json_dict(),
        )
        written = args.record / "timeline.csv"  # only once there is an entry to write
        replayed = load_timeline(written) if written.exists() else ()
    if received:
        print(f"collab: stopped by {received[0].name}: no comparison", file=sys.stderr)
        return exit_code(received)
    if not recording.timeline:
        print(f"the recording holds no timeline to compare with ({len(replayed)} entries replayed)")
        return 0
    differences = compare_timelines(recording.timeline, replayed, kinds=COMPARED_KINDS)
    if not differences:
        print(f"timeline reproduced: {len(replayed)} entries, identical to the recording's")
        return 0
    print(f"timeline differs from the recording's in {len(differences)} entries; the first:")
    for difference in differences[:5]:
        print(f"  recorded: {difference.expected}\n  replayed: {difference.actual}")
    made = " ".join(str(recording.info.get(k, "")) for k in ("software", "created")).strip()
    print(
        f"(recorded by {made or 'an unknown version'}: a change to the simulation, perception "
        "or the decisions since then also makes a replay differ)"
    )
    return 1
