"""The gesture eval's protocol: detections matched to labelled action points, scores summed.

- A detection of class c matches a labelled action point of class c within the tolerance; each
  action point matches at most once and each detection at most once (the matching is maximal:
  detections in time order each take the earliest free action point in their window).
- Labels whose gesture is not in the class map are negatives. Each moment of a sequence belongs
  to its nearest label in time; the moments of negative labels (the whole sequence when it has no
  mapped label) are the negative time, and a detection of a mapped class there that matches no
  action point is a false trigger.
- Precision counts every detection of c; latency is detection time - action point, over matches.
"""

from __future__ import annotations

import itertools
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field


@dataclass(frozen=True, kw_only=True)
class ClassCounts:
    """One class's matches over one or more sequences."""

    true_positives: int = 0
    false_positives: int = 0
    false_negatives: int = 0
    latencies_s: tuple[float, ...] = ()  # [s] detection - action point, per match

    def __add__(self, other: ClassCounts) -> ClassCounts:
        return ClassCounts(
            true_positives=self.true_positives + other.true_positives,
            false_positives=self.false_positives + other.false_positives,
            false_negatives=self.false_negatives + other.false_negatives,
            latencies_s=self.latencies_s + other.latencies_s,
        )

    @property
    def precision(self) -> float | None:
        detections = self.true_positives + self.false_positives
        return self.true_positives / detections if detections else None

    @property
    def recall(self) -> float | None:
        labelled = self.true_positives + self.false_negatives
        return self.true_positives / labelled if labelled else None

    @property
    def f1(self) -> float | None:
        """2 TP / (2 TP + FP + FN): 0 for a class never detected, or only falsely; None for one
        with neither labels nor detections."""
        counted = 2 * self.true_positives + self.false_positives + self.false_negatives
        return 2 * self.true_positives / counted if counted else None

    @property
    def latency_ms_median(self) -> float | None:
        return 1e3 * statistics.median(self.latencies_s) if self.latencies_s else None


@dataclass(frozen=True, kw_only=True)
class Score:
    """Scores over one or more sequences."""

    classes: Mapping[str, ClassCounts] = field(default_factory=dict)
    false_triggers: int = 0
    negative_s: float = 0.0  # [s]

    def __add__(self, other: Score) -> Score:
        names = list(dict.fromkeys([*self.classes, *other.classes]))
        empty = ClassCounts()
        return Score(
            classes={c: self.classes.get(c, empty) + other.classes.get(c, empty) for c in names},
            false_triggers=self.false_triggers + other.false_triggers,
            negative_s=self.negative_s + other.negative_s,
        )

    @property
    def false_triggers_per_min(self) -> float | None:
        return 60.0 * self.false_triggers / self.negative_s if self.negative_s > 0 else None


def match_times(
    labels: Sequence[float], detections: Sequence[float], tolerance_s: float
) -> list[tuple[int, int]]:
    """Maximal one-to-one matching of detections to labels within the tolerance, as index pairs.

    Every window [d - tol, d + tol] has the same width, so taking detections in time order and
    giving each the earliest free label in its window matches as many as any matching can.
    """
    label_order = sorted(range(len(labels)), key=lambda i: labels[i])
    taken = [False] * len(labels)
    pairs = []
    for d in sorted(range(len(detections)), key=lambda i: detections[i]):
        for li in label_order:
            if taken[li] or labels[li] < detections[d] - tolerance_s:
                continue
            if labels[li] > detections[d] + tolerance_s:
                break
            taken[li] = True
            pairs.append((li, d))
            break
    return pairs


def score_sequence(
    *,
    labels: Sequence[tuple[float, str]],  # ([s], gesture label), e.g. (12.3, "G1")
    detections: Sequence[tuple[float, str]],  # ([s], class), e.g. (12.4, "start")
    class_map: Mapping[str, str],  # gesture label -> class
    span_s: tuple[float, float],  # [s] the sequence's first and last frame
    tolerance_s: float,  # [s]
) -> Score:
    """One sequence scored by the protocol in this module's docstring."""
    classes = list(dict.fromkeys(class_map.values()))
    detections = [d for d in detections if d[1] in classes]
    matched: set[int] = set()
    counts = {}
    for c in classes:
        label_t = [t for t, g in labels if class_map.get(g) == c]
        index = [i for i, d in enumerate(detections) if d[1] == c]
        pairs = match_times(label_t, [detections[i][0] for i in index], tolerance_s)
        matched.update(index[d] for _, d in pairs)
        counts[c] = ClassCounts(
            true_positives=len(pairs),
            false_positives=len(index) - len(pairs),
            false_negatives=len(label_t) - len(pairs),
            latencies_s=tuple(detections[index[d]][0] - label_t[li] for li, d in pairs),
        )
    ordered = sorted(labels)
    negative_s = _negative_time(ordered, class_map, span_s)
    false_triggers = sum(
        1
        for i, (t, _) in enumerate(detections)
        if i not in matched and _is_negative_moment(t, ordered, class_map)
    )
    return Score(classes=counts, false_triggers=false_triggers, negative_s=negative_s)


def _nearest(t: float, ordered: Sequence[tuple[float, str]]) -> str:
    return min(ordered, key=lambda label: abs(label[0] - t))[1]


def _is_negative_moment(
    t: float, ordered: Sequence[tuple[float, str]], class_map: Mapping[str, str]
) -> bool:
    return not ordered or _nearest(t, ordered) not in class_map


def _negative_time(
    ordered: Sequence[tuple[float, str]], class_map: Mapping[str, str], span_s: tuple[float, float]
) -> float:
    start, end = span_s
    if not ordered:
        return max(end - start, 0.0)
    # Each label owns the moments nearer to it than to its neighbours (cut at the midpoints).
    cuts = [start, *((a[0] + b[0]) / 2 for a, b in itertools.pairwise(ordered)), end]
    total = 0.0
    for (_, gesture), lo, hi in zip(ordered, cuts[:-1], cuts[1:], strict=True):
        if gesture not in class_map:
            total += max(min(hi, end) - max(lo, start), 0.0)
    return total
