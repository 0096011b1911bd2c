"""`collab eval speech DIR`: recall, false accepts, latency and speed on a folder of labelled WAVs.

DIR has one folder per spoken label with WAV files in it (the Speech Commands layout);
`_background_noise_` (noise files) and folders starting with `.` are skipped, while `_unknown_`
and `_silence_` of the Speech Commands test set are labels like any other. A label that is a
phrase of the vocabulary (`_` or `-` for spaces) expects its intent; any other label expects no
intent. Each clip is streamed through one recognizer in 20 ms chunks, as one continuous stream,
with 0.3 s of room tone before and 0.6 s after it, so that the endpointer ends the utterance by
itself; `--snr` mixes noise over the whole stream at that SNR against the clip's speech level.

`--split NAME` takes only the clips whose file name (without `.wav`) is listed under NAME in
`DIR/splits.toml` (`dev = ["flite-rms", ...]`): the corpus is split by voice, so that settings
tuned on one split are reported on voices that they never saw.

A clip's answer is the first accepted intent among the events of its stream (none if all were
rejected). Latency is, per accepted event, the stream time from the end of speech to the decision
plus the wall time of the call that made it; the end of speech is the clip's own, found offline
in the clean clip (the end of its last 10 ms frame within 40 dB of its loudest), not the
endpointer's. The real-time factor is the recognizer's CPU time
(`time.process_time`) over the duration of the clips (padding not counted): on a shared machine
the wall time measures the other jobs too, so it is given beside it (`real_time_factor_wall`).
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from collab.arguments import non_negative_int, positive_int

NAME = "speech"
HELP = "voice commands: recall per intent, false accepts, latency, real-time factor"

LEAD_S = 0.3  # [s] room tone before each clip
TAIL_S = 0.6  # [s] room tone after each clip (more than the endpointer's hangover)
ROOM_TONE_RMS = 10.0  # [int16 LSB] about -70 dBFS
NOISE_FOLDER = "_background_noise_"  # noise files, not clips (Speech Commands)
END_FRAME_S = 0.01  # [s] frames of the offline end of speech
END_RANGE_DB = 40.0  # [dB] the end of speech: the last frame within this of the loudest


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", type=Path, metavar="DIR", help="one folder of WAVs per label")
    parser.add_argument(
        "--vocab", type=Path, metavar="FILE", help="vocabulary TOML (default: shipped)"
    )
    parser.add_argument(
        "--backend", default="pocketsphinx", metavar="NAME", help="pocketsphinx (default) or vosk"
    )
    parser.add_argument(
        "--vosk-model", type=Path, metavar="DIR", help="vosk model folder (else $VOSK_MODEL_PATH)"
    )
    parser.add_argument("--snr", type=float, metavar="DB", help="mix noise in at this SNR [dB]")
    parser.add_argument(
        "--noise", type=Path, metavar="FILE", help="noise WAV (default: DIR/_background_noise_/)"
    )
    parser.add_argument(
        "--per-label",
        type=positive_int,
        metavar="N",
        help="at most N clips per label (a seeded sample)",
    )
    parser.add_argument(
        "--split", metavar="NAME", help="only the clips named under NAME in DIR/splits.toml"
    )
    parser.add_argument(
        "--seed", type=non_negative_int, default=0, help="seed of sampling and noise (0)"
    )
    parser.add_argument("--json", action="store_true", help="print the results as JSON")


@dataclass
class _Tally:
    clips: int = 0
    audio_s: float = 0.0
    wall_s: float = 0.0
    cpu_s: float = 0.0
    latencies_ms: list[float] = field(default_factory=list)
    answers: dict[str, Counter[str]] = field(default_factory=dict)  # label -> answer -> n
    expected: dict[str, str | None] = field(default_factory=dict)  # label -> intent


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from perception.errors import CollabError
    from speech.recognizers import make_recognizer
    from speech.vocabulary import load_vocabulary

    vocabulary = load_vocabulary(args.vocab)
    stems = _split(args.dir, args.split) if args.split is not None else None
    labelled = _clips(args.dir, args.per_label, np.random.default_rng(args.seed), stems)
    noise = _noise(args) if args.snr is not None else None
    recognizer = make_recognizer(args.backend, vocabulary, vosk_model=args.vosk_model)
    tally = _Tally()
    rng = np.random.default_rng(args.seed)
    t = 0.0
    for label, paths in labelled.items():
        tally.expected[label] = vocabulary.intent_of(label)
        answers = tally.answers.setdefault(label, Counter())
        for path in paths:
            answer, t = _stream(recognizer, path, t, noise, args.snr, rng, tally)
            answers[answer or "none"] += 1
    if tally.clips == 0:
        raise CollabError(f"{args.dir}: no WAV files in label folders")
    results = _results(tally, vocabulary.intents)
    print(json.dumps(results, indent=2) if args.json else _table(results, args))
    return 0


def _split(root: Path, name: str) -> set[str]:
    """The clip names (file stems) of one split of DIR/splits.toml."""
    import tomllib

    from perception.errors import CollabError

    path = root / "splits.toml"
    try:
        splits = tomllib.loads(path.read_text())
    except OSError:
        raise CollabError(f"--split {name}: {path} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise CollabError(f"{path}: not valid TOML ({exc})") from None
    stems = splits.get(name)
    if not isinstance(stems, list) or not all(isinstance(s, str) for s in stems):
        valid = ", ".join(k for k, v in splits.items() if isinstance(v, list))
        raise CollabError(f"--split {name}: not a list of clip names in {path}; valid: {valid}")
    return set(stems)


def _clips(
    root: Path, per_label: int | None, rng: Any, stems: set[str] | None = None
) -> dict[str, list[Path]]:
    from perception.errors import CollabError

    if not root.is_dir():
        raise CollabError(f"{root}: not a folder (expected one folder of WAVs per label)")
    if per_label is not None and per_label < 1:
        raise CollabError(f"--per-label {per_label}: must be at least 1")
    out: dict[str, list[Path]] = {}
    for folder in sorted(p for p in root.iterdir() if p.is_dir()):
        if folder.name.startswith(".") or folder.name == NOISE_FOLDER:
            continue
        wavs = sorted(
            p
            for p in folder.iterdir()
            if p.suffix.lower() == ".wav" and (stems is None or p.stem in stems)
        )
        if per_label is not None and len(wavs) > per_label:
            wavs = [wavs[i] for i in sorted(rng.permutation(len(wavs))[:per_label])]
        if wavs:
            out[folder.name] = wavs
    return out


def _noise(args: argparse.Namespace) -> Any:
    import numpy as np

    from perception.errors import CollabError
    from speech.wav import read_wav

    if args.noise is not None:
        return read_wav(args.noise)
    folder = args.dir / NOISE_FOLDER
    files = sorted(folder.glob("*.wav")) if folder.is_dir() else []
    if not files:
        raise CollabError(f"--snr needs noise: give --noise FILE or put WAVs in {folder}")
    return np.concatenate([read_wav(f) for f in files])


def _stream(
    recognizer: Any,
    path: Path,
    t0: float,
    noise: Any,
    snr_db: float | None,
    rng: Any,
    tally: _Tally,
) -> tuple[str | None, float]:
    """Stream one clip; return its answer and the stream time after it."""
    import time

    import numpy as np

    from speech.audio import chunks_of, mix_at_snr
    from speech.wav import SAMPLE_RATE_HZ, read_wav

    clip = read_wav(path)

    def room(seconds: float) -> Any:
        return np.round(rng.normal(0.0, ROOM_TONE_RMS, int(seconds * SAMPLE_RATE_HZ)))

    stream = np.concatenate([room(LEAD_S), clip.astype(np.float64), room(TAIL_S)])
    stream = np.clip(stream, -32768, 32767).astype(np.int16)
    if noise is not None and snr_db is not None:
        stream = mix_at_snr(stream, noise, snr_db=snr_db, rng=rng)
    answer: str | None = None
    t_speech_end = t0 + LEAD_S + speech_end_s(clip)
    chunks = list(chunks_of(stream, t0=t0))
    for i, chunk in enumerate(chunks):
        start, start_cpu = time.perf_counter(), time.process_time()
        events = recognizer.accept(chunk)
        if i == len(chunks) - 1:
            events += recognizer.flush()
        wall = time.perf_counter() - start
        tally.wall_s += wall
        tally.cpu_s += time.process_time() - start_cpu
        for event in events:
            if event.intent is not None:
                tally.latencies_ms.append(1000.0 * (event.t_event - t_speech_end + wall))
                answer = answer or event.intent
    tally.clips += 1
    tally.audio_s += len(clip) / SAMPLE_RATE_HZ
    return answer, chunks[-1].t_end


def speech_end_s(clip: Any) -> float:
    """[s] the end of speech in a clean clip (int16 at 16 kHz): the end of its last 10 ms frame
    whose level is within END_RANGE_DB of its loudest frame's (0 for a silent clip)."""
    import numpy as np

    from speech.wav import SAMPLE_RATE_HZ

    n = round(END_FRAME_S * SAMPLE_RATE_HZ)
    frames = len(clip) // n
    if frames == 0:
        return len(clip) / SAMPLE_RATE_HZ
    power = np.mean(clip[: frames * n].astype(np.float64).reshape(frames, n) ** 2, axis=1)
    if power.max() == 0.0:
        return 0.0
    loud = np.flatnonzero(power >= power.max() * 10.0 ** (-END_RANGE_DB / 10.0))
    return float((loud[-1] + 1) * n / SAMPLE_RATE_HZ)


