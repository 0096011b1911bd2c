"""Small SVG plots the project makes itself (no plotting library): histograms."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

FloatArray = np.ndarray


def histogram_svg(
    values: FloatArray,
    *,
    bins: int = 40,
    title: str,
    x_label: str,
    markers: Sequence[tuple[float, str]] = (),  # vertical lines (x, label)
    width: int = 640,
    height: int = 320,
) -> str:
    """An SVG histogram of `values`, with labelled vertical markers."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    lo = min([float(values.min()) if len(values) else 0.0] + [x for x, _ in markers])
    hi = max([float(values.max()) if len(values) else 1.0] + [x for x, _ in markers])
    if hi <= lo:
        hi = lo + 1.0
    counts, edges = np.histogram(values, bins=bins, range=(lo, hi))
    left, right, top, bottom = 60, 20, 40, 50
    plot_w, plot_h = width - left - right, height - top - bottom
    top_count = max(int(counts.max()), 1) if len(counts) else 1

    def x_of(v: float) -> float:
        return left + (v - lo) / (hi - lo) * plot_w

    parts = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        'font-family="sans-serif" font-size="12">',
        f'<rect width="{width}" height="{height}" fill="white"/>',
        f'<text x="{width / 2}" y="20" text-anchor="middle" font-size="14">{title}</text>',
    ]
    for count, a, b in zip(counts, edges[:-1], edges[1:], strict=True):
        h = count / top_count * plot_h
        parts.append(
            f'<rect x="{x_of(a):.1f}" y="{top + plot_h - h:.1f}" '
            f'width="{max(x_of(b) - x_of(a) - 1, 0.5):.1f}" height="{h:.1f}" fill="#4a7fb5"/>'
        )
    parts.append(
        f'<line x1="{left}" y1="{top + plot_h}" x2="{left + plot_w}" y2="{top + plot_h}" '
        'stroke="black"/>'
    )
    parts.append(f'<line x1="{left}" y1="{top}" x2="{left}" y2="{top + plot_h}" stroke="black"/>')
    for tick in np.linspace(lo, hi, 6):
        parts.append(
            f'<text x="{x_of(tick):.1f}" y="{top + plot_h + 16}" text-anchor="middle">'
            f"{tick:.3f}</text>"
        )
    parts.append(
        f'<text x="{left + plot_w / 2}" y="{height - 10}" text-anchor="middle">{x_label}</text>'
    )
    parts.append(f'<text x="{left - 8}" y="{top + 4}" text-anchor="end">{top_count}</text>')
    parts.append(f'<text x="{left - 8}" y="{top + plot_h}" text-anchor="end">0</text>')
    for x, label in markers:
        parts.append(
            f'<line x1="{x_of(x):.1f}" y1="{top}" x2="{x_of(x):.1f}" y2="{top + plot_h}" '
            'stroke="#c0392b" stroke-dasharray="4 3"/>'
        )
        parts.append(f'<text x="{x_of(x) + 4:.1f}" y="{top + 12}" fill="#c0392b">{label}</text>')
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


def write_svg(path: Path, text: str) -> None:
    path.write_text(text)
