"""Closing the loop: tracking controllers along a reference trajectory (`law.TrackingLaw`, the
one shape every consumer reads: the closed-loop simulation, Monte Carlo, the exported code).

    from dcml.control import track
    result = track(model, plan_result, dt=0.1, offset={"y": 0.2})   # the README's "Tracking"
    result.summary(), result.csv_text(), result.plot("track.png")

`reference` makes the reference (a plan's or a schedule's actions re-simulated on the law's steps),
`lqr` the law (the time-varying LQR over the generated step's sensitivities), `closed_loop` runs it
(in C, `native_loop`, or with NumPy), `tracking` puts them together and `tracking_plot` draws them.
This module imports nothing until one of its names is used (the scenario reader takes
`track_request`'s plain data without NumPy).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .law import TrackingLaw
    from .tracking import TrackError, TrackResult, track

__all__ = ["TrackError", "TrackResult", "TrackingLaw", "track"]
_HOME = {"TrackError": "tracking", "TrackResult": "tracking", "TrackingLaw": "law", "track": "tracking"}


def __getattr__(name: str) -> Any:
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib import import_module

    return getattr(import_module(f".{_HOME[name]}", __name__), name)