def _results(tally: _Tally, intents: Any) -> dict[str, Any]:
    import numpy as np

    per_intent: dict[str, list[int]] = {}  # intent -> [hits, clips]
    negatives = accepted_negatives = wrong = 0
    confusions: dict[str, Counter[str]] = {}
    for label, answers in tally.answers.items():
        expected = tally.expected[label]
        n = sum(answers.values())
        confusions.setdefault(expected or "none", Counter()).update(answers)
        if expected is None:
            negatives += n
            accepted_negatives += n - answers.get("none", 0)
        else:
            hits = answers.get(expected, 0)
            counts = per_intent.setdefault(expected, [0, 0])
            counts[0] += hits
            counts[1] += n
            wrong += n - hits - answers.get("none", 0)
    positives = sum(c[1] for c in per_intent.values())
    latencies = tally.latencies_ms
    false_accepts = {
        label: {a: k for a, k in answers.items() if a != "none"}
        for label, answers in tally.answers.items()
        if tally.expected[label] is None and set(answers) - {"none"}
    }
    return {
        "recall": {i: c[0] / c[1] for i, c in sorted(per_intent.items())},
        "recall_overall": sum(c[0] for c in per_intent.values()) / positives if positives else None,
        "false_accept_rate": accepted_negatives / negatives if negatives else None,
        "wrong_intent_rate": wrong / positives if positives else None,
        "confusions": {k: dict(sorted(v.items())) for k, v in sorted(confusions.items())},
        "false_accepts": false_accepts,
        "latency_ms_median": float(np.median(latencies)) if latencies else None,
        "latency_ms_p90": float(np.percentile(latencies, 90)) if latencies else None,
        "real_time_factor": tally.cpu_s / tally.audio_s if tally.audio_s else None,
        "real_time_factor_wall": tally.wall_s / tally.audio_s if tally.audio_s else None,
        "clips": tally.clips,
        "positive_clips": positives,
        "negative_clips": negatives,
        "intents_without_clips": sorted(set(intents) - set(per_intent)),
    }


