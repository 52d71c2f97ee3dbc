"""The planning benchmark's runs and their summary (`bench_plan.py` parses the command line).

Every run (problem × planner × seed) is its own process (`plan_child.py`, isolated: OMPL takes one
seed per process); `--jobs` of them at a time. Each run's figures are one JSON line; the summary is
a table per problem and planner: solved and verified out of the runs, the median time to the first
verified solution, the median final cost, its ratio to the best cost (of a reference file, e.g. a
`--budget-factor 10` run, else of these runs), and the median duration over distance / top speed.
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterable, Iterator
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any, TextIO

import problems as table

CHILD = Path(__file__).resolve().parent / "plan_child.py"
#: seconds a child may take beyond its time limit (start-up, building the model's library, the check)
SLACK = 180.0


def tasks(names: Iterable[str], planners: Iterable[str], seeds: Iterable[int]) -> list[tuple[str, str, int]]:
    return [(name, planner, seed) for name in names for planner in planners for seed in seeds]


def run_one(scenario: Path, planner: str, seed: int, limit: float, engine: str, folder: Path) -> dict[str, Any]:
    """One run in a child process: its figures, or a failed run that says why."""
    job = {"scenario": str(scenario), "planner": planner, "seed": seed, "time": limit, "engine": engine}
    command = [sys.executable, "-I", str(CHILD), json.dumps(job)]
    began = time.perf_counter()
    try:
        done = subprocess.run(command, capture_output=True, text=True, cwd=folder, timeout=limit + SLACK, check=False)
    except subprocess.TimeoutExpired:
        return {"solved": False, "error": f"the child did not finish within {limit + SLACK:g} s"}
    lines = done.stdout.strip().splitlines()
    try:
        found = json.loads(lines[-1])
    except (IndexError, json.JSONDecodeError):
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        return {"solved": False, "error": f"the child exited {done.returncode}: {tail}"}
    found.setdefault("solved", False)
    found["process_wall"] = time.perf_counter() - began
    return found


def run(
    names: list[str],
    planners: list[str],
    seeds: list[int],
    limit: float,
    engine: str,
    mode: str,
    jobs: int,
    out: TextIO,
) -> list[dict[str, Any]]:
    """Every run, each line written to `out` as it finishes; the records. The problems are written
    into a private temporary folder (another run at the same time writes its own), the children
    run in an empty one."""
    todo = tasks(names, planners, seeds)
    records: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory(prefix="bench-plan-") as private:
        paths = table.write(Path(private) / "problems", mode)
        empty = Path(private) / "work"
        empty.mkdir()
        pool = ThreadPoolExecutor(max_workers=jobs)

        def one(task: tuple[str, str, int]) -> dict[str, Any]:
            name, planner, seed = task
            figures = run_one(paths[name], planner, seed, limit, engine, empty)
            figures["seed_taken"] = figures.pop("seed", None)  # the seed OMPL took (None: it could not)
            return {"problem": name, "planner": planner, "seed": seed, "mode": mode, "budget": limit, **figures}

        futures = [pool.submit(one, task) for task in todo]
        try:
            for i, future in enumerate(futures, 1):
                record = future.result()
                records.append(record)
                out.write(json.dumps(record) + "\n")
                out.flush()
                verdict = "solved" if record["solved"] else "NOT solved"
                detail = record.get("error") or f"{record.get('time', 0):.2f} s, cost {record.get('cost', 0):.4g}"
                which = f"{record['problem']} {record['planner']} seed {record['seed']}"
                print(f"[{i}/{len(todo)}] {which}: {verdict} ({detail})", file=sys.stderr, flush=True)
        except KeyboardInterrupt:  # Ctrl-C: no new runs (the running children had it too); the runs so far
            print(f"interrupted: {len(records)} of {len(todo)} runs done", file=sys.stderr, flush=True)
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    return records


def read(paths: Iterable[str | Path]) -> list[dict[str, Any]]:
    found = []
    for path in paths:
        for line in Path(path).read_text(encoding="utf-8").splitlines():
            if line.strip():
                found.append(json.loads(line))
    return found


def best_costs(records: Iterable[dict[str, Any]]) -> dict[str, float]:
    """The lowest final cost of a solved (verified) run per problem."""
    best: dict[str, float] = {}
    for r in records:
        if r.get("solved") and r.get("cost") is not None:
            best[r["problem"]] = min(best.get(r["problem"], float("inf")), r["cost"])
    return best


def median_costs(records: Iterable[dict[str, Any]]) -> dict[str, float]:
    """The median final cost of the solved (verified) runs per problem (e.g. today's first solutions)."""
    costs: dict[str, list[float]] = {}
    for r in records:
        if r.get("solved") and r.get("cost") is not None:
            costs.setdefault(r["problem"], []).append(r["cost"])
    return {problem: statistics.median(values) for problem, values in costs.items()}


def _median(values: list[float]) -> float | None:
    return statistics.median(values) if values else None


def _fmt(value: float | None, spec: str = ".3g", suffix: str = "") -> str:
    return "—" if value is None else f"{value:{spec}}{suffix}"


def rows(
    records: list[dict[str, Any]], reference: dict[str, float] | None = None, baseline: dict[str, float] | None = None
) -> Iterator[dict[str, Any]]:
    """One row per problem and planner, in the order first seen; then one per planner over all problems.
    `reference`: the best cost per problem (default: of `records`); `baseline`: a median cost per
    problem to compare with (`gain`: the median of baseline over each solved run's cost)."""
    baseline = baseline or {}
    best = reference if reference is not None else best_costs(records)
    bounds = {name: p.lower_bound for name, p in table.problems().items()}
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in records:
        groups.setdefault((r["problem"], r["planner"]), []).append(r)
    for planner in dict.fromkeys(r["planner"] for r in records):
        groups.setdefault(("all", planner), []).extend(r for r in records if r["planner"] == planner)
    for (problem, planner), runs in groups.items():
        solved = [r for r in runs if r["solved"]]
        cost = _median([r["cost"] for r in solved])
        ratios = [r["cost"] / best[r["problem"]] for r in solved if best.get(r["problem"])]
        durations = [r["duration"] / bounds[r["problem"]] for r in solved if r["problem"] in bounds]
        gains = [baseline[r["problem"]] / r["cost"] for r in solved if r["problem"] in baseline and r["cost"] > 0]
        yield {
            "problem": problem,
            "planner": planner,
            "runs": len(runs),
            "solved": len(solved),
            "first_time": _median([r["first_time"] for r in solved]),
            "cost": cost if problem != "all" else None,
            "best": best.get(problem),
            "ratio": _median(ratios),
            "duration_ratio": _median(durations),
            "gain": _median(gains),
        }


def summary(
    records: list[dict[str, Any]], reference: dict[str, float] | None = None, baseline: dict[str, float] | None = None
) -> str:
    """The table (Markdown) of `rows`: medians over the solved and verified runs."""
    head = (
        "| problem | planner | solved+verified | median time to first verified [s] | median final cost | best cost |"
        " median cost / best | median duration / (distance / top speed) |"
    )
    head += " baseline's median cost / cost |" if baseline else ""
    lines = [head, "|---|---|---|---|---|---|---|---|" + ("---|" if baseline else "")]
    for row in rows(records, reference, baseline):
        lines.append(
            f"| {row['problem']} | {row['planner']} | {row['solved']}/{row['runs']} | {_fmt(row['first_time'])} |"
            f" {_fmt(row['cost'], '.4g')} | {_fmt(row['best'], '.4g')} | {_fmt(row['ratio'], '.2f', '×')} |"
            f" {_fmt(row['duration_ratio'], '.2f', '×')} |"
            + (f" {_fmt(row['gain'], '.2f', '×')} |" if baseline else "")
        )
    phased = list(phase_rows(records))
    if phased:
        lines += [
            "",
            "| problem | planner | median cost after planner | after shortcut | after optimize |"
            " shortcut / optimize made it cheaper |",
            "|---|---|---|---|---|---|",
        ]
        for row in phased:
            lines.append(
                f"| {row['problem']} | {row['planner']} | {_fmt(row['planner_cost'], '.4g')} |"
                f" {_fmt(row['shortcut_cost'], '.4g')} | {_fmt(row['optimize_cost'], '.4g')} |"
                f" {row['shortcut_helped']}/{row['solved']} / {row['optimize_helped']}/{row['solved']} |"
            )
    errors = sorted({r["error"] for r in records if r.get("error")})
    lines += [f"\nerror: {e}" for e in errors[:10]]
    return "\n".join(lines) + "\n"


PHASES = ("planner", "shortcut", "optimize")


def _phase_costs(record: dict[str, Any]) -> dict[str, float]:
    """The cost after each phase of a run (the best verified plan so far), by phase name."""
    found = {}
    for phase in record.get("phases") or []:
        if isinstance(phase, dict) and isinstance(phase.get("cost"), int | float):
            found[phase.get("name")] = float(phase["cost"])
    return found


def phase_rows(records: list[dict[str, Any]]) -> Iterator[dict[str, Any]]:
    """Per problem and planner with solved runs that report phases: the median cost after each phase
    over those runs, and in how many a phase made the plan cheaper than the phase before."""
    groups: dict[tuple[str, str], list[dict[str, float]]] = {}
    for r in records:
        costs = _phase_costs(r)
        if r.get("solved") and all(name in costs for name in PHASES):
            groups.setdefault((r["problem"], r["planner"]), []).append(costs)
    for (problem, planner), runs in groups.items():
        yield {
            "problem": problem,
            "planner": planner,
            "solved": len(runs),
            **{f"{name}_cost": _median([c[name] for c in runs]) for name in PHASES},
            "shortcut_helped": sum(c["shortcut"] < c["planner"] for c in runs),
            "optimize_helped": sum(c["optimize"] < c["shortcut"] for c in runs),
        }
