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
from pathlib import Path
from typing import TYPE_CHECKING

from collab.outputs import add_output_arguments, open_loggers, report
from perception.errors import CollabError

if TYPE_CHECKING:
    from collab.config import SessionConfig
    from collab.recording import Recording

#: What a replay must reproduce; `task` lines (the robot's own cycle) come along but any
#: difference in them is a difference in the robot's motion, which the others would show too.
COMPARED_KINDS = None  # every kind


def replay_config(recording: Recording) -> SessionConfig:
    """The session config a recording was made with, its files found in the recording."""
    from collab.config import SessionConfig, from_mapping
    from collab.recorder import TRACK_FILE

    where = str(recording.directory / "session.toml")
    config = from_mapping(SessionConfig, recording.config, where=where)
    if config.human.track:
        track = recording.directory / TRACK_FILE
        if not track.is_file():
            raise CollabError(
                f"{where}: the person follows the track {config.human.track!r} but the "
                f"recording has no {TRACK_FILE}"
            )
        human = dataclasses.replace(config.human, track=str(track))
        config = dataclasses.replace(config, human=human)
    return config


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
    from collab.recording import Recording, compare_timelines, load_timeline
    from collab.session import build_simulated_session

    if args.record is not None and args.record.resolve() == args.directory.resolve():
        raise CollabError("--record DIR must not be the recording being replayed")
    recording = Recording.open(args.directory)
    for warning in recording.warnings:
        print(f"collab: warning: {args.directory}: {warning}", file=sys.stderr)
    config = replay_config(recording)
    with tempfile.TemporaryDirectory(prefix="collab-replay-") as scratch:
        if args.record is None:  # the replay's own timeline, to compare
            args = argparse.Namespace(**{**vars(args), "record": Path(scratch) / "replay"})
            shown = None
        else:
            shown = args.record
        session = build_simulated_session(
            config, logger=open_loggers(args, config), replay=recording
        )
        label = f"replay {config.name} {config.duration_s:g} s"
        summary = session.run(progress=None if args.quiet else ProgressBar(label))
        report(
            argparse.Namespace(**{**vars(args), "record": shown}),
            f"replay of {args.directory}",
            summary.to_json_dict(),
        )
        replayed = load_timeline(args.record / "timeline.csv")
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
    return 1
