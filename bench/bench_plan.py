"""Benchmarks of the planning layer (targets and figures in bench/README.md).

The benchmark of standard kinodynamic problems (issue 22; the problems: bench/problems), every run
in its own process, JSON lines of every run and a summary table:

    python bench/bench_plan.py                                 # every problem × planner, seeds 1-10, 30 s
    python bench/bench_plan.py --discs --planners kpiece,rrt,est --seeds 1-3 --time 10 --jobs 1
    python bench/bench_plan.py --budget-factor 10 --out ref.jsonl   # the reference: 10× the budget
    python bench/bench_plan.py --summarize runs.jsonl --reference ref.jsonl
    python bench/bench_plan.py --write-problems DIR [--discs]  # the models and scenarios, to read

`--discs`: the problems as today's planner reads them (discs over the boxes, the workspace's edges
as walls, goal tolerances folded into one), for a baseline before the scenario keys of issue 22.

The earlier rows (propagations per second, the examples' seeds, the validity check's time):

    python bench/bench_plan.py --rows            # every row (about two minutes)
    python bench/bench_plan.py --rows --quick    # shorter runs, 3 seeds
    python bench/bench_plan.py --checks          # row 3 only

Rows:
1. Propagations per second on BART (examples/bart-plan.toml) with KPIECE for a fixed time: the
   native propagator (the model's C and the planner's validity in C, one ctypes call per step) vs
   the Python RK4 fallback (the generated Python, validity by `PlanningProblem.valid`): target ≥ 3×.
2. The median planning time over 5 seeds of each example scenario (each seed in its own process:
   OMPL takes one seed per process), with how many seeds were solved and passed the check.
3. The time per validity check at 10, 2,000 and 100,000 obstacles (small circles: filling the upper
   part of the differential drive's room, the lower part free; clustered in a small square with one
   far away; on a line; uniform random states): the native checker (one ctypes call, which alone
   costs about 1.5 µs) and `PlanningProblem.valid` in Python.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "server"))

from dcml.jobs import plan_scenario  # noqa: E402

EXAMPLES = ROOT / "examples"
BART = EXAMPLES / "bart-plan.toml"
DRIVE = EXAMPLES / "differential-drive-plan.toml"


def row_propagations(seconds: float, repeat: int) -> None:
    rates = {}
    for engine in ("native", "python"):
        best = 0.0
        for _ in range(repeat):
            result = plan_scenario(BART, planner="kpiece", time_limit=seconds, engine=engine)
            best = max(best, result.propagations / result.time)
        rates[engine] = best
    ratio = rates["native"] / rates["python"]
    print(
        f"BART, KPIECE, {seconds:g} s: native {rates['native']:,.0f} propagations/s "
        f"({1e6 / rates['native']:.1f} µs each, planner included), Python RK4 {rates['python']:,.0f}/s "
        f"({1e6 / rates['python']:.1f} µs): {ratio:.2f}× (target ≥ 3×) {'OK' if ratio >= 3 else 'MISSED'}"
    )


def row_seeds(path: Path, seeds: range) -> None:
    times, solved = [], 0
    for seed in seeds:
        done = subprocess.run(
            [
                sys.executable,
                "-m",
                "dcml.cli.main",
                "plan",
                "--scenario",
                str(path),
                "--seed",
                str(seed),
                "--format",
                "json",
            ],
            capture_output=True,
            text=True,
            check=False,
        )
        summary = json.loads(done.stdout)
        times.append(summary["time"])
        solved += summary["solved"]
    limit = f"limit {_limit(path):g} s"
    print(
        f"{path.name}: median plan time {statistics.median(times):.2f} s over seeds {seeds.start}–{seeds.stop - 1} "
        f"(min {min(times):.2f}, max {max(times):.2f}; {limit}), solved and checked: {solved}/{len(times)}"
    )


def row_checks(counts: tuple[int, ...], samples: int) -> None:
    import ctypes
    import dataclasses
    import math
    import random
    import time

    from dcml.jobs.plan import load
    from dcml.planning.propagator import StatePropagator
    from dcml.planning.request import Obstacle
    from dcml.scenario.plan_binding import bind_plan

    scenario, model = load(DRIVE)
    base = bind_plan(scenario, model)
    rng = random.Random(1)
    states = [[rng.uniform(low, high) for low, high in base.state_bounds] for _ in range(samples)]
    for name, layout in DISTRIBUTIONS.items():
        parts = []
        for count in counts:
            field = tuple(Obstacle("circle", (x, y, 0.002), "") for x, y in layout(count))
            problem = dataclasses.replace(base, table=dataclasses.replace(base.table, obstacles=field))
            stepper = StatePropagator(problem, "native")
            full = [stepper.full(z) for z in states]
            arrays = [(ctypes.c_double * len(y))(*y) for y in full]
            native = math.inf
            for _ in range(5):
                began = time.perf_counter()
                for y in arrays:
                    stepper._valid(stepper._rules, y, 0.0)  # the checker alone (private: no planner step around it)
                native = min(native, (time.perf_counter() - began) / len(arrays))
            began = time.perf_counter()
            for y in full[: samples // 10]:
                problem.valid(y)
            python = (time.perf_counter() - began) / (samples // 10)
            parts.append(f"{count:,}: native {native * 1e6:.2f} µs, Python {python * 1e6:.0f} µs")
        print(f"validity check per state ({name}, random states): " + "; ".join(parts))


def _band(count: int) -> list[tuple[float, float]]:
    """Small circles evenly over the upper part of the differential drive's room (the lower part free)."""
    columns = max(1, int(math.sqrt(count * 3)))
    rows = math.ceil(count / columns)
    return [(3 * (k % columns + 0.5) / columns, 1.2 + 0.8 * (k // columns + 0.5) / rows) for k in range(count)]


def _clustered(count: int) -> list[tuple[float, float]]:
    """All but one in a 0.3 m square in the room, one 10 km away (which stretched the uniform grid)."""
    rng = random.Random(2)
    return [(1.0 + rng.uniform(0, 0.3), 1.0 + rng.uniform(0, 0.3)) for _ in range(count - 1)] + [(1e4, 1e4)]


def _line(count: int) -> list[tuple[float, float]]:
    """A diagonal line across the room."""
    return [(3 * (k + 0.5) / count, 2 * (k + 0.5) / count) for k in range(count)]


DISTRIBUTIONS = {"uniform band": _band, "clustered with an outlier": _clustered, "diagonal line": _line}


def _limit(path: Path) -> float:
    import tomllib

    return tomllib.loads(path.read_text(encoding="utf-8"))["plan"]["time_limit"]


def rows_main(quick: bool, checks: bool) -> None:
    if checks:
        row_checks((10, 2_000, 100_000), 2_000 if quick else 20_000)
        return
    row_propagations(1.5 if quick else 4.0, 1 if quick else 2)
    for path in (BART, DRIVE):
        row_seeds(path, range(1, 4 if quick else 6))
    row_checks((10, 2_000, 100_000), 2_000 if quick else 20_000)


def seeds(text: str) -> list[int]:
    """`1-10`, `1,2,5` or `3`."""
    found: list[int] = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        found += range(int(low), int(high or low) + 1)
    if not found:
        raise argparse.ArgumentTypeError("give seeds as 1-10 or 1,2,5")
    return found


def names(text: str) -> list[str]:
    return [n.strip() for n in text.split(",") if n.strip()]


def main() -> None:
    import plan_runs
    import problems
    from dcml.planning.planners import PLANNERS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", action="store_true", help="the earlier rows instead of the kinodynamic benchmark")
    parser.add_argument("--quick", action="store_true", help="rows: shorter runs, 3 seeds")
    parser.add_argument("--checks", action="store_true", help="row 3 only")
    known = ", ".join(problems.problems())
    parser.add_argument("--problems", type=names, default=list(problems.problems()), help=f"a list of: {known}")
    parser.add_argument("--planners", type=names, default=list(PLANNERS), help=f"a list of: {', '.join(PLANNERS)}")
    parser.add_argument("--seeds", type=seeds, default=list(range(1, 11)), help="e.g. 1-10 (default) or 1,2,5")
    parser.add_argument("--time", type=float, default=30.0, help="time limit per run [s] (default 30)")
    parser.add_argument("--budget-factor", type=float, default=1.0, help="multiply the time limit (10: the reference)")
    parser.add_argument("--engine", default="auto", help="the plan's engine (default auto)")
    parser.add_argument("--jobs", type=int, default=1, help="runs at a time, each its own process (default 1)")
    parser.add_argument("--discs", action="store_true", help="today's equivalent: discs, walls, one goal ball")
    parser.add_argument("--out", type=Path, help="the JSON lines of every run (default build/bench-plan/runs-*.jsonl)")
    parser.add_argument("--reference", type=Path, nargs="*", help="JSON lines whose best costs the ratio is to")
    parser.add_argument("--baseline", type=Path, nargs="*", help="JSON lines whose median costs to compare with")
    parser.add_argument("--summarize", type=Path, nargs="+", help="print the summary of these JSON lines, no runs")
    parser.add_argument("--write-problems", type=Path, metavar="DIR", help="write the models and scenarios, no runs")
    arguments = parser.parse_args()
    if arguments.rows or arguments.quick or arguments.checks:
        rows_main(arguments.quick, arguments.checks)
        return
    mode = "discs" if arguments.discs else "full"
    if arguments.write_problems:
        for name, path in problems.write(arguments.write_problems, mode).items():
            print(f"{name}: {path}")
        return
    reference = plan_runs.best_costs(plan_runs.read(arguments.reference)) if arguments.reference else None
    baseline = plan_runs.median_costs(plan_runs.read(arguments.baseline)) if arguments.baseline else None
    if arguments.summarize:
        print(plan_runs.summary(plan_runs.read(arguments.summarize), reference, baseline), end="")
        return
    unknown = [n for n in arguments.problems if n not in problems.problems()]
    if unknown:
        parser.error(f"--problems: unknown {', '.join(unknown)} (known: {known})")
    unknown = [n for n in arguments.planners if n not in PLANNERS]
    if unknown:
        parser.error(f"--planners: unknown {', '.join(unknown)} (known: {', '.join(PLANNERS)})")
    if arguments.jobs < 1 or not arguments.time * arguments.budget_factor > 0:
        parser.error("give --jobs 1 or more, and a --time and --budget-factor above 0")
    limit = arguments.time * arguments.budget_factor
    out = arguments.out or ROOT / "build" / "bench-plan" / f"runs-{mode}-{time.strftime('%Y%m%d-%H%M%S')}.jsonl"
    out.parent.mkdir(parents=True, exist_ok=True)
    print(
        f"{len(arguments.problems)} problems × {len(arguments.planners)} planners × {len(arguments.seeds)} seeds,"
        f" {limit:g} s each, {arguments.jobs} at a time ({mode} mode, engine {arguments.engine}); runs: {out}",
        file=sys.stderr,
    )
    with out.open("w", encoding="utf-8") as stream:
        records = plan_runs.run(
            arguments.problems,
            arguments.planners,
            arguments.seeds,
            limit,
            arguments.engine,
            mode,
            arguments.jobs,
            stream,
        )
    print(plan_runs.summary(records, reference, baseline), end="")


if __name__ == "__main__":
    main()
