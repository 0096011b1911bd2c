"""`collab gestures enrol NAME FILES...`: enrol a custom gesture into a template file."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from perception.errors import CollabError

DEFAULT_TEMPLATES = Path("gestures.json")


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    gestures = subparsers.add_parser(
        "gestures",
        help="custom gestures: enrol one from examples",
        description="Custom gestures, recognised beside the built-ins by template matching.",
    )
    actions = gestures.add_subparsers(dest="action", metavar="ACTION", required=True)
    enrol = actions.add_parser(
        "enrol",
        help="enrol a gesture from three or more example recordings",
        description=(
            "Enrol gesture NAME from skeleton CSVs (Kinect CSV or the project's skeleton.csv, "
            ".gz or plain), each holding one performance of it, into a template file (JSON, "
            "see docs/gestures.md). An existing file keeps its other gestures; NAME is replaced."
        ),
    )
    enrol.add_argument("name", metavar="NAME", help="the gesture's name (not a built-in's)")
    enrol.add_argument("files", nargs="+", type=Path, metavar="FILES", help="example recordings")
    enrol.add_argument(
        "--out",
        type=Path,
        default=DEFAULT_TEMPLATES,
        metavar="FILE.json",
        help=f"the template file to write or update ({DEFAULT_TEMPLATES})",
    )
    enrol.add_argument(
        "--frame",
        choices=("kinect", "zup"),
        default="kinect",
        help="the files' frame: the Kinect's skeleton space (y up) or already z-up (kinect)",
    )
    enrol.set_defaults(handler=run_enrol)


def run_enrol(args: argparse.Namespace) -> int:
    from perception.gesture_templates import (
        example_from_track,
        read_templates,
        template_from_examples,
        write_templates,
    )
    from perception.gestures import BUILT_IN
    from perception.skeleton import T_zup_kinect, read_skeleton_csv

    if not re.fullmatch(r"[a-z][a-z0-9_]*", args.name):
        raise CollabError(
            f"gesture name {args.name!r}: lower-case letters, digits and _, starting with a "
            "letter (e.g. circle, wave_twice): collab gestures enrol NAME FILES..."
        )
    if args.name in BUILT_IN:
        raise CollabError(f"{args.name!r} is a built-in gesture; built-in: {', '.join(BUILT_IN)}")
    if len(args.files) < 3:
        raise CollabError(f"enrolling {args.name!r} needs at least 3 example files")
    if args.out.parent and not args.out.parent.exists():
        raise CollabError(f"--out {args.out}: folder {args.out.parent} does not exist")
    kept = read_templates(args.out) if args.out.exists() else ()
    examples = []
    for path in args.files:
        track = read_skeleton_csv(path)
        if args.frame == "kinect":
            track = track.transformed(T_zup_kinect, "zup")
        try:
            examples.append(example_from_track(track))
        except ValueError as exc:
            raise CollabError(f"{path}: not a usable example: {exc}") from exc
    try:
        template = template_from_examples(args.name, examples)
    except ValueError as exc:  # examples in the order of the files given
        files = ", ".join(str(f) for f in args.files)
        raise CollabError(f"enrolling {args.name!r} from {files}: {exc}") from exc
    others = tuple(t for t in kept if t.name != args.name)
    write_templates(args.out, (*others, template))
    frames = ", ".join(str(len(e)) for e in template.examples)
    print(
        f"{args.name}: {len(template.examples)} examples ({frames} frames), "
        f"threshold {template.threshold:.3f}; written to {args.out}"
    )
    return 0
