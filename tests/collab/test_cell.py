"""The simulated cell end to end: the person, the camera, contact and ground truth together."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from collab.config import load_session_config
from collab.session import NullLogger, Session, TickRecord, build_simulated_session
from collab.sim.scene import PERSON, ROBOT
from tests.collab.test_contact_physics import coal_capsule_distance


class Keep(NullLogger):
    """Keeps what the tests look at from a run: a few frames and the truth at every tick."""

    def __init__(self) -> None:
        self.frames: dict[int, np.ndarray] = {}
        self.skeletons = 0
        self.tracked = 0
        self.tracked_while_reaching: list[bool] = []
        self.checked: list[tuple[float, float]] = []  # (truth's distance, coal's), every 0.5 s
        self.external: list[float] = []
        self.session: Session | None = None

    def begin(self, session: Session) -> None:
        self.session = session

    def log_tick(self, record: TickRecord) -> None:
        obs = record.observation
        if obs.depth is not None and record.tick % 3000 == 0:
            assert self.session is not None and self.session.cell is not None
            self.frames[record.tick] = self.session.cell.camera.labels.copy()  # type: ignore[union-attr]
        if obs.skeleton is not None:
            self.skeletons += 1
            self.tracked += obs.skeleton.tracked
            if 5.0 < record.t < 11.0:  # standing at the table, reaching
                self.tracked_while_reaching.append(obs.skeleton.tracked)
        truth = record.truth
        assert truth is not None and self.session is not None and self.session.cell is not None
        self.external.append(float(np.abs(self.session.cell.arm.tau_external).max()))
        if record.tick % 500 == 0 and truth.person_capsules is not None:
            robot = self.session.cell.arm.model.capsules_world(obs.joints.q)
            rows = np.concatenate([robot.a, robot.b, robot.radius[:, None]], axis=1)
            expected = min(coal_capsule_distance(r, b) for r in rows for b in truth.person_capsules)
            self.checked.append((truth.distance_m, expected))


@pytest.fixture(scope="module")
def default_run() -> tuple[dict, Keep, Session]:
    """The default scenario without avoidance: the cell as it is, person and robot meeting."""
    keep = Keep()
    base = load_session_config("coexistence")
    config = dataclasses.replace(base, avoidance=dataclasses.replace(base.avoidance, method="none"))
    session = build_simulated_session(config, logger=keep)
    return session.run().to_json_dict(), keep, session


def test_without_avoidance_the_person_and_the_robot_collide(
    default_run: tuple[dict, Keep, Session],
) -> None:
    summary, keep, _ = default_run
    assert summary["min_true_distance_m"] == 0.0
    assert summary["collisions"] > 50
    assert summary["contact_time_s"] == pytest.approx(summary["collisions"] * 0.001)
    assert max(keep.external) > 1.0  # [Nm] the body really pushed the arm


def test_the_camera_gives_30_frames_a_second_and_sees_robot_and_person(
    default_run: tuple[dict, Keep, Session],
) -> None:
    summary, keep, _ = default_run
    assert summary["depth_frames"] == 600
    assert all(np.count_nonzero(labels == ROBOT) > 2000 for labels in keep.frames.values())
    assert any(np.count_nonzero(labels == PERSON) > 5000 for labels in keep.frames.values())


def test_the_tracker_follows_the_person_in_view(default_run: tuple[dict, Keep, Session]) -> None:
    _, keep, _ = default_run
    assert keep.skeletons == 600
    assert 0.3 < keep.tracked / keep.skeletons < 1.0  # out of view while walking in and out
    assert np.mean(keep.tracked_while_reaching) > 0.9  # short dropouts only


def test_true_distances_agree_with_coal(default_run: tuple[dict, Keep, Session]) -> None:
    _, keep, _ = default_run
    assert len(keep.checked) >= 10
    for truth, expected in keep.checked:
        if expected > 0:  # coal measures overlaps its own way
            assert truth == pytest.approx(expected, abs=1e-6)
        else:
            assert truth <= 1e-9


def test_the_same_seed_gives_the_same_run_with_a_person() -> None:
    config = dataclasses.replace(load_session_config("coexistence"), duration_s=9.0)
    a = build_simulated_session(config).run().to_json_dict()
    b = build_simulated_session(config).run().to_json_dict()
    for key in ("wall_time_s", "real_time_factor"):
        a.pop(key), b.pop(key)
    assert a == b
