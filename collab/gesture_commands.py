"""`collab gestures enrol NAME FILES...`: enrol a custom gesture into a template file."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from perception.errors import CollabError

if TYPE_CHECKING:
    from perception.skeleton import SkeletonTrack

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
            "see docs/gestures.md). A recording's folder, or the skeleton.csv in one, is put "
            "in the world frame by the recording's camera pose. An existing file keeps its "
            "other gestures; NAME is replaced."
        ),
    )
    enrol.add_argument("name", metavar="NAME", help="the gesture's name (not a built-in's)")
    enrol.add_argument(
        "files", nargs="+", type=Path, metavar="FILES", help="example files or recording folders"
    )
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
        help="the files' frame: the Kinect's skeleton space, y up (default: kinect), or already "
        "z up; not used for a recording's skeleton.csv, which its camera pose puts in W",
    )
    enrol.set_defaults(handler=run_enrol)


def _example_track(given: Path, frame: str) -> tuple[Path, SkeletonTrack]:
    """The example's file and its track, z up: a recording's skeleton.csv (or its folder) put
    in W by the recording's camera pose, another file by --frame. Refused when its hips-to-head
    line is not within 45 deg of up in that frame (a file in the other frame than --frame says,
    which would enrol a gesture of arms lying sideways)."""
    import numpy as np

    from collab.recording_reader import read_recording_camera
    from perception.skeleton import Joint, T_camera_kinect, T_zup_kinect, read_skeleton_csv

    path = given / "skeleton.csv" if given.is_dir() else given
    track = read_skeleton_csv(path)
    camera = None
    if path.name == "skeleton.csv" and (path.parent / "session.toml").is_file():
        camera = read_recording_camera(path.parent)
    if camera is not None:
        track = track.transformed(camera.T_world_camera @ T_camera_kinect, "world")
        how = "put in W by its recording's camera pose"
    elif frame == "kinect":
        track = track.transformed(T_zup_kinect, "zup")
        how = "read as --frame kinect (y up)"
    else:
        how = "read as --frame zup"
    seen = track.tracked
    if seen.any():
        spine = track.positions[seen, Joint.HEAD] - track.positions[seen, Joint.HIP_CENTER]
        length = np.maximum(np.linalg.norm(spine, axis=1), 1e-9)
        upright = float(np.median(spine[:, 2] / length))  # cos of the angle from up
        lean = float(np.degrees(np.arccos(np.clip(upright, -1.0, 1.0))))
        if lean > 45.0:
            raise CollabError(
                f"{path}: {how}, the body is not upright (hips to head {lean:.0f} deg from "
                "up): is the file in the other frame? (--frame kinect: the Kinect's skeleton "
                "space, y up; --frame zup: z up)"
            )
        if lean > 20.0:  # a tilted camera; or a recording's skeletons copied out of it
            print(
                f"collab: warning: {path}: {how}, the body leans {lean:.0f} deg from up (a "
                "tilted camera?); a recording's skeleton.csv copied out of its folder has lost "
                "the camera pose that puts it upright: give the recording's folder",
                file=sys.stderr,
            )
    return path, track


def run_enrol(args: argparse.Namespace) -> int:
    from perception.gesture_templates import (
        example_from_track,
        read_templates,
        template_from_examples,
        write_templates,
    )
    from perception.gestures import BUILT_IN

    if not re.fullmatch(r"[a-z][a-z0-9_]*", args.name):
        raise CollabError(
            f"gesture name {args.name!r}: lower-case letters, digits and _, starting with a "
            "letter (e.g. circle, wave_twice): collab gestures enrol NAME FILES..."
        )
    if args.name in BUILT_IN:
        raise CollabError(f"{args.name!r} is a built-in gesture; built-in: {', '.join(BUILT_IN)}")
    if len(args.files) < 3:
        raise CollabError(f"enrolling {args.name!r} needs at least 3 example files")
    resolved = [f.resolve() for f in args.files]
    twice = [f for i, f in enumerate(args.files) if resolved[i] in resolved[:i]]
    if twice:
        raise CollabError(
            f"{twice[0]} is given twice: enrolling needs different performances (the threshold "
            "comes from how far they are apart)"
        )
    if args.out.parent and not args.out.parent.exists():
        raise CollabError(f"--out {args.out}: folder {args.out.parent} does not exist")
    kept = read_templates(args.out) if args.out.exists() else ()
    examples = []
    for given in args.files:
        path, track = _example_track(given, args.frame)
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
