"""Robot models shipped with collab (URDF plus body description)."""

from __future__ import annotations

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent
LWR4 = MODELS_DIR / "lwr4.toml"

__all__ = ["LWR4", "MODELS_DIR"]
