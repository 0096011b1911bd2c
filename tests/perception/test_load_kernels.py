"""`load_kernels` compiles what a depth frame runs: the first frame's tick is not the slow one."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# In a fresh process (numba keeps the versions it compiled or loaded per process): after
# load_kernels, the first frames, with and without the hand left out, add no compiled version.
PROGRAM = """
import gc
import numpy as np
from numba.core.registry import CPUDispatcher
from perception.depth_perception import DepthPerception, load_kernels
from collab.benchmarks.scenes import hand_near_tool

load_kernels()
scene = hand_near_tool(0)
perception = DepthPerception(
    camera=scene.cell.camera.camera, robot=scene.robot, background=scene.background
)
frame, _ = scene.frame(scene.tool() + np.array([0.2, 0.0, 0.0]))

def versions():
    return {
        d.py_func.__module__ + "." + d.py_func.__qualname__: len(d.signatures)
        for d in gc.get_objects()
        if isinstance(d, CPUDispatcher) and d.py_func.__module__.startswith("perception.")
    }

before = versions()
perception.update(frame, scene.q)
hand = scene.tool()[None] + 0.2
perception.update(frame, scene.q, allowed=(hand, 0.15), allowed_points=np.array([5, 6, 7]))
after = versions()
print(sorted(name for name, n in after.items() if n != before.get(name, 0)))
"""


def test_the_first_depth_frames_compile_nothing() -> None:
    done = subprocess.run(
        [sys.executable, "-c", PROGRAM], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]", done.stdout
