"""The contactless goal and the person in Rerun, read back from a real .rrd of the handover."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from collab.cli import main
from perception.skeleton import BONES


@pytest.fixture(scope="module")
def handover_rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The handover scenario's first 10 s."""
    path = tmp_path_factory.mktemp("handover") / "h.rrd"
    assert main(["run", "handover", "--duration", "10", "--save", str(path), "--quiet"]) == 0
    return path


def test_the_contactless_goal_is_logged_when_it_changes(handover_rrd: Path) -> None:
    """Collaboration starts at 5.3 s (the tool goes to the ready pose), the person points at
    8.1 s (the tool goes above the target)."""
    path = handover_rrd
    labels: list[str] = []
    positions: list[list[float]] = []
    for chunk in RrdReader(str(path)).stream():
        if chunk.entity_path == "/world/contactless/goal" and not chunk.is_static:
            batch = chunk.to_record_batch()
            for row in batch.column("Points3D:labels").to_pylist():
                labels.extend(row or [])
            for row in batch.column("Points3D:positions").to_pylist():
                positions.extend(row or [])
    assert labels == ["going", "going"]  # logged on change only, not every scene frame
    ready, hover = np.array(positions)
    np.testing.assert_allclose(ready, (0.45, 0.0, 0.4), atol=0.01)
    assert hover[2] == np.float32(0.15)  # hover_m above the table, over the pointed target
    assert np.linalg.norm(hover[:2] - (0.45, 0.3)) < 0.1


def test_the_person_is_logged_at_the_scene_rate(handover_rrd: Path) -> None:
    """Body and skeleton come as batches of rows, each row at its own time: the body every
    scene frame (20 Hz), the 30 Hz skeleton every other frame (the scene rate is enough)."""
    times: dict[str, list[float]] = {}
    bones: list[int] = []
    joints: list[int] = []
    for chunk in RrdReader(str(handover_rrd)).stream():
        if chunk.is_static or not chunk.entity_path.startswith("/world/person/"):
            continue
        batch = chunk.to_record_batch()
        seconds = [ns * 1e-9 for ns in batch.column("time").cast(pa.int64()).to_pylist()]
        times.setdefault(chunk.entity_path, []).extend(seconds)
        if chunk.entity_path == "/world/person/skeleton/bones":
            bones += [len(row) for row in batch.column("LineStrips3D:strips").to_pylist()]
        if chunk.entity_path == "/world/person/skeleton/joints":
            joints += [len(row) for row in batch.column("Points3D:positions").to_pylist()]
    body = np.array(times["/world/person/body"])
    np.testing.assert_allclose(np.diff(body), 0.05, atol=1e-9)  # every 50 ticks of 1 ms
    skeleton = np.array(times["/world/person/skeleton/joints"])
    assert np.all(np.diff(skeleton) > 0.05 - 1e-9)
    assert np.all(np.diff(skeleton) < 0.07 + 1e-9)  # two frames of 1/30 s
    assert len(skeleton) > 100  # tracked for most of the 10 s, not a row lost in the batches
    assert len(skeleton) == pytest.approx((skeleton[-1] - skeleton[0]) * 15 + 1, abs=2)
    assert times["/world/person/skeleton/bones"] == times["/world/person/skeleton/joints"]
    assert set(bones) == {len(BONES)} and set(joints) == {20}
