"""Benchmarks behind `collab bench NAME` (one module each; each prints a table or JSON)."""
