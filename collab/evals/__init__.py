"""Evaluation suites behind `collab eval NAME` (one module each)."""
