"""The one error a simulation raises: what went wrong, where (the equation), when and in which state."""

from __future__ import annotations

from collections.abc import Mapping


class SimulationError(Exception):
    """A simulation that cannot start or cannot go on. `message` is one line naming the place and
    the fix; `equation` is the label of the equation at fault ("d(x)", "theta") or None; `time` the
    time it happened at (None before the start); `state` every configuration's value then (empty
    when unknown)."""

    def __init__(
        self,
        message: str,
        *,
        equation: str | None = None,
        time: float | None = None,
        state: Mapping[str, float] | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.equation = equation
        self.time = time
        self.state = dict(state or {})

    def __str__(self) -> str:
        return self.message


def describe_state(state: Mapping[str, float], limit: int = 12) -> str:
    """`x=0.1, y=2` for a message (the first `limit` names)."""
    items = [f"{name}={value:.6g}" for name, value in list(state.items())[:limit]]
    if len(state) > limit:
        items.append("…")
    return ", ".join(items)