def _table(results: dict[str, Any], args: argparse.Namespace) -> str:
    def pct(x: float | None) -> str:
        return "-" if x is None else f"{100 * x:.1f} %"

    def ms(x: float | None) -> str:
        return "-" if x is None else f"{x:.0f} ms"

    noise = "clean" if args.snr is None else f"noise at {args.snr:g} dB SNR"
    split = "" if args.split is None else f", split {args.split}"
    lines = [f"speech eval: {args.dir} ({results['clips']} clips{split}, {args.backend}, {noise})"]
    lines += [f"  recall {intent:<22} {pct(r)}" for intent, r in results["recall"].items()]

    def ratio(x: float | None) -> str:
        return "-" if x is None else f"{x:.3f}"

    lines += [
        f"  recall overall                {pct(results['recall_overall'])}"
        f" of {results['positive_clips']}",
        f"  wrong intent                  {pct(results['wrong_intent_rate'])}",
        f"  false accepts                 {pct(results['false_accept_rate'])}"
        f" of {results['negative_clips']}",
        f"  latency median / p90          {ms(results['latency_ms_median'])}"
        f" / {ms(results['latency_ms_p90'])}",
        f"  real-time factor (CPU / wall) {ratio(results['real_time_factor'])}"
        f" / {ratio(results['real_time_factor_wall'])}",
    ]
    for label, accepted in results["false_accepts"].items():
        heard = ", ".join(f"{a} x{k}" for a, k in sorted(accepted.items()))
        lines.append(f"  false accept: {label} -> {heard}")
    return "\n".join(lines)
