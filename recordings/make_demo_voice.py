"""Make the demo scenario's utterances: one voice (festival's kal_diphone) saying each phrase.

Run from the repository root: `python recordings/make_demo_voice.py`. Needs festival and sox
(Debian: `apt-get install festival sox`). Writes collab/scenarios/voice/<phrase>.wav, 16 kHz mono
PCM16, silence trimmed; the scenarios name them, and they ship with the package.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "speech"))

from make_corpus import label_of, synthesize  # noqa: E402

VOICE = ("festival", "kal_diphone", 0, 0)
PHRASES = ("hand over", "stop now", "resume", "release", "start collaboration", "follow me")
OUT = HERE.parent / "collab" / "scenarios" / "voice"


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    for phrase in PHRASES:
        path = OUT / f"{label_of(phrase)}.wav"
        synthesize(VOICE, phrase, path)
        print(f"{path.relative_to(HERE.parent)}: {path.stat().st_size / 1000:.0f} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
