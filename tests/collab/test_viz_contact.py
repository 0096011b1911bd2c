"""Contact logging: residuals with thresholds, force arrows and events, read back from a .rrd."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
from rerun.chunk import RrdReader

from collab.sim.truth import ContactTruth
from collab.viz import (
    CONTACT_ARROW_M_PER_N,
    log_contact,
    log_contact_event,
    log_contact_series,
)
from perception.contact import ContactPercept

JOINTS = tuple(f"joint_{i}" for i in range(1, 8))
THRESHOLDS = (0.8, 3.0, 1.1, 1.1, 0.22, 0.12, 0.18)
POINT = np.array([0.5, 0.1, 0.4])
FORCE = np.array([0.0, 10.0, -5.0])


def columns(path: Path) -> dict[str, dict[str, list[Any]]]:
    """entity -> component column -> values over all its non-static rows."""
    found: dict[str, dict[str, list[Any]]] = {}
    for chunk in RrdReader(str(path)).stream():
        if chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        entity = found.setdefault(chunk.entity_path, {})
        for name in batch.schema.names:
            if ":" not in name or name.startswith("rerun."):  # index and control columns
                continue
            entity.setdefault(name, []).extend(batch.column(name).to_pylist())
    return found


def test_the_contact_entities_are_in_the_recording(tmp_path: Path) -> None:
    path = tmp_path / "contact.rrd"
    rec = rr.RecordingStream("collab_test")
    rec.set_sinks(rr.FileSink(str(path)))
    log_contact_series(rec, JOINTS, THRESHOLDS)
    free = ContactPercept(residual=np.full(7, 0.1), detected=False)
    pushed = ContactPercept(
        residual=np.arange(7.0),
        detected=True,
        link="link_5",
        point=POINT,
        surface_link="link_5",
        point_source="given",
        force=FORCE,
        observable=True,
    )
    truth = ContactTruth(
        link="link_5", point_link_m=(0.0, 0.0, 0.3), point_world_m=POINT, force_world_n=FORCE
    )
    log_contact(rec, tick=0, t=0.0, percept=free, thresholds_nm=THRESHOLDS)
    log_contact(rec, tick=1, t=0.001, percept=pushed, thresholds_nm=THRESHOLDS, truths=(truth,))
    log_contact_event(rec, tick=1, t=0.001, percept=pushed)
    log_contact_event(rec, tick=2, t=0.002, percept=free)
    rec.flush()
    rec.disconnect()

    found = columns(path)
    residual = found["/plots/contact/residual"]["Scalars:scalars"]
    assert len(residual) == 2
    np.testing.assert_allclose(residual[1], np.arange(7.0))
    np.testing.assert_allclose(found["/plots/contact/threshold"]["Scalars:scalars"][0], THRESHOLDS)
    assert [row[0] for row in found["/plots/contact/detected"]["Scalars:scalars"]] == [0.0, 1.0]
    (arrow,) = [v for v in found["/world/contact/force"].get("Arrows3D:vectors", []) if v]
    np.testing.assert_allclose(arrow[0], CONTACT_ARROW_M_PER_N * FORCE)
    (origin,) = [v for v in found["/world/contact/force"].get("Arrows3D:origins", []) if v]
    np.testing.assert_allclose(np.add(origin[0], arrow[0]), POINT)  # the head at the point
    (true_arrow,) = [v for v in found["/world/contact/true_force"].get("Arrows3D:vectors", []) if v]
    np.testing.assert_allclose(true_arrow[0], CONTACT_ARROW_M_PER_N * FORCE)
    texts = [t for row in found["/events"]["TextLog:text"] for t in row]
    assert texts == ["contact detected on link_5, 11.2 N", "contact released"]


def session_columns(
    scenario: str, duration_s: float, path: Path
) -> dict[str, dict[str, list[Any]]]:
    from collab.config import load_session_config
    from collab.session import build_simulated_session
    from collab.viz import RerunLogger

    config = load_session_config(scenario).with_overrides(duration_s=duration_s)
    logger = RerunLogger(config=config.viz, control_period_s=config.period_s, save=path)
    build_simulated_session(config, logger=logger).run()
    return columns(path)


def test_the_session_plots_the_estimated_force_beside_the_true_one(tmp_path: Path) -> None:
    """Hand guiding: while a contact is detected, the estimate follows the simulator's force."""
    found = session_columns("hand_guiding", 9.0, tmp_path / "guiding.rrd")
    force = np.array(found["/plots/contact/force"]["Scalars:scalars"], dtype=float)
    assert len(force) == 900  # 9 s at the plot rate, 100 Hz
    both = np.isfinite(force[:, 0]) & (force[:, 1] > 0)
    assert both.sum() > 200  # seconds of guiding
    error = np.abs(force[both, 0] - force[both, 1]) / force[both, 1]
    assert np.median(error) < 0.3


def test_the_session_plots_when_the_collaborating_hand_is_left_out(tmp_path: Path) -> None:
    """Coexistence counts the whole person; from the start gesture on, the hand is left out."""
    found = session_columns("handover", 8.0, tmp_path / "handover.rrd")
    left_out = np.array(found["/plots/depth_space/hand_left_out"]["Scalars:scalars"])[:, 0]
    t = np.arange(len(left_out)) * 0.01
    assert np.all(left_out[t < 5.3] == 0.0)  # coexistence until 5.33 s
    assert np.mean(left_out[t > 5.5]) > 0.9
