"""The native engine (being written)."""

from __future__ import annotations


def unavailable() -> str | None:
    return "not built yet"
