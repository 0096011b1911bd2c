"""Behaviours: one module per way of working, and the always-on safety filter."""
