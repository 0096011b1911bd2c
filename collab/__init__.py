"""collab: a runtime for safe human-robot collaboration (the application floor)."""

from perception.errors import CollabError

__version__ = "0.1.0"

__all__ = ["CollabError", "__version__"]
