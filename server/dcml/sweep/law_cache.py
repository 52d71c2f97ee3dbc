"""The tracking laws a worker made, kept for its next tasks: a robustness sweep over uncertainty draws
(seeds, runs, spreads) tracks one reference with one law in every run, and making it (a plan, the
reference simulated again, the Riccati pass) takes seconds where a study of it may take less.

A law is kept per (model, the scenario as the track job reads it: everything but its [uncertainty]
table), so a run that changes anything the law depends on ([track], [plan] with its seed, the start,
the parameters, the actions) makes its own. A plan without a seed is never kept: it cannot be
repeated, and each run plans again as it did before. A small LRU; one lock, for a worker with threads."""

from __future__ import annotations

import dataclasses
import threading
from collections import OrderedDict
from typing import TYPE_CHECKING

from .. import scenario as scenarios
from ..language import Model

if TYPE_CHECKING:
    from ..control.tracking import TrackResult

#: Laws kept per worker process (a BART law with its reference is a few MB at most).
SIZE = 8
_kept: OrderedDict[tuple[str, str, str], TrackResult] = OrderedDict()
_lock = threading.Lock()
#: How many laws this process made through `tracked` (what the tests count).
builds = 0


def tracked(scenario: scenarios.Scenario, model: Model) -> TrackResult:
    """The track job's result for the scenario (`jobs.track.track`), made once per key in this process."""
    global builds
    from ..jobs import track as track_job

    key = _key(scenario, model)
    if key is not None:
        with _lock:
            if key in _kept:
                _kept.move_to_end(key)
                return _kept[key]
    result = track_job.track(scenario, model)
    with _lock:
        builds += 1
        if key is not None:
            _kept[key] = result
            while len(_kept) > SIZE:
                _kept.popitem(last=False)
    return result


def clear() -> None:
    with _lock:
        _kept.clear()


def _key(scenario: scenarios.Scenario, model: Model) -> tuple[str, str, str] | None:
    """What the law depends on, as text (the scenario's data is plain values, so its repr is them); None
    for a reference that cannot be repeated (a plan without a seed)."""
    from ..jobs.track import source

    plan = scenario.tables.get("plan")
    if source(scenario) == "plan" and getattr(plan, "seed", None) is None:
        return None
    tables = {name: table for name, table in scenario.tables.items() if name != "uncertainty"}
    inputs = dataclasses.replace(scenario, tables=tables, origins={})
    return (model.name, model.text, repr(inputs))
