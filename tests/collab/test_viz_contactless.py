"""The contactless goal in Rerun: where the tool is being taken, read back from a real .rrd."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rerun.chunk import RrdReader

from collab.cli import main


def test_the_contactless_goal_is_logged_when_it_changes(tmp_path: Path) -> None:
    """The handover scenario's first 10 s: collaboration starts at 5.3 s (the tool goes to the
    ready pose), the person points at 8.1 s (the tool goes above the target)."""
    path = tmp_path / "h.rrd"
    assert main(["run", "handover", "--duration", "10", "--save", str(path), "--quiet"]) == 0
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
