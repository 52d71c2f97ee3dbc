"""What one run of a sweep does on a worker, and the table of jobs a run can do.

A task is plain data: the run (its values and where they were written), the problem's texts (the
scenario's and the model's: a worker on another machine reads none of our files) and the job's name.
The run's values go into the scenario's TOML document by dotted key, as the command line's options
go over a scenario, and the scenario is read from that document with each value's origin, so a bad
value is named where the sweep file gave it. The task never raises: a mistake, a numerical failure
or a bug is the row's `error`, the figures left empty.

A job is an entry of `JOBS`: its figures (the table's columns, given the problems' models), the
function that runs it on a bound scenario and returns those figures, and whether its runs make an
OMPL benchmark log. `robustness` is a tracking law's Monte Carlo (`dcml track` with an `[uncertainty]`
table): its success shares and tracking errors, open loop and closed loop.
"""

from __future__ import annotations

import copy
import functools
import os
import socket
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import scenario as scenarios
from ..language import Analyzer, Model
from .sweep_file import Problem, Run

#: The longest error message kept in a row.
MAX_ERROR = 600


@dataclass(frozen=True)
class Job:
    name: str
    columns: Callable[[list[Model]], list[str]]  # the job's figures, in the table's order
    run: Callable[[scenarios.Scenario, Model], dict[str, Any]]
    needs: tuple[str, ...]  # the libraries it imports (asked before a sweep starts)
    extra: str
    ompl_log: bool = False
    #: binds a scenario without running it (ScenarioError): each grid value is checked so before any run
    check: Callable[[scenarios.Scenario, Model], Any] | None = None


# -- simulate -----------------------------------------------------------------------------------
SIMULATE_FIGURES = ["engine", "method", "t_end", "steps", "nfev", "wall_time", "stopped", "stopped_at", "distance"]


def simulate_columns(models: list[Model]) -> list[str]:
    names: list[str] = []
    for model in models:
        names += [f"final.{c.name}" for c in model.configs if f"final.{c.name}" not in names]
    return [*SIMULATE_FIGURES, *names]


def simulate(scenario: scenarios.Scenario, model: Model) -> dict[str, Any]:
    from ..jobs import simulate as simulate_job

    setup = scenarios.bind_simulation(scenario, model)
    done = simulate_job.run(model, setup)
    trajectory = done.trajectory
    figures: dict[str, Any] = {
        "engine": trajectory.engine,
        "method": trajectory.method,
        "t_end": setup.t_end,
        "steps": trajectory.steps,
        "nfev": trajectory.nfev,
        "wall_time": trajectory.wall_time,
        "stopped": done.stopped is not None,
        "stopped_at": float(trajectory.t[-1]) if done.stopped is not None and len(trajectory) else None,
        "distance": distance(trajectory, setup),
    }
    figures.update({f"final.{name}": float(value) for name, value in trajectory.final.items()})
    return figures


def distance(trajectory: Any, setup: scenarios.Setup) -> float | None:
    """The path's length in the plane, as `dcml simulate` says it, on arrays (a run's points in Python
    took longer than a native run of BART itself)."""
    import numpy as np

    x, y = setup.plot.x, setup.plot.y
    if x is None or y is None:
        return None
    points = np.column_stack([np.asarray(trajectory[x], float), np.asarray(trajectory[y], float)])
    points = points[np.isfinite(points).all(axis=1)]
    return float(np.hypot(*np.diff(points, axis=0).T).sum()) if len(points) > 1 else 0.0


# -- plan ---------------------------------------------------------------------------------------
PLAN_FIGURES = [
    "solved",
    "exact",
    "status",
    "planner",
    "time",
    "propagations",
    "tree_size",
    "path_length",
    "duration",
    "goal_distance",
    "cost",
    "phase",
    "engine",
    "seed",
    "steps",
    "controls",
    "stopped",
    "check_passed",
    "max_deviation",
    "reaches_goal",
    "clear_of_obstacles",
    "constraints_satisfied",
]


