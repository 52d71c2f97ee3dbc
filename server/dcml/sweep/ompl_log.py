"""A plan sweep's runs in OMPL's benchmark log format (`ompl::tools::Benchmark::saveResultsToStream`),
one log per problem, so that OMPL's `ompl_benchmark_statistics.py` turns them into a database for
Planner Arena.

The log: the library and version, the experiment's name, host and start, the setup (the scenario's
text) between `<<<|` and `|>>>`, the seed, the time and memory limits, the runs per planner, the total
time, the planner status enum, then each planner: its name, its common properties (`key = value`, here
the sweep's values that are the same for all its runs), its run properties (`name TYPE`), and its runs,
one line each with every value followed by `; `, and a closing `.`. A planner is an OMPL planner with
one setting of the sweep's values other than the seed (the seeds are its repeated runs). Rows with an
error (a run that never planned) are left out.
"""

from __future__ import annotations

import datetime
import math
import socket
from collections import defaultdict
from typing import Any

from .. import __version__

#: OMPL's PlannerStatus words, in the order of its enum (`status ENUM` holds the index).
STATUS = (
    "Unknown status",
    "Invalid start",
    "Invalid goal",
    "Unrecognized goal type",
    "Timeout",
    "Approximate solution",
    "Exact solution",
    "Crash",
    "Abort",
)
#: run property → the row's column and how it is written
PROPERTIES: tuple[tuple[str, str, str], ...] = (
    ("time REAL", "time", "real"),
    ("solved BOOLEAN", "solved", "bool"),
    ("approximate solution BOOLEAN", "exact", "not"),
    ("solution difference REAL", "goal_distance", "real"),
    ("solution length REAL", "path_length", "real"),
    ("solution segments INTEGER", "controls", "int"),
    ("correct solution BOOLEAN", "check_passed", "bool"),
    ("graph states INTEGER", "tree_size", "int"),
    ("status ENUM", "status", "status"),
    ("propagations INTEGER", "propagations", "int"),
    ("cost REAL", "cost", "real"),
    ("path duration REAL", "duration", "real"),
    ("seed INTEGER", "seed", "int"),
)


def _one_line(text: Any) -> str:
    return " ".join(str(text).split())


def _cell(value: Any, kind: str) -> str:
    if value is None:
        return ""
    if kind == "real":
        return repr(float(value)) if math.isfinite(float(value)) else "nan"
    if kind == "bool":
        return "1" if value else "0"
    if kind == "not":
        return "0" if value else "1"
    if kind == "int":
        return str(int(value))
    return str(STATUS.index(value) if value in STATUS else 0)


def text(
    experiment: str,
    setup: str,
    rows: list[dict[str, Any]],
    keys: tuple[str, ...],
    *,
    started: datetime.datetime,
    total_time: float,
    time_limit: float,
    seed: int = 0,
) -> str:
    """The log of one problem's `rows` (a plan sweep's rows; `keys`: the sweep's varied values)."""
    planners: dict[str, list[dict[str, Any]]] = defaultdict(list)
    settings: dict[str, dict[str, Any]] = {}
    for row in rows:
        if row.get("error") is not None:
            continue
        varied = {k: row.get(k) for k in keys if k != "plan.seed"}
        name = f"control_{row.get('planner')}"
        if any(k != "plan.planner" for k in varied):
            name += " (" + ", ".join(f"{k}={row[k]}" for k in varied if k != "plan.planner") + ")"
        planners[_one_line(name)].append(row)
        settings[_one_line(name)] = varied
    limit = max((row.get("plan.time_limit") or 0 for runs in planners.values() for row in runs), default=0)
    limit = max(limit, time_limit)
    lines = [
        f"DCML version {__version__}",
        f"Experiment {'_'.join(experiment.split())}",  # one word: OMPL's reader takes the line's last
        f"Running on {socket.gethostname() or 'UNKNOWN'}",
        f"Starting at {started.isoformat(timespec='seconds')}",
        "<<<|",
        *(f" {line}" if line.startswith("|>>>") else line for line in setup.splitlines()),
        "|>>>",
        f"{seed} is the random seed",
        f"{float(limit):g} seconds per run",
        "-1 MB per run",
        f"{max((len(r) for r in planners.values()), default=0)} runs per planner",
        f"{total_time:g} seconds spent to collect the data",
        "1 enum type",
        "status|" + "|".join(STATUS),
        f"{len(planners)} planners",
    ]
    for name, runs in planners.items():
        common = sorted(settings[name].items())
        lines += [name, f"{len(common)} common properties"]
        lines += [f"{_one_line(k)} = {_one_line(v)}" for k, v in common]
        lines += [f"{len(PROPERTIES)} properties for each run", *(p for p, _, _ in PROPERTIES)]
        lines.append(f"{len(runs)} runs")
        lines += ["".join(f"{_cell(row.get(column), kind)}; " for _, column, kind in PROPERTIES) for row in runs]
        lines.append(".")
    return "\n".join(lines) + "\n"
