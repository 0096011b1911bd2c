"""`collab eval gestures`: the recognizer over labelled Kinect recordings (MSRC-12 layout)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from collab.arguments import seconds
from perception.errors import CollabError

NAME = "gestures"
HELP = (
    "Run the gesture recognizer over Kinect skeleton CSVs with their .tagstream labels and score "
    "it: per class precision, recall, F1 and latency, false triggers per minute, frames/s."
)
DEFAULT_MAP = "G1=start,G9=stop"
DEFAULT_TOLERANCE_S = 0.5  # [s]
_CSV_SUFFIXES = (".csv", ".csv.gz")
_TAG_SUFFIXES = (".tagstream", ".tagstream.gz")


@dataclass(frozen=True, kw_only=True)
class Recording:
    """One recording: its skeleton CSV and its labels."""

    csv: Path
    tagstream: Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "paths",
        nargs="+",
        type=Path,
        metavar="PATH",
        help="skeleton CSVs (.csv or .csv.gz, each with its .tagstream beside it) or folders",
    )
    parser.add_argument(
        "--map",
        action="append",
        metavar="G1=start,...",
        help="labels scored as recognizer classes, comma-separated or one --map each; other "
        f"labels are negatives ({DEFAULT_MAP})",
    )
    parser.add_argument(
        "--tolerance-s",
        type=seconds,
        default=DEFAULT_TOLERANCE_S,
        metavar="S",
        help=f"a detection matches an action point within this [s] ({DEFAULT_TOLERANCE_S})",
    )
    parser.add_argument(
        "--templates",
        type=Path,
        metavar="FILE",
        help="custom gestures (collab gestures enrol) recognised too; map labels to them",
    )
    parser.add_argument("--json", action="store_true", help="print the results as JSON")


def parse_map(text: str, valid: Sequence[str]) -> dict[str, str]:
    """`G1=start,G9=stop` -> {"G1": "start", "G9": "stop"}, classes checked against `valid`;
    a label given twice is an error."""
    mapping: dict[str, str] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        label, sep, name = (s.strip() for s in item.partition("="))
        if not sep or not label or not name:
            raise CollabError(f"--map {text!r}: {item!r} is not LABEL=CLASS (e.g. G1=start)")
        if name not in valid:
            raise CollabError(f"--map: class {name!r} is not a gesture; valid: {', '.join(valid)}")
        if label in mapping:
            raise CollabError(
                f"--map: label {label!r} is mapped twice ({mapping[label]}, {name}); one class "
                "a label"
            )
        mapping[label] = name
    if not mapping:
        raise CollabError(f"--map {text!r}: no LABEL=CLASS pairs (e.g. {DEFAULT_MAP})")
    return mapping


def find_sequences(paths: Sequence[Path]) -> list[Recording]:
    """The skeleton CSVs named or inside the folders named, each with its tagstream."""
    csvs: list[Path] = []
    for path in paths:
        if path.is_dir():
            csvs.extend(sorted(p for p in path.iterdir() if p.name.endswith(_CSV_SUFFIXES)))
        elif path.is_file():
            if not path.name.endswith(_CSV_SUFFIXES):
                raise CollabError(f"{path}: not a skeleton CSV (.csv or .csv.gz)")
            csvs.append(path)
        else:
            raise CollabError(f"{path}: no such file or folder")
    if not csvs:
        raise CollabError(f"no skeleton CSVs (.csv, .csv.gz) in {', '.join(map(str, paths))}")
    found = []
    for csv in dict.fromkeys(csvs):
        stem = csv.name.removesuffix(".gz").removesuffix(".csv")
        tags = [csv.with_name(stem + suffix) for suffix in _TAG_SUFFIXES]
        tag = next((t for t in tags if t.is_file()), None)
        if tag is None:
            raise CollabError(f"{csv}: no labels beside it ({tags[0].name} or {tags[1].name})")
        found.append(Recording(csv=csv, tagstream=tag))
    return found


def evaluate(
    sequences: Sequence[Recording],
    *,
    class_map: Mapping[str, str],
    tolerance_s: float,
    config: Any = None,
    templates: Sequence[Any] = (),
) -> dict[str, Any]:
    """Run a fresh recognizer over each sequence and score it; the JSON-ready results."""
    import time

    from collab.evals.gesture_matching import Score, score_sequence
    from perception.gestures import GestureRecognizer
    from perception.skeleton import T_zup_kinect, read_skeleton_csv, read_tagstream

    total = Score()
    frames = 0
    busy_s = 0.0  # [s] spent in recognizer.update
    seen: set[str] = set()  # the labels the tagstreams hold
    for sequence in sequences:
        track = read_skeleton_csv(sequence.csv).transformed(T_zup_kinect, "zup")
        labels = [(tag.t, tag.gesture) for tag in read_tagstream(sequence.tagstream)]
        seen.update(label for _, label in labels)
        skeletons = [track[i] for i in range(len(track))]
        recognizer = GestureRecognizer(config, templates=templates)
        detections = []
        start = time.perf_counter()
        for skeleton in skeletons:
            for event in recognizer.update(skeleton):
                detections.append((skeleton.t, event.gesture))
        busy_s += time.perf_counter() - start
        frames += len(skeletons)
        total = total + score_sequence(
            labels=labels,
            detections=detections,
            class_map=class_map,
            span_s=(float(track.t[0]), float(track.t[-1])),
            tolerance_s=tolerance_s,
        )
    return {
        "labels_not_found": sorted(set(class_map) - seen),  # mapped, in no tagstream
        "classes": {
            name: {
                "precision": counts.precision,
                "recall": counts.recall,
                "f1": counts.f1,
                "latency_ms_median": counts.latency_ms_median,
                "true_positives": counts.true_positives,
                "false_positives": counts.false_positives,
                "false_negatives": counts.false_negatives,
            }
            for name, counts in total.classes.items()
        },
        "false_triggers_per_min": total.false_triggers_per_min,
        "false_triggers": total.false_triggers,
        "negative_minutes": total.negative_s / 60.0,
        "sequences": len(sequences),
        "frames": frames,
        "frames_per_s": frames / busy_s if busy_s > 0 else None,
        "map": dict(class_map),
        "tolerance_s": tolerance_s,
    }


def format_table(results: Mapping[str, Any]) -> str:
    def number(value: float | None, spec: str) -> str:
        return "-" if value is None else format(value, spec)

    lines = [
        f"{'class':<10} {'precision':>9} {'recall':>7} {'F1':>6} {'latency ms':>10} "
        f"{'TP':>5} {'FP':>5} {'FN':>5}"
    ]
    for name, c in results["classes"].items():
        lines.append(
            f"{name:<10} {number(c['precision'], '.3f'):>9} {number(c['recall'], '.3f'):>7} "
            f"{number(c['f1'], '.3f'):>6} {number(c['latency_ms_median'], '+.0f'):>10} "
            f"{c['true_positives']:>5} {c['false_positives']:>5} {c['false_negatives']:>5}"
        )
    lines.append(
        f"false triggers: {results['false_triggers']} in {results['negative_minutes']:.1f} min "
        f"of other gestures ({number(results['false_triggers_per_min'], '.2f')} per min)"
    )
    lines.append(
        f"{results['sequences']} sequences, {results['frames']} frames, "
        f"{number(results['frames_per_s'], '.0f')} frames/s"
    )
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from perception.gestures import BUILT_IN

    templates: tuple[Any, ...] = ()
    if args.templates is not None:
        from perception.gesture_templates import read_templates

        templates = tuple(read_templates(args.templates))
    text = ",".join(args.map) if args.map else DEFAULT_MAP
    class_map = parse_map(text, (*BUILT_IN, *(t.name for t in templates)))
    results = evaluate(
        find_sequences(args.paths),
        class_map=class_map,
        tolerance_s=args.tolerance_s,
        templates=templates,
    )
    for label in results["labels_not_found"] if args.map else ():  # a typo: every detection FP
        print(
            f"collab: warning: --map label {label!r} is in none of the tagstreams "
            "(labels are case-sensitive: G1, G9, ...)",
            file=sys.stderr,
        )
    print(json.dumps(results, indent=2) if args.json else format_table(results))
    return 0