def plan(scenario: scenarios.Scenario, model: Model) -> dict[str, Any]:
    from ..jobs import plan as plan_job

    summary = plan_job.plan(scenario, model).summary()
    check = summary["check"]
    figures = {name: summary.get(name) for name in PLAN_FIGURES}
    figures["controls"] = len(summary["controls"])
    figures.update(
        check_passed=check["passed"],
        max_deviation=check["max_deviation"],
        reaches_goal=check["reaches_goal"],
        clear_of_obstacles=check["clear_of_obstacles"],
        constraints_satisfied=check["constraints_satisfied"],
    )
    return figures


# -- robustness ---------------------------------------------------------------------------------
#: A robustness run: the scenario tracked (`dcml track`'s reference and law), then the Monte Carlo of
#: its [uncertainty] table, open loop against closed loop; each loop's figures prefixed by its name.
ROBUSTNESS_FIGURES = ["reference", "runs", "seed", "delay", "engine", "steps", "dt", "tracked_final"]
LOOP_FIGURES = [
    "success_share",
    "failures",
    "final_error.mean",
    "final_error.p95",
    "final_error.worst",
    "peak_error.mean",
    "peak_error.p95",
    "peak_error.worst",
    "seconds",
]
LOOPS = {"open": "open loop", "closed": "closed loop"}


def robustness_columns(models: list[Model]) -> list[str]:
    return [*ROBUSTNESS_FIGURES, *(f"{short}.{name}" for short in LOOPS for name in LOOP_FIGURES)]


def robustness(scenario: scenarios.Scenario, model: Model) -> dict[str, Any]:
    """The track job's law, then the study; the error is the position error in the plane when the
    model has one (as `dcml track` prints), else the weighted norm."""
    from ..jobs import track as track_job
    from .law_cache import tracked as tracked_law

    tracked = tracked_law(scenario, model)  # the law of an earlier run with the same inputs, if any
    summary = track_job.study(scenario, model, tracked).summary()
    plane = tracked.summary()["plane_error"]
    figures: dict[str, Any] = {
        "reference": tracked.summary()["reference"],
        "runs": summary["runs"],
        "seed": summary["seed"],
        "delay": summary["delay_steps"],
        "engine": summary["engine"],
        "steps": summary["steps"],
        "dt": summary["dt"],
        "tracked_final": None if plane is None else plane["final"],
    }
    for short, name in LOOPS.items():
        loop = summary["loops"].get(name)
        if loop is None:  # no gains: no closed loop
            continue
        error = loop["position_error"] or loop["error"]
        figures[f"{short}.success_share"] = loop["success_share"]
        figures[f"{short}.failures"] = "; ".join(f"{cause}: {n}" for cause, n in loop["failures"].items()) or None
        for when in ("final", "peak"):
            for stat in ("mean", "p95", "worst"):
                figures[f"{short}.{when}_error.{stat}"] = error[when][stat]
        figures[f"{short}.seconds"] = loop["seconds"]
    return figures


def check_robustness(scenario: scenarios.Scenario, model: Model) -> Any:
    """The [uncertainty] table against the model, and the [track] table's names."""
    from ..control.track_request import TrackRequest
    from ..scenario.track_table import check_names
    from ..scenario.uncertainty_table import bind

    check_names(scenario, scenario.tables.get("track") or TrackRequest(), model)
    return bind(scenario, model)


#: job name → what it does.
def bind_plan(scenario: scenarios.Scenario, model: Model) -> Any:
    from ..scenario.plan_binding import bind_plan as bind

    return bind(scenario, model)


JOBS: dict[str, Job] = {
    "simulate": Job(
        "simulate", simulate_columns, simulate, ("numpy", "scipy", "sympy"), "sim", check=scenarios.bind_simulation
    ),
    "plan": Job(
        "plan", lambda models: list(PLAN_FIGURES), plan, ("numpy", "scipy", "ompl"), "plan", True, check=bind_plan
    ),
    "robustness": Job(
        "robustness", robustness_columns, robustness, ("numpy", "scipy", "sympy"), "sim", check=check_robustness
    ),
}


# -- the task -----------------------------------------------------------------------------------
#: The columns every row has before the run's values and the job's figures.
HEAD = ["key", "run", "problem"]
TAIL = ["error", "worker", "task_time"]


