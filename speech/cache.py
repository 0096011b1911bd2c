"""A user cache for what is slow to build and fully determined by its inputs (garbage lists)."""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def user_cache_dir() -> Path:
    """`$XDG_CACHE_HOME/collab`, else `~/.cache/collab`."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "collab"


def file_stamp(path: Path) -> str:
    """A file as a cache key part: its path, size and modification time."""
    st = path.stat()
    return f"{path.resolve()}:{st.st_size}:{st.st_mtime_ns}"


def cached_lines(
    folder: Path, name: str, key_parts: list[str], build: Callable[[], list[str]]
) -> list[str]:
    """Lines from `folder/name-<hash of key_parts>.txt`, built and written there when missing.

    The cache is an optimization only: a folder that cannot be written is left alone (the lines
    are built every time), and the file is written atomically, so a reader never sees half of it.
    """
    digest = hashlib.sha256("\n".join(key_parts).encode()).hexdigest()[:20]
    path = folder / f"{name}-{digest}.txt"
    try:
        return path.read_text().splitlines()
    except OSError:
        pass
    lines = build()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=folder, delete=False, suffix=".tmp") as f:
            f.write("".join(f"{line}\n" for line in lines))
        os.replace(f.name, path)
    except OSError:
        pass
    return lines
