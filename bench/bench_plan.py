"""Benchmarks of the planning layer (targets and figures in bench/README.md), each a ratio or a
median measured in this run (the machine is shared and noisy: absolute times are for the record).

    python bench/bench_plan.py            # every row
    python bench/bench_plan.py --quick    # shorter runs, 3 seeds
    python bench/bench_plan.py --checks   # row 3 only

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs, 3 seeds")
    parser.add_argument("--checks", action="store_true", help="row 3 only")
    arguments = parser.parse_args()
    quick = arguments.quick
    if arguments.checks:
        row_checks((10, 2_000, 100_000), 2_000 if quick else 20_000)
        return
    row_propagations(1.5 if quick else 4.0, 1 if quick else 2)
    for path in (BART, DRIVE):
        row_seeds(path, range(1, 4 if quick else 6))
    row_checks((10, 2_000, 100_000), 2_000 if quick else 20_000)


if __name__ == "__main__":
    main()
