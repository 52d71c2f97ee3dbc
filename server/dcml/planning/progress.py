"""A progress bar for a plan on a terminal: how much of the time limit has run, and the planner's
propagations so far (tqdm, imported only when standard error is a terminal; without tqdm, none)."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tqdm import tqdm


class TerminalBar:
    """`progress(fraction, message)` for `dcml.planning.plan`, drawing on standard error only when it is
    a terminal; a context manager that clears the bar at the end."""

    def __init__(self) -> None:
        self.bar: tqdm | None = None

    def __enter__(self) -> TerminalBar:
        stream = sys.stderr
        try:
            terminal = stream is not None and stream.isatty()
        except (ValueError, OSError):  # a closed stream
            terminal = False
        if terminal:
            try:
                from tqdm import tqdm
            except ImportError:
                return self
            self.bar = tqdm(total=100, unit="%", file=stream, leave=False, bar_format="{l_bar}{bar}| {desc}")
        return self

    def __call__(self, fraction: float, message: str) -> None:
        if self.bar is not None:
            self.bar.n = round(100 * fraction)
            self.bar.set_description_str(message, refresh=False)
            self.bar.refresh()

    def __exit__(self, *exc: object) -> None:
        if self.bar is not None:
            self.bar.close()
