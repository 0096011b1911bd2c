"""Rerun logging of skeletons, gesture events and the pointing ray, read back from a real .rrd."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
from rerun.chunk import RrdReader

from collab.sim.gesture_generator import generate
from collab.viz import log_gesture_event, log_skeleton
from perception.gestures import GestureEvent, GestureRecognizer
from perception.skeleton import BONES


def test_skeleton_events_and_pointing_are_in_the_recording(tmp_path: Path) -> None:
    sequence = generate("point", rng=np.random.default_rng(3), dropout_rate=1.0)
    path = tmp_path / "g.rrd"
    rec = rr.RecordingStream("collab-test")
    rec.save(str(path))
    recognizer = GestureRecognizer()
    events: list[GestureEvent] = []
    for i in range(len(sequence.track)):
        skeleton = sequence.track[i]
        rec.set_time("time", duration=skeleton.t)
        log_skeleton(rec, skeleton)
        for event in recognizer.update(skeleton):
            log_gesture_event(rec, event)
            events.append(event)
    rec.flush()
    rec.disconnect()
    assert [e.gesture for e in events] == ["point"]

    rows: dict[str, int] = {}
    texts: list[str] = []
    bones_per_row: list[int] = []
    for chunk in RrdReader(str(path)).stream():
        if chunk.is_static:
            continue
        rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
        batch = chunk.to_record_batch()
        if chunk.entity_path == "/events":
            for row in batch.column("TextLog:text").to_pylist():
                texts.extend(row)
        if chunk.entity_path == "/world/human/bones":
            bones_per_row += [len(r) for r in batch.column("LineStrips3D:strips").to_pylist()]
    tracked = int(sequence.track.tracked.sum())
    assert rows["/world/human/joints"] == tracked
    assert rows["/world/human/bones"] == tracked
    assert set(bones_per_row) == {len(BONES)}
    assert rows["/world/targets/point/ray"] == 1 and rows["/world/targets/point/target"] == 1
    assert len(texts) == 1 and texts[0].startswith("gesture point at")
    assert "target (" in texts[0]
