"""Compare ways of rejecting out-of-vocabulary speech with pocketsphinx, on a labelled folder.

    python recordings/speech/compare_rejection.py DIR [--per-label N] [--snr DB]

Each clip (with 0.3 s of room tone before and 0.6 s after) is decided by each configuration
below in one run; the table gives recall, false accepts and the decoding time per second of
audio. The configurations differ only in the garbage words of the grammar (speech.garbage).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from speech.audio import mix_at_snr  # noqa: E402
from speech.pocketsphinx_recognizer import PocketsphinxConfig, PocketsphinxRecognizer  # noqa: E402
from speech.vocabulary import load_vocabulary  # noqa: E402
from speech.wav import read_wav  # noqa: E402

CONFIGS = {
    "grammar only": PocketsphinxConfig(garbage_frequent=0, garbage_near_pool=0),
    "500 frequent words": PocketsphinxConfig(garbage_frequent=500, garbage_near_pool=500),
    "near misses (30k pool)": PocketsphinxConfig(garbage_frequent=0),
    "both (default)": PocketsphinxConfig(),
}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dir", type=Path)
    parser.add_argument("--per-label", type=int, default=None)
    parser.add_argument("--snr", type=float, default=None)
    parser.add_argument("--only", nargs="*", default=None, help="configuration names to run")
    args = parser.parse_args()
    vocabulary = load_vocabulary()
    rng = np.random.default_rng(0)
    noise = read_wav(args.dir / "_background_noise_" / "cell.wav") if args.snr else None
    clips = []
    for folder in sorted(p for p in args.dir.iterdir() if p.is_dir() and p.name[0] not in "_."):
        for path in sorted(folder.glob("*.wav"))[: args.per_label]:
            x = read_wav(path).astype(np.float64)
            pad = [rng.normal(0, 10, 4800), x, rng.normal(0, 10, 9600)]
            stream = np.clip(np.round(np.concatenate(pad)), -32768, 32767).astype(np.int16)
            if noise is not None:
                stream = mix_at_snr(stream, noise, snr_db=args.snr, rng=rng)
            clips.append((vocabulary.intent_of(folder.name), folder.name, path.stem, stream))
    audio_s = sum(len(c[3]) for c in clips) / 16000
    print(f"{len(clips)} clips, {audio_s:.0f} s of audio")
    print(f"{'configuration':<26}{'recall':>8}{'wrong':>8}{'false acc.':>11}{'s/s audio':>11}")
    for name, config in CONFIGS.items():
        if args.only and name not in args.only:
            continue
        recognizer = PocketsphinxRecognizer(vocabulary, config)
        hits = wrong = accepted = positives = 0
        missed: Counter[str] = Counter()
        start = time.perf_counter()
        for intent, label, _stem, stream in clips:
            decision = recognizer.decide(stream)
            if intent is None:
                accepted += decision.intent is not None
            else:
                positives += 1
                hits += decision.intent == intent
                wrong += decision.intent not in (None, intent)
                if decision.intent != intent:
                    missed[f"{label}->{decision.text or '-'}"] += 1
        per_s = (time.perf_counter() - start) / audio_s
        negatives = len(clips) - positives
        print(
            f"{name:<26}{hits / positives:>8.3f}{wrong / positives:>8.3f}"
            f"{accepted / max(1, negatives):>11.3f}{per_s:>11.3f}"
        )
        print("   missed:", ", ".join(f"{k} x{v}" for k, v in missed.most_common(25)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
