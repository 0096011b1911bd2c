"""The one validation helper of the config dataclasses."""

from __future__ import annotations


def require(condition: bool, message: str) -> None:
    """Raise ValueError(message) unless condition holds (the loader adds the file and key)."""
    if not condition:
        raise ValueError(message)
