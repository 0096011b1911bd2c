"""Cut the real recordings of Debian's pocketsphinx-testdata into single words, one folder each.

    python recordings/speech/cut_testdata_words.py OUT

Needs `apt-get install pocketsphinx-testdata`. Each recording with a transcript (go forward,
cards, LibriVox; numbers.raw is transcribed by the LM decoder first) is force-aligned with
pocketsphinx and every word of 0.15 s or more is written with 50 ms on either side to
OUT/<word>/<recording>_<frame>.wav: a Speech Commands-style folder of real speech, none of it a
command of the default vocabulary, for `collab eval speech OUT`.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pocketsphinx

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from speech.wav import write_wav  # noqa: E402

DATA = Path("/usr/share/pocketsphinx/test/data")


def transcripts() -> dict[str, str | None]:
    items: dict[str, str | None] = {
        "goforward.raw": "go forward ten meters",
        "something.raw": "go somewhere and do something",
        "numbers.raw": None,
    }
    for folder in ("cards", "librivox"):
        name = "cards.transcription" if folder == "cards" else "transcription"
        for line in (DATA / folder / name).read_text().splitlines():
            match = re.match(r"<s> (.*?)\s+</s> \((.*)\)", line)
            if match:
                items[f"{folder}/{match.group(2)}.wav"] = match.group(1)
    return items


def main() -> int:
    out = Path(sys.argv[1])
    count = 0
    for name, text in transcripts().items():
        data = (DATA / name).read_bytes()
        if name.endswith(".wav"):
            data = data[44:]  # these are plain 16 kHz mono PCM16 with a 44-byte header
        samples = np.frombuffer(data, np.int16)
        decoder = pocketsphinx.Decoder(loglevel="ERROR")
        if text is None:
            decoder.start_utt()
            decoder.process_raw(data, False, True)
            decoder.end_utt()
            text = decoder.hyp().hypstr
            decoder = pocketsphinx.Decoder(loglevel="ERROR")
        decoder.set_align_text(text)
        decoder.start_utt()
        decoder.process_raw(data, False, True)
        decoder.end_utt()
        for seg in decoder.seg():
            word = re.sub(r"\(\d+\)$", "", seg.word)
            if word.startswith(("<", "[")) or seg.end_frame - seg.start_frame < 15:
                continue
            clip = samples[max(0, seg.start_frame * 160 - 800) : (seg.end_frame + 1) * 160 + 800]
            stem = name.replace("/", "_").split(".")[0]
            path = out / word / f"{stem}_{seg.start_frame}.wav"
            path.parent.mkdir(parents=True, exist_ok=True)
            write_wav(path, clip.copy())
            count += 1
    print(f"{count} words under {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
