"""Tick times: exact count, mean and max, percentiles within a bin (2 %), in constant memory."""

from __future__ import annotations

import numpy as np
import pytest

from collab.tick_times import TickTimes


def test_the_statistics_agree_with_numpy_on_the_same_ticks() -> None:
    rng = np.random.default_rng(3)
    sensors = rng.lognormal(np.log(1e-4), 0.5, 20_000)  # [s]
    session = rng.lognormal(np.log(3e-4), 1.0, 20_000)
    arm = rng.lognormal(np.log(8e-5), 0.3, 20_000)
    frames = rng.random(20_000) < 0.03
    times = TickTimes()
    for a, b, c, f in zip(sensors, session, arm, frames, strict=True):
        times.add(a, b, c, frame=bool(f))
    tick = sensors + session + arm
    for phase, values in (
        ("sensors", sensors), ("session", session), ("arm", arm), ("tick", tick),
        ("tick_without_frame", tick[~frames]),
    ):  # fmt: skip
        stats = times.stats(phase, budget_s=1e-3)
        assert stats.count == len(values)
        assert stats.mean_s == pytest.approx(values.mean(), rel=1e-9)
        assert stats.max_s == values.max()
        assert stats.p99_s == pytest.approx(np.percentile(values, 99), rel=0.021)
        assert stats.over_s == pytest.approx(np.mean(values > 1e-3), abs=0.01)


def test_no_ticks_no_statistics() -> None:
    stats = TickTimes().stats("tick", budget_s=1e-3)
    assert stats.count == 0 and stats.mean_s == 0.0
