"""Gesture recognition speed: the DTW kernel (numba vs plain) and the recognizer per frame.

Run on one core: `taskset -c 0 .venv/bin/python bench/gestures.py`. Data are generated, so the
benchmark needs nothing beside the project.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from collab.sim.gesture_generator import DISTRACTORS, GESTURES, generate
from perception.gesture_dtw import dtw_step, dtw_step_reference, start_column
from perception.gesture_templates import GestureTemplate, enrol
from perception.gestures import GestureRecognizer


def per_call_us(step: Callable[[], object], calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        step()
    return 1e6 * (time.perf_counter() - start) / calls


def main() -> None:
    argparse.ArgumentParser(description=__doc__).parse_args()  # --help, and no stray arguments
    rng = np.random.default_rng(0)
    template = rng.normal(size=(60, 8))
    x = rng.normal(size=8)
    column, out = start_column(60), np.empty(61)
    dtw_step(column, x, template, out)  # compile outside the timing
    fast = per_call_us(lambda: dtw_step(column, x, template, out), 20000)
    plain = per_call_us(lambda: dtw_step_reference(column, x, template), 2000)
    print("DTW column, 60-frame template x 8 features")
    print(f"{'implementation':<16} {'us/frame':>9}")
    print(f"{'numba':<16} {fast:>9.2f}")
    print(f"{'plain numpy':<16} {plain:>9.2f}   ({plain / fast:.0f}x slower)")

    tracks = [generate(kind, rng=rng).track for kind in GESTURES + DISTRACTORS for _ in range(3)]
    skeletons = [track[i] for track in tracks for i in range(len(track))]
    examples = [generate("circle", rng=rng).track for _ in range(3)]
    circle = enrol("circle", examples)
    print(f"\nrecognizer over {len(skeletons)} generated frames")
    print(f"{'gestures':<32} {'frames/s':>9}")
    for label, templates in (
        ("5 built-ins", ()),
        ("5 built-ins + 1 template", (circle,)),
        ("5 built-ins + 5 templates", tuple(_renamed(circle, k) for k in range(5))),
    ):
        recognizer = GestureRecognizer(templates=templates)
        start = time.perf_counter()
        for skeleton in skeletons:
            recognizer.update(skeleton)
        rate = len(skeletons) / (time.perf_counter() - start)
        print(f"{label:<32} {rate:>9.0f}")


def _renamed(template: GestureTemplate, k: int) -> GestureTemplate:
    return GestureTemplate(
        name=f"{template.name}{k}", examples=template.examples, threshold=template.threshold
    )


if __name__ == "__main__":
    main()
