"""The one error type of the project, at the bottom so every floor can raise it."""

from __future__ import annotations


class CollabError(Exception):
    """Something the user can fix: a bad file, a bad option, a missing model.

    The message says what was wrong and what would be valid.
    """
