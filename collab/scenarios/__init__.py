"""Scenarios shipped with collab (TOML files; `collab run NAME`)."""
