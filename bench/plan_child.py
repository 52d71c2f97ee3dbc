"""One run of the planning benchmark (`bench_plan.py`), in a process of its own: OMPL takes one seed per
process. Started isolated (`python -I`, in an empty folder: nothing of the current folder or of
this script's on `sys.path`) with the checkout's `server/` put first explicitly.

    python -I bench/plan_child.py '{"scenario": …, "planner": "rrt", "seed": 1, "time": 30, "engine": "auto"}'

Prints one JSON line: the run's figures read from the `PlanResult` (`record`), or {"error": …}.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

SERVER = Path(__file__).resolve().parents[1] / "server"


def record(result: Any) -> dict[str, Any]:
    """The figures of one plan. Solved: the result says so (the independent check passed on an exact
    solution, or on the optimizer's plan from a near miss: `solved_by`).
    The cost is the result's `cost` when it has one (the optimizing pipeline's), else the duration
    (the default objective is time); `phases` are kept as they come, when there are any."""
    duration = result.times[-1] if result.times else 0.0
    cost = getattr(result, "cost", None)
    phases = _plain(getattr(result, "phases", None))
    first = _first_verified(phases)
    return {
        "solved": bool(result.solved),
        "solved_by": getattr(result, "solved_by", None) if result.solved else None,
        "exact": bool(result.exact),
        "verified": bool(result.check.passed),
        "status": result.status,
        "time": result.time,
        "first_time": first if first is not None else result.time,
        "duration": duration,
        "cost": cost if isinstance(cost, int | float) and math.isfinite(cost) else duration,
        "cost_source": "PlanResult.cost" if isinstance(cost, int | float) else "duration",
        "path_length": None if math.isnan(result.path_length) else result.path_length,
        "propagations": result.propagations,
        "tree_size": result.tree_size,
        "goal_distance": result.goal_distance,
        "engine": result.engine,
        "seed": result.seed,
        "note": result.note,
        "first_problem": result.check.first_problem,
        "phases": phases,
    }


def _first_verified(phases: Any) -> float | None:
    """The time until the first phase that reports a verified plan ended, when phases say so: the
    phases' times added up to it (each phase's `time` is its own; a near miss is verified only by
    the optimizer, after the planner's whole time)."""
    if not isinstance(phases, list):
        return None
    spent = 0.0
    for phase in phases:
        if not isinstance(phase, dict):
            continue
        for key in ("elapsed", "at"):  # an elapsed time since the start, where a result gives one
            if phase.get("verified") and isinstance(phase.get(key), int | float):
                return float(phase[key])
        if isinstance(phase.get("time"), int | float):
            spent += float(phase["time"])
        if phase.get("verified") or phase.get("passed"):
            return spent
    return None


def _plain(value: Any) -> Any:
    """JSON-able data of whatever the result holds (dataclasses, tuples, mappings, numbers)."""
    if value is None or isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if hasattr(value, "summary"):
        return _plain(value.summary())
    return str(value)


def main() -> int:
    job = json.loads(sys.argv[1])
    sys.path.insert(0, str(SERVER))
    from dcml.jobs import plan_scenario

    wall, cpu = time.perf_counter(), time.process_time()
    try:
        result = plan_scenario(
            job["scenario"], planner=job["planner"], time_limit=job["time"], seed=job["seed"], engine=job["engine"]
        )
    except Exception as e:  # a scenario the planner refuses (ScenarioError, PlanError): a failed run, said why
        print(json.dumps({"error": f"{type(e).__name__}: {getattr(e, 'message', None) or e}"}))
        return 1
    figures = record(result)
    figures["wall"] = time.perf_counter() - wall
    figures["cpu"] = time.process_time() - cpu
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