def columns(job: Job, keys: tuple[str, ...], models: list[Model]) -> list[str]:
    """The table's columns: the run, its values, what went wrong, where and how long, the job's figures."""
    return [*HEAD, *keys, *TAIL, *job.columns(models)]


def run_task(job_name: str, run: Run, problem: Problem) -> dict[str, Any]:
    """Run one run (on a worker): the table's row, as plain data."""
    started = time.perf_counter()
    _isolate()
    row: dict[str, Any] = {"key": run.key, "run": run.index, "problem": run.problem, **run.values}
    try:
        row.update(JOBS[job_name].run(*scenario_and_model(run, problem)))
        row["error"] = None
    except scenarios.ScenarioError as e:
        row["error"] = e.message
    except Exception as e:  # a numerical failure (SimulationError, PlanError) or a bug: the row says which
        message = getattr(e, "message", None) or f"{type(e).__name__}: {e}"
        row["error"] = message if isinstance(message, str) else str(message)
    if row["error"] is not None:
        row["error"] = " ".join(row["error"].split())[:MAX_ERROR]
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    row["task_time"] = time.perf_counter() - started
    return row


def run_tasks(job_name: str, runs: list[Run], problem: Problem) -> list[dict[str, Any]]:
    """Several runs of one problem in one task, their rows in order."""
    return [run_task(job_name, run, problem) for run in runs]


def scenario_and_model(run: Run, problem: Problem) -> tuple[scenarios.Scenario, Model]:
    """The problem's scenario with the run's values over it, and its model (from the texts alone)."""
    document = copy.deepcopy(_document(problem.text, problem.shown))
    for key, value in run.values.items():
        _put(document, key, value, run.origins[key], problem.shown)
    scenario = scenarios.from_document(document, problem.shown, _folder(), run.origins)
    models = _models(problem.model_text, problem.model_shown)
    return scenario, scenarios.choose_model(scenario, list(models), problem.model_shown)


def _put(document: dict[str, Any], key: str, value: Any, origin: str, shown: str) -> None:
    """`value` at the dotted `key` of the scenario's document (an action given holds throughout, as
    `-u` does: the schedule's entries for it are dropped)."""
    parts = key.split(".")
    table = document
    for depth, part in enumerate(parts[:-1]):
        inner = table.setdefault(part, {})
        if not isinstance(inner, dict):
            place = ".".join(parts[: depth + 1])
            raise scenarios.ScenarioError(
                origin, None, f"`{place}` of {shown} is not a table", "vary a key inside a table"
            )
        table = inner
    table[parts[-1]] = value
    if parts[0] == "actions" and len(parts) == 2 and isinstance(document["actions"].get("schedule"), list):
        for entry in document["actions"]["schedule"]:
            if isinstance(entry, dict):
                entry.pop(parts[1], None)


@functools.lru_cache(maxsize=16)
def _document(text: str, shown: str) -> dict[str, Any]:
    """The scenario's TOML, parsed once per worker and text (each run changes a copy)."""
    return scenarios.parse(text, shown)


@functools.lru_cache(maxsize=16)
def _models(text: str, shown: str) -> tuple[Model, ...]:
    """The model file's models, checked once per worker and text; refused with its first error."""
    document = Analyzer().analyze(text)
    errors = [d for d in document.diagnostics if d.is_error]
    if errors:
        first = errors[0]
        raise scenarios.ScenarioError(
            f"{shown}:{first.span.line + 1}:{first.span.column + 1}",
            None,
            first.message,
            "fix the model first (dcml check)",
        )
    return tuple(document.models)


@functools.cache
def _folder() -> Path:
    """A private, empty folder: where the paths a scenario names would lead (nowhere of ours)."""
    return Path(tempfile.mkdtemp(prefix="dcml-sweep-run-"))


@functools.cache
def _isolate() -> None:
    """Once per worker process: nothing of a workspace on `sys.path` (a worker started by hand in a
    project folder has it there: `dask worker` puts the current folder first). Our own workers start
    isolated already (`cluster`)."""
    try:
        here = {os.path.realpath(os.getcwd())}
    except OSError:
        here = set()
    sys.path[:] = [p for p in sys.path if p and os.path.isabs(p) and os.path.realpath(p) not in here]
