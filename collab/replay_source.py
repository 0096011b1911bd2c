"""A recording as the session's source: its skeletons, audio and depth frames, on its ticks.

The robot is the simulated cell's arm again (its joint states answer the replayed session's own
commands), and so is whatever the recording does not hold: the person's body, for contact, and
the depth camera's frames when no depth was recorded, re-rendered from the scenario, with the
same random streams as the original (so a recorded simulated session replays to the same
timeline). Skeletons come at the ticks they were recorded at, audio chunks once they have
ended, depth frames at their ticks.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from behaviours.command import JointReference
from collab.recording import Recording
from collab.sim.cell import SimulatedCell
from collab.sources import Observation
from perception.camera import DepthFrame
from perception.errors import CollabError
from speech.audio import CHUNK_SAMPLES, AudioChunk


class ReplaySource:
    """The Source and Sink protocols of collab/sources.py over a recording and a cell."""

    def __init__(self, *, recording: Recording, cell: SimulatedCell) -> None:
        self.recording = recording
        self.cell = cell
        self.recorded_depth = bool(recording.depth_ticks)
        self._skeletons = dict(recording.skeletons)
        self._depth_ticks = set(recording.depth_ticks)
        audio = recording.audio
        self._chunks = [] if audio is None else audio.chunks()
        self._next_chunk = 0
        self.unreadable: list[str] = []  # depth frames that could not be read, and why

    @property
    def has_skeletons(self) -> bool:
        return bool(self._skeletons)

    @property
    def has_audio(self) -> bool:
        return bool(self._chunks)

    def read(self, tick: int, t: float) -> Observation:
        observation = self.cell.read(tick, t)
        depth = observation.depth
        if self.recorded_depth:
            depth = self._depth(tick) if tick in self._depth_ticks else None
        return dataclasses.replace(
            observation,
            depth=depth,
            skeleton=self._skeletons.get(tick),
            audio=self._audio(t),
        )

    def _depth(self, tick: int) -> DepthFrame | None:
        """The recorded frame; a damaged one is a frame that never came (the depth watchdog
        sees the camera fall silent, as it would on the robot), its reason kept."""
        try:
            return self.recording.depth_frame(tick)
        except CollabError as exc:
            self.unreadable.append(str(exc))
            return None

    def command(self, reference: JointReference) -> None:
        self.cell.command(reference)

    def _audio(self, t: float) -> tuple[AudioChunk, ...]:
        out = []
        while self._next_chunk < len(self._chunks):
            t0, samples = self._chunks[self._next_chunk]
            if len(samples) < CHUNK_SAMPLES:  # the last chunk of a recording cut short
                padding = np.zeros(CHUNK_SAMPLES - len(samples), np.int16)
                samples = np.concatenate([samples, padding])
            chunk = AudioChunk(t=t0, samples=samples)
            if chunk.t_end > t + 1e-9:
                break
            out.append(chunk)
            self._next_chunk += 1
        return tuple(out)
