"""Closed-loop Monte Carlo throughput through `dcml.sweep` (target in bench/README.md): 10^4 runs of
BART tracking its 30 s S-curve (the S-curve's schedule, then straight on; a time-varying LQR on steps
of 0.1 s, 4 RK4 substeps each) with ±3 % wheel radius and 0.02 rad of heading per unit at the start,
open loop and closed loop, chunked into tasks of K runs each (a task is one `robustness` run of the
sweep: the law made, then a study of K runs on the batch engine), on a local cluster of 1 and then 2
worker processes.

    python bench/bench_robustness.py                    # 10^4 runs, 500 and 2500 runs a task
    python bench/bench_robustness.py --runs 2000 --per-task 250

Per row: Monte Carlo runs per second (open and closed loop runs over the time from the first task
submitted to the last row written: the cluster's start-up left out), the median task on its worker,
and the scheduling overhead per task, the workers' time not spent in tasks: (span × workers − Σ task
times) / tasks, as a share of the median task.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "server"))

import dcml.sweep  # noqa: E402

TARGET_OVERHEAD = 0.05  # of the median task
SCENARIO = (ROOT / "examples" / "bart-s-curve.toml").read_text(encoding="utf-8")
STUDY = """
[track]
dt = 0.1

[uncertainty]
runs = {per_task}

[uncertainty.params]
tt_wheel_radius = {{ uniform = [0.97, 1.03], relative = true }}

[uncertainty.initial]
phi_front = {{ normal = 0.02 }}
phi_rear = {{ normal = 0.02 }}
"""
SWEEP = """\
[sweep]
job = "robustness"
scenario = "bart-30s.toml"

[grid]
"uncertainty.seed" = {seeds}
"""


def folder(tasks: int, per_task: int) -> Path:
    where = Path(tempfile.mkdtemp(prefix="bench-robustness-"))
    (where / "bart.dcml").write_text((ROOT / "examples" / "bart.dcml").read_text(encoding="utf-8"), encoding="utf-8")
    scenario = SCENARIO.replace("t_end = 12", "t_end = 30") + STUDY.format(per_task=per_task)
    (where / "bart-30s.toml").write_text(scenario, encoding="utf-8")
    (where / "sweep.toml").write_text(SWEEP.format(seeds=list(range(tasks))), encoding="utf-8")
    return where


def measure(runs: int, per_task: int, workers: int) -> dict[str, float]:
    tasks = max(1, runs // per_task)
    where = folder(tasks, per_task)
    outcome = dcml.sweep.run(where / "sweep.toml", output=where / "rows.csv", workers=workers, progress=False)
    assert outcome.ran == tasks and outcome.errors == 0, outcome
    with (where / "rows.csv").open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    times = [float(r["task_time"]) for r in rows]
    loops = [float(r["open.seconds"]) + float(r["closed.seconds"]) for r in rows]
    median = statistics.median(times)
    overhead = (outcome.run_seconds * workers - sum(times)) / tasks
    return {
        "tasks": tasks,
        "runs_per_s": tasks * per_task / outcome.run_seconds,
        "median_task_s": median,
        "median_loops_s": statistics.median(loops),
        "overhead_ms": overhead * 1e3,
        "overhead_share": overhead / median,
        "span_s": outcome.run_seconds,
        "closed_success": statistics.mean(float(r["closed.success_share"]) for r in rows),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=10_000, help="Monte Carlo runs per row (default: 10^4)")
    parser.add_argument("--per-task", type=int, action="append", help="runs per task (default: 500 and 2500)")
    args = parser.parse_args()
    print(
        "| runs per task | workers | tasks | runs | runs/s | median task (of it: the two loops) | span "
        "| overhead per task | share of the median task |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for per_task in args.per_task or [500, 2500]:
        for workers in (1, 2):
            m = measure(args.runs, per_task, workers)
            print(
                f"| {per_task} | {workers} | {m['tasks']} | {m['tasks'] * per_task} | {m['runs_per_s']:.0f} "
                f"| {m['median_task_s']:.2f} s ({m['median_loops_s']:.2f} s) | {m['span_s']:.1f} s "
                f"| {m['overhead_ms']:.0f} ms | {m['overhead_share']:.1%} (target ≤ {TARGET_OVERHEAD:.0%}) |",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
