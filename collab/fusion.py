"""Multimodal fusion: gestures and voice commands in, one stream of commands out.

- Each input proposes a command: a gesture by GESTURE_COMMANDS (an enrolled gesture by the
  mapping given), a voice intent by VOICE_COMMANDS (a rejected utterance proposes nothing, and
  says so in the notes).
- A deictic voice command ("put it there", "go there") takes its target from a pointing gesture
  within `deictic_window_s` of the end of speech, before or after it; without one it is dropped.
  A pointing gesture that is no command of its own (`pointed`: the session's decisions took it
  for the person reaching) still gives a deictic command its target.
- A command waits `conflict_window_s` before it is issued, so that the other modality can agree
  or disagree; `stop`, the safest, is issued at once. When the two modalities propose different
  commands within the window the safer wins (SAFETY, safest first) and the other is dropped;
  when they propose the same, one command is issued with both as its inputs. A `stop` also
  drops the commands of its own modality still waiting whose input came before it ("resume,
  stop now" said to a stopped robot is no resume).
- Every issued command carries the inputs it came from; every decision is a line in `notes`.
Pure and deterministic: times are the inputs' own, `update(t)` issues what is due at t.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # the recognizer's import is heavy (numba); fusion only reads its events
    from perception.gestures import GestureEvent

#: What each gesture asks for (wave: "come here", the robot follows the hand).
GESTURE_COMMANDS: Mapping[str, str] = {
    "start": "start_collaboration",
    "stop": "stop_collaboration",
    "point": "point",
    "handover": "handover",
    "wave": "follow",
}
#: What each voice intent asks for (speech/commands.toml names the intents).
VOICE_COMMANDS: Mapping[str, str] = {
    "start_collaboration": "start_collaboration",
    "stop_collaboration": "stop_collaboration",
    "stop": "stop",
    "resume": "resume",
    "follow": "follow",
    "handover": "handover",
    "release": "taken",
    "left": "nudge",
    "right": "nudge",
    "up": "nudge",
    "down": "nudge",
    "go_there": "point",
    "put_there": "place",
}
#: What an enrolled gesture may ask for (collaboration gesture_commands): the commands that need
#: nothing more than the gesture (point, place and nudge need a target or a direction).
GESTURE_COMMAND_NAMES = (
    "start_collaboration",
    "stop_collaboration",
    "stop",
    "resume",
    "follow",
    "handover",
    "taken",
)
DEICTIC = ("go_there", "put_there")
#: Safest first: when the modalities disagree, the command earlier in this list wins.
SAFETY: tuple[str, ...] = (
    "stop",
    "stop_collaboration",
    "taken",
    "resume",
    "nudge",
    "point",
    "place",
    "handover",
    "follow",
    "start_collaboration",
)
IMMEDIATE = ("stop",)
#: [s] a point that was no command is a deictic command's target only once this long has
#: passed after the speech, the nearest in time then (a hand reaching, or held low, reads as
#: pointing too: one from before had taken the place of the point the person made after)
IGNORED_POINT_WAIT_S = 1.0


@dataclass(frozen=True, kw_only=True)
class VoiceInput:
    """An accepted utterance as fusion sees it (speech's VoiceEvent, less the audio details)."""

    intent: str | None  # None: rejected
    text: str
    confidence: float  # [0, 1]
    t: float  # [s] the end of speech


@dataclass(frozen=True, kw_only=True)
class FusionConfig:
    conflict_window_s: float = 0.4  # [s] a command waits this long for the other modality
    deictic_window_s: float = 2.0  # [s] a "there" binds to a point this near in time

    def __post_init__(self) -> None:
        if self.conflict_window_s < 0 or self.deictic_window_s < 0:
            raise ValueError("fusion windows must be >= 0 [s]")


@dataclass(frozen=True, kw_only=True)
class Command:
    """A fused command: what to do, when it was decided, and the inputs it came from."""

    name: str  # a mode event (start_collaboration, stop_collaboration, stop, resume) or a
    # contactless command (point, place, handover, follow, nudge, taken)
    t: float  # [s] when it was issued
    inputs: tuple[str, ...]  # "gesture point at 3.20 s", 'voice "put it there" at 3.90 s'
    input_t: float  # [s] when its (first) input happened: the action point, the end of speech
    data: Mapping[str, Any] = field(default_factory=dict)  # target_m, direction

    @property
    def sources(self) -> str:
        return "+".join(sorted({i.split()[0] for i in self.inputs}))


@dataclass(kw_only=True)
class _Candidate:
    name: str
    modality: str  # "gesture" or "voice"
    t: float  # [s] when the input happened
    label: str
    data: dict[str, Any]
    deictic: bool = False
    weak: bool = False  # a point that was no command: a target only from near in time


def _rank(name: str) -> int:
    return SAFETY.index(name) if name in SAFETY else len(SAFETY)


class Fusion:
    def __init__(
        self,
        config: FusionConfig | None = None,
        gesture_commands: Mapping[str, str] | None = None,  # enrolled gestures' commands
    ) -> None:
        self.config = config or FusionConfig()
        extra = dict(gesture_commands or {})
        if set(extra) & set(GESTURE_COMMANDS):
            raise ValueError(f"built-in gestures have their own commands: {sorted(extra)}")
        if set(extra.values()) - set(GESTURE_COMMAND_NAMES):
            raise ValueError(f"a gesture can ask for {', '.join(GESTURE_COMMAND_NAMES)}")
        self.gesture_commands: dict[str, str] = {**GESTURE_COMMANDS, **extra}
        self.notes: list[str] = []  # decisions since the caller last emptied it
        self._pending: list[_Candidate] = []
        self._points: list[_Candidate] = []  # recent pointing gestures, for deictic binding
        self._issued: list[tuple[_Candidate, Command]] = []  # recent, for late conflicts

    def gesture(self, event: GestureEvent) -> None:
        name = self.gesture_commands.get(event.gesture)
        label = f"gesture {event.gesture} at {event.t:.2f} s"
        if name is None:
            self.notes.append(f"{label}: no command")
            return
        data: dict[str, Any] = {}
        if "target_m" in event.params:
            data["target_m"] = tuple(float(v) for v in event.params["target_m"])
        candidate = _Candidate(name=name, modality="gesture", t=event.t, label=label, data=data)
        if event.gesture == "point":
            self._points.append(candidate)
        self._offer(candidate)

    def pointed(self, event: GestureEvent) -> None:
        """A pointing gesture that is no command: only a target for "put it there" or "go there"
        (IGNORED_POINT_WAIT_S after the speech, the nearest in time)."""
        if "target_m" not in event.params:
            return
        target = tuple(float(v) for v in event.params["target_m"])
        label = f"gesture point at {event.t:.2f} s"
        self._points.append(
            _Candidate(name="point", modality="gesture", t=event.t, label=label,
                       data={"target_m": target}, weak=True)
        )  # fmt: skip

    def voice(self, event: VoiceInput) -> None:
        label = f'voice "{event.text}" at {event.t:.2f} s'
        if event.intent is None:
            self.notes.append(f"{label}: rejected ({event.confidence:.2f})")
            return
        name = VOICE_COMMANDS.get(event.intent)
        if name is None:
            self.notes.append(f"{label}: intent {event.intent} asks for no command")
            return
        data: dict[str, Any] = {}
        if name == "nudge":
            data["direction"] = event.intent
        candidate = _Candidate(
            name=name,
            modality="voice",
            t=event.t,
            label=label,
            data=data,
            deictic=event.intent in DEICTIC,
        )
        self._offer(candidate)

    def update(self, t: float) -> list[Command]:
        """The commands due at time t [s]."""
        cfg = self.config
        out: list[Command] = []
        for candidate in list(self._pending):
            if candidate.deictic and not self._bind(candidate, t):
                continue
            due = candidate.name in IMMEDIATE or t >= candidate.t + cfg.conflict_window_s
            if due and candidate in self._pending:
                self._pending.remove(candidate)
                out.append(self._issue(candidate, t))
        horizon = t - max(cfg.conflict_window_s, cfg.deictic_window_s)
        # a point is kept as long as speech it may bind to can wait: up to the window after it
        # (the speech), and the window after that (the speech's wait for a point)
        kept = t - 2.0 * cfg.deictic_window_s - IGNORED_POINT_WAIT_S
        self._points = [p for p in self._points if p.t >= kept]
        self._issued = [(c, k) for c, k in self._issued if c.t >= horizon]
        return out

    # --- helpers -------------------------------------------------------------------------------

    def _offer(self, candidate: _Candidate) -> None:
        """Settle agreement and conflict with what the other modality said within the window;
        a stop takes back what is still waiting from before it."""
        window = self.config.conflict_window_s
        if candidate.name in IMMEDIATE:  # (the other modality's: a conflict, below)
            same = [c for c in self._pending if c.modality == candidate.modality]
            for before in [c for c in same if c.t <= candidate.t]:
                self._pending.remove(before)
                self.notes.append(
                    f"fusion: {before.label} ({before.name}) dropped: {candidate.label} came after"
                )
        others = [
            c
            for c in self._pending + [c for c, _ in self._issued]
            if c.modality != candidate.modality and abs(c.t - candidate.t) <= window
        ]
        for other in others:
            if other.name == candidate.name:
                if other in self._pending:  # agreement: one command, both inputs
                    other.label = f"{other.label} + {candidate.label}"
                    other.data = {**candidate.data, **other.data}
                    self.notes.append(f"fusion: {other.label} agree on {other.name}")
                else:
                    self.notes.append(f"fusion: {candidate.label} agrees with {other.name}, issued")
                return
            if other.deictic or candidate.deictic:
                continue  # a deictic command and a point do not conflict: they combine
            safer, lost = (
                (other, candidate)
                if _rank(other.name) <= _rank(candidate.name)
                else (
                    candidate,
                    other,
                )
            )
            self.notes.append(
                f"fusion: conflict {other.label} ({other.name}) vs {candidate.label} "
                f"({candidate.name}): {safer.name} wins, the safer"
            )
            if lost is candidate:
                return
            if lost in self._pending:
                self._pending.remove(lost)
        self._pending.append(candidate)

    def _bind(self, candidate: _Candidate, t: float) -> bool:
        """Give a deictic command its target from a point near in time; False while waiting."""
        window = self.config.deictic_window_s
        near = [p for p in self._points if abs(p.t - candidate.t) <= window]
        if t < candidate.t + min(IGNORED_POINT_WAIT_S, window):
            near = [p for p in near if not p.weak]
        if near:
            point = min(near, key=lambda p: (p.weak, abs(p.t - candidate.t)))
            candidate.data["target_m"] = point.data["target_m"]
            candidate.label = f"{candidate.label} + {point.label}"
            candidate.deictic = False
            self._points.remove(point)  # one point, one place
            if point in self._pending:  # the point is absorbed into the deictic command
                self._pending.remove(point)
            self.notes.append(f"fusion: {candidate.label} -> {candidate.name} at the point")
            return True
        if t > candidate.t + window:
            self._pending.remove(candidate)
            self.notes.append(f"fusion: {candidate.label} dropped: no pointing within {window} s")
        return False

    def _issue(self, candidate: _Candidate, t: float) -> Command:
        command = Command(
            name=candidate.name,
            t=t,
            inputs=tuple(candidate.label.split(" + ")),
            input_t=candidate.t,
            data=dict(candidate.data),
        )
        self._issued.append((candidate, command))
        return command
