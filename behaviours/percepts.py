"""The latest percepts a behaviour reads at each control cycle."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from behaviours.command import JointReference
from perception.contact import ContactPercept
from perception.depth_perception import DepthPercept
from perception.person import PersonPercept
from perception.robot import JointState

FloatArray = np.ndarray


@dataclass(frozen=True, kw_only=True)
class Percepts:
    """Everything perceived at time t, as the behaviours and the mode guards see it."""

    t: float  # [s]
    joints: JointState  # measured joint state
    reference: JointReference  # the reference the arm is tracking (the commanded state)
    tool_pose: FloatArray  # 4x4 pose of the tool in W at the reference
    depth: DepthPercept | None = None  # the latest depth-space percept (None before the first)
    contact: ContactPercept | None = None  # the contact estimator's view, when it runs
    person: PersonPercept | None = None  # the latest tracked person (None: nobody seen yet)
    faults: tuple[str, ...] = ()  # sensors the watchdogs find faulty now
