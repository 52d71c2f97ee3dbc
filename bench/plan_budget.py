"""The planners alone at a budget of propagations (a loaded machine's wall clock buys any number of
them; bench/README.md, "Syclop"): each run is the C++ engine's planner (`cpp_engine.solve`, no
shortcut or optimizer) stopped after `--propagations` propagations (at most 50 ms of work more:
its poll period), then the independent check; solved = an exact solution that passed it. Every run
is one JSON line with the propagations and the processor seconds of the planner (this process's,
the planner's thread included) up to its end.

    python bench/plan_budget.py --problems unicycle2-bug_trap --planners rrt,syclop-rrt --seeds 1-5
    python bench/plan_budget.py --summarize build/bench-plan/budget-*.jsonl

The C++ engine takes a seed per plan, so one process runs every seed of a problem and planner.
"""

from __future__ import annotations

import argparse
import json
import re
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT.parent / "server"))
sys.path.insert(0, str(ROOT))

import problems as table  # noqa: E402

COUNT = re.compile(r"(\d+) propagations")


def run(path: Path, planner: str, seed: int, budget: int) -> dict:
    from dcml.jobs.plan import load
    from dcml.planning import cpp_engine, solve
    from dcml.planning.independent_check import check
    from dcml.planning.propagator import StatePropagator
    from dcml.scenario import plan_binding

    s, model = load(path)
    problem = plan_binding.bind_plan(s, model)
    stepper = StatePropagator(problem, "native", margin=solve.MARGIN)
    heard = [0]

    def progress(_fraction: float, message: str) -> None:
        found = COUNT.search(message)
        if found:
            heard[0] = int(found.group(1))

    syclop = planner.startswith("syclop")
    cpu = time.process_time()
    wall = time.perf_counter()
    solution = cpp_engine.solve(problem, stepper, planner, 1e5, lambda: heard[0] >= budget, progress, True, seed)
    cpu = time.process_time() - cpu
    wall = time.perf_counter() - wall
    verdict = check(problem, solution.controls, solution.states, stepper.substeps, full=stepper.full)
    duration = sum(d for _, d in solution.controls)
    return {
        "problem": path.stem,
        "planner": planner,
        "seed": seed,
        "budget": budget,
        "solved": bool(solution.exact and verdict.passed),
        "exact": solution.exact,
        "verified": verdict.passed,
        "propagations": stepper.count,
        "cpu": cpu,
        "wall": wall,
        "duration": duration if solution.exact else None,
        "goal_distance": solution.goal_distance,
        "tree_size": solution.tree_size,
        **({"grid": cpp_engine.SYCLOP_GRID, "free_samples": cpp_engine.SYCLOP_FREE_SAMPLES} if syclop else {}),
    }


def seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(t) for t in text.split(",")]


def _median(key: str, runs: list[dict]) -> str:
    return f"{statistics.median(r[key] for r in runs):.3g}" if runs else "—"


def summarize(paths: list[Path]) -> None:
    """A table per problem and planner, then every problem's runs pooled per planner."""
    rows: dict[tuple[str, str], list[dict]] = {}
    for path in paths:
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.strip():
                r = json.loads(line)
                label = r["planner"] + (f" ({r['grid']}², {r['free_samples']:,})" if r.get("grid") else "")
                rows.setdefault((r["problem"], label), []).append(r)
    print(
        "| problem | planner | solved | median propagations to a solution | median CPU [s] (solved) | "
        "median duration [s] | median goal distance (unsolved) |"
    )
    print("|---|---|---|---|---|---|---|")
    pooled: dict[str, list[dict]] = {}
    for (name, planner), runs in sorted(rows.items()):
        ok = [r for r in runs if r["solved"]]
        missed = [r for r in runs if not r["solved"]]
        print(
            f"| {name} | {planner} | {len(ok)}/{len(runs)} | {_median('propagations', ok)} | {_median('cpu', ok)} | "
            f"{_median('duration', ok)} | {_median('goal_distance', missed)} |"
        )
        pooled.setdefault(planner, []).extend(runs)
    for planner, runs in sorted(pooled.items()):
        ok = [r for r in runs if r["solved"]]
        print(
            f"| **all** | {planner} | **{len(ok)}/{len(runs)}** | {_median('propagations', ok)} | "
            f"{_median('cpu', ok)} | | |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problems", default="unicycle2-bug_trap,trailer-bug_trap,unicycle-bug_trap")
    parser.add_argument("--planners", default="rrt,syclop-rrt,syclop-est")
    parser.add_argument("--seeds", type=seeds, default=list(range(1, 6)))
    parser.add_argument("--propagations", type=int, default=100_000, help="the budget per run (default 100,000)")
    parser.add_argument("--out", type=Path, help="JSON lines (default build/bench-plan/budget-TIME.jsonl)")
    parser.add_argument("--summarize", type=Path, nargs="+")
    args = parser.parse_args()
    if args.summarize:
        summarize(args.summarize)
        return
    folder = ROOT.parent / "build" / "bench-plan"
    paths = table.write(folder / "problems", "full")
    out = args.out or folder / f"budget-{time.strftime('%Y%m%d-%H%M%S')}.jsonl"
    out.parent.mkdir(parents=True, exist_ok=True)
    with out.open("a", encoding="utf-8") as sink:
        for name in args.problems.split(","):
            for planner in args.planners.split(","):
                for seed in args.seeds:
                    record = run(paths[name], planner, seed, args.propagations)
                    sink.write(json.dumps(record) + "\n")
                    sink.flush()
                    print(json.dumps(record), flush=True)
    summarize([out])


if __name__ == "__main__":
    main()
