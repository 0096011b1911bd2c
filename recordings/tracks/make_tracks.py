"""Make the skeleton tracks of `collab eval avoidance` (Kinect skeleton CSV, 81 columns).

Each track strings together gestures from the project's own generator (collab/sim), performed by
a person facing a virtual Kinect 2.5 m away: the files are in the Kinect's skeleton space (x the
sensor's left, y up, z away from it), as public gesture datasets publish them. Seeded: running
this again writes the same files.

    python recordings/tracks/make_tracks.py
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from collab.sim.gesture_body import Person
from collab.sim.gesture_generator import generate
from perception.skeleton import N_JOINTS

HERE = Path(__file__).resolve().parent
TRACKS = {
    "handovers": ("handover", "point", "handover", "reach_up", "handover"),
    "waving": ("wave", "start", "wave", "clap", "wave"),
}
SENSOR_DISTANCE_M = 2.5  # [m] in front of the person
SENSOR_HEIGHT_M = 0.9  # [m] above the person's hips
RATE_HZ = 30.0  # [Hz]


def kinect_rows(t: np.ndarray, positions: np.ndarray, tracked: np.ndarray) -> str:
    lines = []
    for ti, p, k in zip(t, positions, tracked, strict=True):
        if k:
            # the person faces -x, the sensor looks along +x: x_K = y, y_K = z, z_K = x + distance
            joints = np.stack(
                [
                    p[:, 1],
                    p[:, 2] - SENSOR_HEIGHT_M,
                    p[:, 0] + SENSOR_DISTANCE_M,
                    np.ones(N_JOINTS),
                ],
                1,
            )
        else:
            joints = np.zeros((N_JOINTS, 4))
        lines.append(" ".join([str(round(ti * 1e6)), *(f"{v:.4f}" for v in joints.ravel())]))
    return "\r\n".join(lines) + "\r\n"


def make(name: str, kinds: tuple[str, ...], seed: int) -> Path:
    rng = np.random.default_rng(seed)
    person = Person(height_m=1.75, position_m=(0.0, 0.0), yaw_rad=math.pi)
    times, frames, flags = [], [], []
    offset = 0.0
    for kind in kinds:
        g = generate(
            kind, rng=rng, person=person, lead_s=0.5, tail_s=0.5, noise_m=0.008, dropout_rate=0.1,
            table_height_m=-0.2, robot_position_m=(-0.6, 0.0, 0.1),
        )  # fmt: skip
        times.append(g.track.t + offset)
        frames.append(g.track.positions)
        flags.append(g.track.tracked)
        offset = float(times[-1][-1]) + 1.0 / RATE_HZ
    path = HERE / f"{name}.csv"
    path.write_text(
        kinect_rows(np.concatenate(times), np.concatenate(frames), np.concatenate(flags))
    )
    return path


def main() -> None:
    for i, (name, kinds) in enumerate(TRACKS.items()):
        path = make(name, kinds, seed=100 + i)
        print(path, f"{path.stat().st_size / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
