"""The gripper: whether the tool holds an object, shared by the behaviours that change it."""

from __future__ import annotations

from dataclasses import dataclass

GRIPS = ("close", "open")  # what a task waypoint may do once its dwell is over


@dataclass(kw_only=True)
class Gripper:
    """The task closes it at a grasp waypoint and opens it at a release one; the contactless
    behaviour opens it when it hands the object over or puts it down, and hands nothing over
    while it holds nothing."""

    holding: bool = True
