"""The generator's gestures as keyframed arm goals: one script per built-in, distractor or custom.

A script gives, for a person and a random draw, the wrist goal and elbow pole of each arm at
keyframe times (body frame: x forward, y left, z up, origin on the floor between the feet), the
time of the action point, and for `point` the target. `gesture_generator` interpolates and poses
the body.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from collab.sim.gesture_body import Person
from perception.skeleton import Joint

FloatArray = np.ndarray
Goals = dict[str, tuple[FloatArray, FloatArray]]  # side -> (wrist goal, elbow pole), body frame
_SIGN = {"left": 1.0, "right": -1.0}


@dataclass(frozen=True, kw_only=True)
class World:
    """Where the scene is, in the person's body frame, and how long poses are held."""

    table_z: float  # [m] the table top in the body frame
    robot: FloatArray  # [m] (3,) the robot base in the body frame
    hold_s: float | None = None  # [s] how long a held gesture is held; None: drawn per script


def _hold(w: World, rng: np.random.Generator, low: float, high: float) -> float:
    return rng.uniform(low, high) if w.hold_s is None else w.hold_s


@dataclass(frozen=True, kw_only=True)
class Script:
    """One gesture's keyframes and its action point."""

    keyframes: list[tuple[float, Goals]]  # ([s] time of arrival, goals)
    action_s: float | None  # [s] the action point
    target_m: FloatArray | None = None  # [m] in the body frame


def _aim(
    person: Person, side: str, direction: tuple[float, float, float], fraction: float
) -> FloatArray:
    d = np.array([direction[0], _SIGN[side] * direction[1], direction[2]])
    return person.shoulder(side) + fraction * person.reach_m * d / np.linalg.norm(d)


def _pole(side: str, forward: float, out: float, up: float) -> FloatArray:
    return np.array([forward, _SIGN[side] * out, up])


def _rest(person: Person, side: str) -> tuple[FloatArray, FloatArray]:
    return _aim(person, side, (0.03, 0.08, -1.0), 0.98), _pole(side, -0.3, 0.5, 0.0)


def _both_rest(person: Person) -> Goals:
    return {side: _rest(person, side) for side in ("left", "right")}


def _with(person: Person, **arms: tuple[FloatArray, FloatArray]) -> Goals:
    goals = _both_rest(person)
    goals.update(arms)
    return goals


