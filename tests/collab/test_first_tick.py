"""The first ticks run on compiled kernels loaded beforehand, as a 1 kHz link needs."""

from __future__ import annotations

import sys

from numba.core.dispatcher import Dispatcher

from collab.config import load_session_config
from collab.session import build_simulated_session

PACKAGES = ("collab", "perception", "behaviours", "speech")


def kernels() -> list[Dispatcher]:
    found: dict[int, Dispatcher] = {}
    for name, module in list(sys.modules.items()):
        if module is None or name.split(".")[0] not in PACKAGES:
            continue
        for value in vars(module).values():
            if isinstance(value, Dispatcher):
                found[id(value)] = value
    return list(found.values())


def test_the_first_ticks_load_no_compiled_kernel() -> None:
    """The default session's first 0.1 s (its first depth frame, skeleton, audio, contact
    physics): every kernel they call was loaded while the session was built."""
    session = build_simulated_session(load_session_config(None).with_overrides(duration_s=0.1))
    before = {id(k): len(k.overloads) for k in kernels()}
    assert len(before) > 20  # the kernels of the renderer, depth space, checks, physics, ...
    summary = session.run()
    assert summary.ticks == 100 and summary.depth_frames >= 3
    loaded = [k.py_func.__qualname__ for k in kernels() if len(k.overloads) != before.get(id(k), 0)]
    assert loaded == []
