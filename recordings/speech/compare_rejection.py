"""Compare ways of rejecting out-of-vocabulary speech with pocketsphinx, on a labelled folder.

    python recordings/speech/compare_rejection.py DIR [--split NAME] [--vocab FILE] [--snr DB]
                                                      [--only NAME ...]

Each clip (with 0.3 s of room tone before and 0.2 s after) is decided by each configuration in
one run, decoded whole as the recognizer decodes an utterance; the table gives recall, wrong
intents, false accepts and the decoding CPU time per second of clip. `--split` takes the clips of
one split of DIR/splits.toml (as `collab eval speech --split`). The configurations: the grammar
with no garbage, garbage lists of several sizes, the garbage prior (speech.pocketsphinx_recognizer
`garbage_prior`), and keyword spotting (pocketsphinx's kws search, one threshold for all phrases;
the first detected phrase is the answer).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import tomllib
from collections import Counter
from pathlib import Path

import numpy as np
import pocketsphinx

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from speech.audio import mix_at_snr  # noqa: E402
from speech.pocketsphinx_recognizer import PocketsphinxConfig, PocketsphinxRecognizer  # noqa: E402
from speech.vocabulary import Vocabulary, load_vocabulary  # noqa: E402
from speech.wav import read_wav  # noqa: E402

GRAMMARS = {
    "grammar only": PocketsphinxConfig(garbage_frequent=0, garbage_near_pool=0),
    "500 frequent, prior 1": PocketsphinxConfig(garbage_near_pool=500),
    "500 frequent + near misses, prior 1 (default)": PocketsphinxConfig(),
    "1000 frequent, prior 1": PocketsphinxConfig(garbage_frequent=1000, garbage_near_pool=1000),
    "500 + near, prior 1e-4": PocketsphinxConfig(garbage_prior=1e-4),
    "500 + near, prior 1e-6": PocketsphinxConfig(garbage_prior=1e-6),
    "500 + near, prior 1e-8": PocketsphinxConfig(garbage_prior=1e-8),
    "500 + near, prior 1e-12": PocketsphinxConfig(garbage_prior=1e-12),
    "500 frequent, prior 1e-6": PocketsphinxConfig(garbage_near_pool=500, garbage_prior=1e-6),
}
KWS_THRESHOLDS = (1e5, 1.0, 1e-5, 1e-10)


class Keywords:
    """Keyword spotting over the utterance: the first phrase detected, or None."""

    def __init__(self, vocabulary: Vocabulary, threshold: float, folder: Path) -> None:
        model = Path(pocketsphinx.get_model_path()) / "en-us"
        self.vocabulary = vocabulary
        self.decoder = pocketsphinx.Decoder(
            hmm=str(model / "en-us"), dict=str(model / "cmudict-en-us.dict"), loglevel="ERROR"
        )
        keyfile = folder / f"kws-{threshold:g}.txt"
        keyfile.write_text("".join(f"{p} /{threshold:g}/\n" for p in vocabulary.phrases))
        self.decoder.add_kws("kws", str(keyfile))
        self.decoder.activate_search("kws")

    def decide(self, samples: np.ndarray) -> tuple[str | None, str]:
        d = self.decoder
        d.start_utt()
        d.process_raw(samples.astype("<i2").tobytes(), False, True)
        d.end_utt()
        hits = sorted((s.start_frame, s.word.strip()) for s in d.seg() or [])
        text = hits[0][1] if hits else ""
        return self.vocabulary.intent_of(text) if text else None, text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dir", type=Path)
    parser.add_argument("--split", default=None, help="a split of DIR/splits.toml")
    parser.add_argument("--vocab", type=Path, default=None, help="vocabulary TOML")
    parser.add_argument("--per-label", type=int, default=None)
    parser.add_argument("--snr", type=float, default=None)
    parser.add_argument("--only", nargs="*", default=None, help="configuration names to run")
    args = parser.parse_args()
    vocabulary = load_vocabulary(args.vocab)
    stems = None
    if args.split:
        stems = set(tomllib.loads((args.dir / "splits.toml").read_text())[args.split])
    rng = np.random.default_rng(0)
    noise = read_wav(args.dir / "_background_noise_" / "cell.wav") if args.snr else None
    clips = []
    clip_s = 0.0
    for folder in sorted(p for p in args.dir.iterdir() if p.is_dir() and p.name[0] not in "_."):
        paths = [p for p in sorted(folder.glob("*.wav")) if stems is None or p.stem in stems]
        for path in paths[: args.per_label]:
            x = read_wav(path).astype(np.float64)
            clip_s += len(x) / 16000
            pad = [rng.normal(0, 10, 4800), x, rng.normal(0, 10, 3200)]
            stream = np.clip(np.round(np.concatenate(pad)), -32768, 32767).astype(np.int16)
            if noise is not None:
                stream = mix_at_snr(stream, noise, snr_db=args.snr, rng=rng)
            clips.append((vocabulary.intent_of(folder.name), folder.name, stream))
    print(f"{len(clips)} clips, {clip_s:.0f} s of speech")
    print(f"{'configuration':<48}{'recall':>8}{'wrong':>8}{'false acc.':>11}{'cpu s/s':>9}")
    deciders: dict[str, object] = dict(GRAMMARS)
    deciders.update({f"keyword spotting, threshold {t:g}": t for t in KWS_THRESHOLDS})
    for name, config in deciders.items():
        if args.only and name not in args.only:
            continue
        if isinstance(config, PocketsphinxConfig):
            recognizer = PocketsphinxRecognizer(vocabulary, config)

            def decide(x: np.ndarray, r: PocketsphinxRecognizer = recognizer) -> tuple:
                d = r.decide(x)
                return d.intent, d.text
        else:
            assert isinstance(config, float)
            decide = Keywords(vocabulary, config, Path(tempfile.mkdtemp())).decide
        hits = wrong = accepted = positives = 0
        missed: Counter[str] = Counter()
        start = time.process_time()
        for intent, label, stream in clips:
            got, text = decide(stream)
            if intent is None:
                accepted += got is not None
            else:
                positives += 1
                hits += got == intent
                wrong += got not in (None, intent)
                if got != intent:
                    missed[f"{label}->{text or '-'}"] += 1
        per_s = (time.process_time() - start) / clip_s
        negatives = len(clips) - positives
        print(
            f"{name:<48}{hits / max(1, positives):>8.3f}{wrong / max(1, positives):>8.3f}"
            f"{accepted / max(1, negatives):>11.3f}{per_s:>9.3f}",
            flush=True,
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
