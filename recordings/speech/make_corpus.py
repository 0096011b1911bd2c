"""Make the speech corpus: every default phrase and out-of-vocabulary words in synthetic voices.

    python recordings/speech/make_corpus.py [OUT] [--seed N] [--keep]

Needs espeak-ng, flite, festival and sox (Debian: `apt-get install espeak-ng flite festival
festvox-kallpc16k festvox-us-slt-hts sox`). Writes one folder per spoken label (the Speech
Commands layout: a phrase of the vocabulary with `_` for spaces, or an out-of-vocabulary word or
phrase) of 16 kHz mono PCM16 WAVs with the silence trimmed, and the noise file
`_background_noise_/cell.wav` from which `collab eval speech --snr` makes the noisy copies.
OUT defaults to this folder (what the repository holds).

The synthesizers' output changes with their versions (espeak-ng's did between Debian builds), and
the negatives that the repository holds got their voices from an earlier order of NEGATIVES; so
the corpus is grown with `--keep`, which makes only the labels that have no WAVs yet.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from speech.audio import active_power  # noqa: E402
from speech.vocabulary import load_vocabulary  # noqa: E402
from speech.wav import SAMPLE_RATE_HZ, read_wav, write_wav  # noqa: E402

#: The voices: (synthesizer, voice, speed [words/min], pitch [0-99]); espeak-ng's US and British
#: voices with variants, flite's and festival's voices built from recordings of real speakers.
#: Every phrase is spoken by every voice; every negative by NEGATIVE_VOICES of them, in turn.
VOICES = (
    ("espeak", "en-us", 160, 50),
    ("espeak", "en-us+f2", 180, 60),
    ("espeak", "en-us+m3", 145, 40),
    ("espeak", "en-us+klatt3", 170, 50),
    ("espeak", "en-us-nyc+f4", 200, 65),
    ("espeak", "en-gb+m3", 150, 40),
    ("espeak", "en-gb-x-rp+f1", 185, 55),
    ("flite", "rms", 0, 0),
    ("flite", "slt", 0, 0),
    ("festival", "kal_diphone", 0, 0),
    ("festival", "cmu_us_slt_arctic_hts", 0, 0),
)
NEGATIVE_VOICES = 4

#: Out-of-vocabulary labels: the other Speech Commands words, words that sound like commands,
#: and everyday phrases. "write" and "know" are left out: homophones of "right" and "no".
NEGATIVES = (
    # Speech Commands words that are not phrases of the default vocabulary
    "go", "on", "off", "zero", "one", "two", "three", "four", "five", "six", "seven", "eight",
    "nine", "bed", "bird", "cat", "dog", "happy", "house", "marvin", "sheila", "tree", "wow",
    "backward", "forward", "learn", "visual",
    # near misses of the commands
    "step", "top", "shop", "stock", "start", "low", "guess", "lift", "west", "light",
    "bright", "ride", "cup", "town", "brown", "hello", "hollow", "fellow", "nose", "presume",
    "police", "relief", "handle", "collection", "gripping",
    # everyday speech near a robot
    "good morning", "thank you", "what time is it", "open the door", "pass me the screwdriver",
    # near misses of Speech Commands-like words (go, no, yes, up, left, right, stop) and of the
    # demo's commands (hand over, release, resume, follow me, go there, put it there)
    "now", "snow", "yet", "less", "spot", "stuff", "hop", "loft", "white", "show", "toe",
    "hangover", "handsome", "realize", "lease", "assume", "consume", "swallow", "where", "chair",
    "hair", "go home", "come here", "over there", "calibration", "celebration",
)  # fmt: skip

NOISE_S = 12.0  # [s] length of the background noise file
TRIM_DB = -45.0  # [dBFS] silence below this is trimmed from both ends


def label_of(text: str) -> str:
    return text.replace(" ", "_")


def synthesize(voice: tuple[str, str, int, int], text: str, out: Path) -> None:
    synth, name, speed, pitch = voice
    raw = out.with_suffix(".raw.wav")
    if synth == "espeak":
        cmd = ["espeak-ng", "-v", name, "-s", str(speed), "-p", str(pitch), "-w", str(raw), text]
        subprocess.run(cmd, check=True)
    elif synth == "flite":
        subprocess.run(["flite", "-voice", name, "-t", text, "-o", str(raw)], check=True)
    else:
        subprocess.run(
            ["text2wave", "-eval", f"(voice_{name})", "-o", str(raw)],
            input=text,
            text=True,
            check=True,
            stderr=subprocess.DEVNULL,
        )
    # Resample to 16 kHz mono and trim the silence at both ends (sox's silence effect).
    threshold = f"{100 * 10 ** (TRIM_DB / 20):.3f}%"
    trim = ["silence", "1", "0.01", threshold, "reverse", "silence", "1", "0.01", threshold]
    sox = ["sox", "-G", str(raw), "-r", str(SAMPLE_RATE_HZ), "-c", "1", "-b", "16", str(out)]
    subprocess.run([*sox, *trim, "reverse"], check=True)
    raw.unlink()


def voice_name(voice: tuple[str, str, int, int]) -> str:
    synth, name, speed, pitch = voice
    if synth == "espeak":
        return f"espeak-{name.replace('+', '-')}-s{speed}-p{pitch}"
    return f"{synth}-{name}"


def make_noise(path: Path, rng: np.random.Generator) -> None:
    """A robot cell: pink noise, motor hum with slow swell, fan hiss, clanks, distant babble."""
    n = int(NOISE_S * SAMPLE_RATE_HZ)
    t = np.arange(n) / SAMPLE_RATE_HZ
    spectrum = np.fft.rfft(rng.normal(size=n))
    f = np.fft.rfftfreq(n, 1.0 / SAMPLE_RATE_HZ)
    pink = np.fft.irfft(spectrum / np.sqrt(np.maximum(f, 20.0)), n)
    fan = np.fft.irfft(spectrum * ((f > 2000) & (f < 5000)), n)
    swell = 1.0 + 0.3 * np.sin(2 * np.pi * 0.4 * t)
    hum = swell * sum(
        np.sin(2 * np.pi * 100.0 * k * t + rng.uniform(0, 6.3)) / k for k in (1, 2, 3)
    )
    clanks = np.zeros(n)
    for start in rng.integers(0, n - 4000, size=6):
        decay = np.exp(-np.arange(4000) / 400.0)
        clanks[start : start + 4000] += decay * np.sin(
            2 * np.pi * rng.uniform(800, 2500) * t[:4000]
        )
    babble = np.zeros(n)
    with tempfile.TemporaryDirectory() as tmp:
        text = "the parts are on the second shelf and the delivery comes after lunch"
        for i, voice in enumerate(VOICES[:4]):
            clip = Path(tmp) / f"b{i}.wav"
            synthesize(voice, text, clip)
            voice = read_wav(clip).astype(np.float64)
            offset = int(rng.integers(0, n // 2))
            voice = np.tile(voice, 1 + n // len(voice))[: n - offset]
            babble[offset:] += voice / np.sqrt(active_power(voice))
    parts = [(pink, 1.0), (hum, 0.5), (fan, 0.3), (clanks, 0.6), (babble, 0.25)]
    noise = sum(w * x / np.sqrt(np.mean(x**2)) for x, w in parts)
    noise = noise / np.max(np.abs(noise)) * 0.3 * 32767
    path.parent.mkdir(parents=True, exist_ok=True)
    write_wav(path, np.round(noise).astype(np.int16))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", nargs="?", type=Path, default=Path(__file__).resolve().parent)
    parser.add_argument("--seed", type=int, default=8)
    parser.add_argument(
        "--keep", action="store_true", help="only make the labels that have no WAVs yet"
    )
    args = parser.parse_args()
    jobs = [(phrase, VOICES) for phrase in load_vocabulary().phrases]
    for i, word in enumerate(NEGATIVES):
        chosen = tuple(
            VOICES[(i * NEGATIVE_VOICES + k) % len(VOICES)] for k in range(NEGATIVE_VOICES)
        )
        jobs.append((word, chosen))
    count = 0
    for text, voices in jobs:
        folder = args.out / label_of(text)
        if args.keep and any(folder.glob("*.wav")):
            continue
        folder.mkdir(parents=True, exist_ok=True)
        for voice in voices:
            synthesize(voice, text, folder / f"{voice_name(voice)}.wav")
            count += 1
    noise = args.out / "_background_noise_" / "cell.wav"
    if not (args.keep and noise.exists()):
        make_noise(noise, np.random.default_rng(args.seed))
    print(f"{count} clips written, {len(jobs)} labels under {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
