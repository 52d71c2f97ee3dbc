"""A time limit the analysis checks between its steps (between two Lie brackets, two rank
computations, two simplified constraints): SymPy cannot be interrupted, so the limit is
cooperative and a step under way finishes first."""

from __future__ import annotations

import time


class Deadline:
    def __init__(self, seconds: float) -> None:
        self.seconds = seconds
        self._end = time.monotonic() + seconds

    def expired(self) -> bool:
        return time.monotonic() >= self._end

    def describe(self) -> str:
        """`deadline 5 s`, as a partial answer names it."""
        return f"deadline {self.seconds:g} s"
