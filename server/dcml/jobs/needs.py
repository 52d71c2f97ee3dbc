"""Whether the libraries a job needs are installed, asked before any work (without importing them)."""

from __future__ import annotations

import importlib.util
from collections.abc import Iterable


def first_missing(names: Iterable[str]) -> str | None:
    """The first of `names` that cannot be imported, or None when all can."""
    for name in names:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            return name
    return None
