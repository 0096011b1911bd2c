"""The streams of a recording folder read back, each checked against its index file."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from collab.csv_stream import read_csv, read_lines
from collab.recording_files import (
    AUDIO_COLUMNS,
    AUDIO_CSV,
    AUDIO_RATE_HZ,
    AUDIO_WAV,
    DEPTH_COLUMNS,
    DEPTH_CSV,
    DEPTH_DIR,
    EVENTS_COLUMNS,
    EVENTS_CSV,
    SKELETON_CSV,
    SKELETON_TICKS_COLUMNS,
    SKELETON_TICKS_CSV,
    TruthEvent,
    decode_data,
    parse_float,
    parse_int,
    parse_skeleton_lines,
)
from collab.wav_stream import read_wav_pcm16
from perception.errors import CollabError
from perception.skeleton import Skeleton
from speech.audio import CHUNK_SAMPLES

FloatArray = np.ndarray
IntArray = np.ndarray


@dataclass(frozen=True, kw_only=True, eq=False)  # arrays: compare the fields yourself
class AudioTrack:
    """The recorded audio and where each chunk the session heard sits on the session clock."""

    samples: IntArray  # int16 (n,) at rate_hz, read-only
    chunk_t: FloatArray  # [s] (m,) session time of each chunk's first sample
    chunk_start: IntArray  # (m,) index into samples of each chunk's first sample
    rate_hz: int = AUDIO_RATE_HZ  # [Hz]

    @property
    def t0(self) -> float:
        """[s] session time of the first sample."""
        return float(self.chunk_t[0]) if len(self.chunk_t) else 0.0

    def chunks(self) -> list[tuple[float, IntArray]]:
        """(t [s], samples) of each chunk, as the session was handed them."""
        if len(self.chunk_start) == 0:
            return []
        ends = [*self.chunk_start[1:].tolist(), len(self.samples)]
        return [
            (float(t), self.samples[start:end])
            for t, start, end in zip(
                self.chunk_t.tolist(), self.chunk_start.tolist(), ends, strict=True
            )
        ]


def cut(what: str, complete: bool, notes: list[str]) -> None:
    """Two files of one stream disagree: after a crash, keep what both hold; else it is damage."""
    if complete:
        raise CollabError(f"{what}, though the recording was closed: a file was cut or changed")
    notes.append(f"{what}; kept what both hold (the recording was cut short)")


def read_skeletons(
    directory: Path, notes: list[str], complete: bool
) -> tuple[tuple[int, Skeleton], ...]:
    path, index_path = directory / SKELETON_CSV, directory / SKELETON_TICKS_CSV
    if not path.exists():
        return ()
    rows = parse_skeleton_lines(read_lines(path, notes), path)
    if not index_path.exists():
        raise CollabError(
            f"{path} needs {SKELETON_TICKS_CSV} beside it: 'tick,t' (the control tick and the "
            "time [s]) for each of its rows"
        )
    index = read_csv(index_path, SKELETON_TICKS_COLUMNS, notes)
    n = min(len(rows.timestamp_us), len(index.lines))
    if len(rows.timestamp_us) != len(index.lines):
        cut(
            f"{path} has {len(rows.timestamp_us)} rows, {SKELETON_TICKS_CSV} {len(index.lines)}",
            complete,
            notes,
        )
    out: list[tuple[int, Skeleton]] = []
    for i in range(n):
        where = f"{index_path}: line {index.lines[i]}"
        tick = parse_int(index.fields[i][0], where, "tick")
        t = parse_float(index.fields[i][1], where, "t")
        if out and tick <= out[-1][0]:
            raise CollabError(f"{where}: tick {tick} after {out[-1][0]}; ticks must increase")
        if round(t * 1e6) != rows.timestamp_us[i]:
            raise CollabError(
                f"{where}: t = {t} s, but row {i + 1} of {SKELETON_CSV} has the timestamp "
                f"{rows.timestamp_us[i]} us (they must agree to the microsecond)"
            )
        skeleton = Skeleton(
            t=t,
            positions=rows.positions[i],
            confidence=rows.confidence[i],
            tracked=bool(rows.tracked[i]),
            frame="camera",
        )
        out.append((tick, skeleton))
    return tuple(out)


def read_audio(directory: Path, notes: list[str], complete: bool) -> AudioTrack | None:
    wav, index_path = directory / AUDIO_WAV, directory / AUDIO_CSV
    if not wav.exists() and not index_path.exists():
        return None
    samples = (
        read_wav_pcm16(wav, rate_hz=AUDIO_RATE_HZ, warnings=notes)
        if wav.exists()
        else np.zeros(0, dtype=np.int16)
    )
    if not index_path.exists():
        # a recording made by hand may leave the chunks out: 20 ms chunks from t = 0
        chunk_start = list(range(0, len(samples), CHUNK_SAMPLES))
        chunk_t = [start / AUDIO_RATE_HZ for start in chunk_start]
    else:
        rows = read_csv(index_path, AUDIO_COLUMNS, notes)
        chunks: list[tuple[float, int, int]] = []  # t [s], first sample, samples
        end = 0
        for line, (t, start, count) in zip(rows.lines, rows.fields, strict=True):
            where = f"{index_path}: line {line}"
            first, n = parse_int(start, where, "sample"), parse_int(count, where, "count")
            if first != end or n <= 0:
                raise CollabError(
                    f"{where}: a chunk of {n} samples from sample {first}; chunks follow each "
                    f"other without gaps (this one should start at {end}) and are not empty"
                )
            chunks.append((parse_float(t, where, "t"), first, n))
            end = first + n
        if end != len(samples):
            cut(
                f"{index_path} places {end} samples, {AUDIO_WAV} holds {len(samples)}",
                complete,
                notes,
            )
            chunks = [c for c in chunks if c[1] + c[2] <= len(samples)]
            samples = samples[: chunks[-1][1] + chunks[-1][2] if chunks else 0]
        chunk_t, chunk_start = [c[0] for c in chunks], [c[1] for c in chunks]
    samples = np.array(samples, dtype=np.int16)
    samples.setflags(write=False)
    return AudioTrack(
        samples=samples,
        chunk_t=np.array(chunk_t, dtype=np.float64),
        chunk_start=np.array(chunk_start, dtype=np.int64),
    )


MAX_TICK = 10**12  # [ticks] 31 years at 1 kHz


def read_depth_index(
    directory: Path, notes: list[str]
) -> tuple[tuple[int, ...], tuple[float, ...]]:
    path = directory / DEPTH_CSV
    if not path.exists():
        return (), ()
    rows = read_csv(path, DEPTH_COLUMNS, notes)
    ticks: list[int] = []
    times: list[float] = []
    for line, (tick_text, t_text) in zip(rows.lines, rows.fields, strict=True):
        where = f"{path}: line {line}"
        tick = parse_int(tick_text, where, "tick")
        if not 0 <= tick < MAX_TICK:  # it names a file: a name the file system takes
            shown = str(tick) if len(str(tick)) <= 20 else f"{str(tick)[:20]}..."
            raise CollabError(f"{where}: tick {shown}; a tick is in [0, {MAX_TICK:.0e})")
        if ticks and tick <= ticks[-1]:
            raise CollabError(f"{where}: tick {tick} after {ticks[-1]}; ticks must increase")
        if not (directory / DEPTH_DIR / f"{tick}.png").exists():
            raise CollabError(f"{where}: names {DEPTH_DIR}/{tick}.png, which is not there")
        ticks.append(tick)
        times.append(parse_float(t_text, where, "t"))
    return tuple(ticks), tuple(times)


def read_events(directory: Path, notes: list[str]) -> tuple[TruthEvent, ...]:
    path = directory / EVENTS_CSV
    if not path.exists():
        return ()
    rows = read_csv(path, EVENTS_COLUMNS, notes)
    return tuple(
        TruthEvent(
            t=parse_float(t, f"{path}: line {line}", "t"),
            kind=kind,
            label=label,
            data=decode_data(data, f"{path}: line {line}"),
        )
        for line, (t, kind, label, data) in zip(rows.lines, rows.fields, strict=True)
    )