def _start(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    spread = rng.uniform(0.25, 0.6) * amp  # how wide the V above the head is
    forward = rng.uniform(0.0, 0.35)  # some lift in front of the body, some at the side
    side_pose, top = {}, {}
    for side in ("left", "right"):
        side_pose[side] = (_aim(person, side, (forward, 1.0, 0.0), 1.0), _pole(side, 0, 0, -1))
        top[side] = (_aim(person, side, (0.15, spread, 1.0), 1.0), _pole(side, 0, 0, -1))
    rest = _both_rest(person)
    hold = _hold(w, rng, 0.0, 0.9)  # some lift and lower in one swing
    keys = [(0.0, rest), (0.5, side_pose), (0.9, top), (0.9 + hold, top)]
    keys += [(1.3 + hold, side_pose), (1.8 + hold, rest)]
    return Script(keyframes=keys, action_s=0.9)


def _stop(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    head = person.rest_pose()[Joint.HEAD]
    h = person.height_m
    on_head = {}
    # From behind the crown to the front of the head (some people hold their forehead).
    forward = rng.uniform(-0.03, 0.05) * h
    for side in ("left", "right"):
        goal = head + np.array([forward, _SIGN[side] * 0.05 * h, rng.uniform(0.03, 0.06) * h])
        on_head[side] = (goal, _pole(side, -0.2, 1.0, 0.2))
    rest = _both_rest(person)
    hold = _hold(w, rng, 0.8, 1.5)
    keys = [(0.0, rest), (0.7, on_head), (0.7 + hold, on_head), (1.4 + hold, rest)]
    return Script(keyframes=keys, action_s=0.7)


def _point(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    side = str(rng.choice(["left", "right"]))
    target = np.array([rng.uniform(0.5, 1.1), _SIGN[side] * rng.uniform(-0.1, 0.5), w.table_z])
    head = person.rest_pose()[Joint.HEAD]
    shoulder = person.shoulder(side)
    # The hand on the eye-target line, at arm's length from the shoulder (a straight arm).
    u = (target - head) / np.linalg.norm(target - head)
    length = person.reach_m + person.hand_m
    m = head - shoulder
    along = -(m @ u) + math.sqrt((m @ u) ** 2 - m @ m + length**2)
    hand = head + along * u
    wrist = shoulder + (hand - shoulder) * person.reach_m / length
    aimed = _with(person, **{side: (wrist, _pole(side, 0, 1, -1))})
    rest = _both_rest(person)
    hold = _hold(w, rng, 1.0, 1.6)
    keys = [(0.0, rest), (0.8, aimed), (0.8 + hold, aimed), (1.5 + hold, rest)]
    return Script(keyframes=keys, action_s=0.8, target_m=target)


def _handover(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    side = str(rng.choice(["left", "right"]))
    toward = w.robot - person.shoulder(side)
    toward[2] = 0.0
    toward /= np.linalg.norm(toward)
    drop = rng.uniform(0.2, 0.35)  # the hand below the shoulder, in reaches
    out = rng.uniform(0.6, 0.72) * amp  # ahead of the shoulder, the elbow bent, in reaches
    goal = person.shoulder(side) + person.reach_m * (out * toward - np.array([0.0, 0.0, drop]))
    held = _with(person, **{side: (goal, _pole(side, 0, 0.3, -1))})
    rest = _both_rest(person)
    hold = _hold(w, rng, 1.0, 1.6)
    keys = [(0.0, rest), (0.8, held), (0.8 + hold, held), (1.5 + hold, rest)]
    return Script(keyframes=keys, action_s=0.8)


def _wave(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    side = str(rng.choice(["left", "right"]))
    period = rng.uniform(0.4, 0.7)  # [s] one swing there and back
    swing = 0.35 * amp  # in reaches, sideways either side of the centre
    pole = _pole(side, 0.2, 1.0, -0.6)
    raised = [
        _with(person, **{side: (_aim(person, side, (0.25, 0.35 + dy, 0.85), 0.85), pole)})
        for dy in (0.0, swing, -swing)
    ]
    rest = _both_rest(person)
    keys = [(0.0, rest), (0.7, raised[0])]
    t = 0.7
    for k in range(5):
        t += period / 2
        keys.append((t, raised[1 + k % 2]))
    keys += [(t + 0.3, raised[0]), (t + 1.0, rest)]
    # The first swing starts from the centre: its turn is the first reversal.
    return Script(keyframes=keys, action_s=keys[4][0])


def _idle(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    rest = _both_rest(person)
    forward = (_aim(person, "left", (0.3, 0.1, -1.0), 0.95), _pole("left", -0.3, 0.5, 0.0))
    shift = _with(person, left=forward)
    return Script(keyframes=[(0.0, rest), (1.5, shift), (3.0, rest)], action_s=None)


def _scratch_head(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    side = str(rng.choice(["left", "right"]))
    head = person.rest_pose()[Joint.HEAD]
    goal = head + np.array([0.0, _SIGN[side] * 0.06, 0.05]) * person.height_m
    up = _with(person, **{side: (goal, _pole(side, -0.2, 1.0, 0.2))})
    rest = _both_rest(person)
    return Script(keyframes=[(0.0, rest), (0.7, up), (2.0, up), (2.7, rest)], action_s=None)


def _goggles(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    """Both hands held round the eyes, like goggles: close to the head but in front of it."""
    head = person.rest_pose()[Joint.HEAD]
    h = person.height_m
    eyes = {}
    for side in ("left", "right"):
        goal = head + np.array([rng.uniform(0.06, 0.09), _SIGN[side] * 0.035, -0.03]) * h
        eyes[side] = (goal, _pole(side, 0.2, 0.6, -1.0))
    rest = _both_rest(person)
    return Script(keyframes=[(0.0, rest), (0.7, eyes), (2.0, eyes), (2.7, rest)], action_s=None)


def _reach_up(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    side = str(rng.choice(["left", "right"]))
    top = _with(person, **{side: (_aim(person, side, (0.2, 0.3, 1.0), 1.0), _pole(side, 0, 0, -1))})
    rest = _both_rest(person)
    return Script(keyframes=[(0.0, rest), (0.8, top), (1.8, top), (2.6, rest)], action_s=None)


def _beat(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    """Both arms raised in a V above the head and beaten forward and down and back up, again
    and again, like drumming on the air (MSRC-12's "beat both")."""
    spread = rng.uniform(0.3, 0.6)
    dip = rng.uniform(0.4, 0.7)  # how far forward the straight arms drop between beats
    period = rng.uniform(0.4, 0.6)  # [s] one beat, down and up
    top, low, side_pose = {}, {}, {}
    for side in ("left", "right"):
        pole = _pole(side, 0, 0, -1)
        top[side] = (_aim(person, side, (0.15, spread, 1.0), 1.0), pole)
        low[side] = (_aim(person, side, (0.15 + dip, spread, 1.0 - 0.5 * dip), 1.0), pole)
        side_pose[side] = (_aim(person, side, (0.1, 1.0, 0.0), 1.0), pole)
    rest = _both_rest(person)
    hover = rng.uniform(0.0, 0.1)  # [s] at the top of each beat
    keys: list[tuple[float, Goals]] = [(0.0, rest), (0.5, side_pose), (0.9, top)]
    t = 0.9
    for _ in range(int(rng.integers(3, 6))):
        keys += [(t + hover, top), (t + hover + period / 2, low), (t + hover + period, top)]
        t += hover + period
    keys += [(t + 0.4, side_pose), (t + 0.9, rest)]
    return Script(keyframes=keys, action_s=None)


def _shoot(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    """Both hands together, arms straight out in front at shoulder height, aiming; then a recoil
    that flicks them up to above the head and back (MSRC-12's "shoot")."""
    h = person.height_m
    rise = rng.uniform(0.7, 0.85)  # the recoil's height, in reaches above the shoulder
    aimed, recoil = {}, {}
    for side in ("left", "right"):
        pole = _pole(side, 0, 1, -1)
        shoulder = person.shoulder(side)
        together = np.array([0.0, _SIGN[side] * 0.01 * h, 0.0]) - np.array([0, shoulder[1], 0])
        out = shoulder + together + np.array([0.95 * person.reach_m, 0.0, 0.0])
        up = shoulder + together + person.reach_m * np.array([math.sqrt(1 - rise**2), 0, rise])
        aimed[side] = (out, pole)
        recoil[side] = (up, pole)
    rest = _both_rest(person)
    keys = [(0.0, rest), (0.6, aimed), (0.8, aimed), (1.0, recoil), (1.3, aimed), (1.9, rest)]
    return Script(keyframes=keys, action_s=None)


def _clap(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    h = person.height_m
    together, apart = {}, {}
    for side in ("left", "right"):
        pole = _pole(side, -0.3, 1.0, -0.5)
        together[side] = (np.array([0.14 * h, _SIGN[side] * 0.01 * h, 0.66 * h]), pole)
        apart[side] = (np.array([0.12 * h, _SIGN[side] * 0.14 * h, 0.66 * h]), pole)
    rest = _both_rest(person)
    keys = [(0.0, rest), (0.6, apart)]
    for k in range(4):
        keys += [(0.85 + 0.5 * k, together), (1.1 + 0.5 * k, apart)]
    keys.append((keys[-1][0] + 0.6, rest))
    return Script(keyframes=keys, action_s=None)


def _circle(person: Person, rng: np.random.Generator, amp: float, w: World) -> Script:
    """The right hand draws a circle in front of the chest, in the body's frontal plane."""
    h = person.height_m
    radius = rng.uniform(0.09, 0.12) * h * amp
    centre = np.array([0.25 * h, -0.08 * h, 0.7 * h])
    pole = _pole("right", -0.3, 1.0, -0.5)
    rest = _both_rest(person)
    keys: list[tuple[float, Goals]] = [(0.0, rest)]
    t = 0.5
    for k in range(9):  # from the bottom, once round
        a = -math.pi / 2 + 2 * math.pi * k / 8
        goal = centre + radius * np.array([0.0, math.cos(a), math.sin(a)])
        keys.append((t, _with(person, right=(goal, pole))))
        t += 0.15
    keys.append((t + 0.5, rest))
    return Script(keyframes=keys, action_s=keys[-2][0])


SCRIPTS: dict[str, Callable[[Person, np.random.Generator, float, World], Script]] = {
    "start": _start,
    "stop": _stop,
    "point": _point,
    "handover": _handover,
    "wave": _wave,
    "idle": _idle,
    "walk": _idle,
    "scratch_head": _scratch_head,
    "goggles": _goggles,
    "reach_up": _reach_up,
    "clap": _clap,
    "beat": _beat,
    "shoot": _shoot,
    "circle": _circle,
}
