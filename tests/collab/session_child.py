"""`collab run` that crashes: `python tests/collab/session_child.py CRASH_S ARGS...` runs
`collab run ARGS...` with the fusion of commands raising once the session is CRASH_S [s] in (a
bug in the loop's own logic, which the session shell does not catch); test_kill.py checks what
the crash leaves."""

from __future__ import annotations

import sys

from collab.cli import main
from collab.fusion import Command, Fusion

CRASH_S = float(sys.argv[1])
_update = Fusion.update


def crashing_update(self: Fusion, t: float) -> list[Command]:
    if t >= CRASH_S:
        raise RuntimeError(f"scripted crash at {t:.3f} s")
    return _update(self, t)


if __name__ == "__main__":
    Fusion.update = crashing_update  # type: ignore[method-assign]
    sys.exit(main(sys.argv[2:]))
