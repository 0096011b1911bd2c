"""Make the recorded sessions shipped in recordings/: each a shipped scenario run and recorded.

Run from the repository root: `python recordings/make_sessions.py`. Each folder is what
`collab run SCENARIO --record recordings/NAME` writes (docs/recording-format.md), and
`collab replay recordings/NAME` replays it to the same timeline.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SESSIONS = {  # folder: shipped scenario
    "handover": "handover",
    "hand_guiding": "guiding",
    "coexistence": "interruptions",
}


def main() -> int:
    for folder, scenario in SESSIONS.items():
        # a subprocess: run from here, this folder's speech/ would shadow the speech package
        run = [sys.executable, "-m", "collab", "run", scenario, "--quiet", "--overwrite"]
        code = subprocess.call([*run, "--record", str(HERE / folder)], cwd=HERE.parent)
        if code != 0:
            return code
        size = sum(p.stat().st_size for p in (HERE / folder).iterdir())
        print(f"recordings/{folder}: {size / 1e6:.1f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
