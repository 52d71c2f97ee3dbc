"""Sweep throughput on Dask (target in bench/README.md): BART simulated for 30 s (the S-curve's
schedule, then straight on), each run one task, on a local cluster of 1 and then 2 worker processes.

    python bench/bench_sweep.py                        # both engines, 1 and 2 workers
    python bench/bench_sweep.py --runs 400 --engine scipy
    python bench/bench_sweep.py --engine native --chunk 1 --chunk 32   # runs per Dask task

Per row: runs per second (runs over the time from the first task submitted to the last row written:
the cluster's start-up left out), the median run (on its worker: the scenario read with the run's values,
bound and simulated), and the scheduling overhead per run, the workers' time not spent in runs:
(span × workers − Σ run times) / runs, as a share of the median run.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "server"))

import dcml.sweep  # noqa: E402
from dcml.sweep.table import Table  # noqa: E402

TARGET_OVERHEAD = 0.05  # of the median task
SCENARIO = (ROOT / "examples" / "bart-s-curve.toml").read_text(encoding="utf-8")
SWEEP = """\
[sweep]
job = "simulate"
scenario = "bart-30s.toml"

[sample]
count = {runs}
seed = 1
"params.tt_wheel_radius" = {{ uniform = [0.097, 0.103] }}
"initial.phi_rear" = {{ normal = [0.0, 0.02] }}
"""


def folder(runs: int, engine: str) -> Path:
    where = Path(tempfile.mkdtemp(prefix="bench-sweep-"))
    (where / "bart.dcml").write_text((ROOT / "examples" / "bart.dcml").read_text(encoding="utf-8"), encoding="utf-8")
    scenario = SCENARIO.replace("t_end = 12", "t_end = 30").replace("dt = 0.02", f'dt = 0.02\nengine = "{engine}"')
    (where / "bart-30s.toml").write_text(scenario, encoding="utf-8")
    (where / "sweep.toml").write_text(SWEEP.format(runs=runs), encoding="utf-8")
    return where


def measure(runs: int, engine: str, workers: int, chunk: int) -> dict[str, float]:
    where = folder(runs, engine)
    outcome = dcml.sweep.run(
        where / "sweep.toml", output=where / "rows.csv", workers=workers, progress=False, chunk=chunk
    )
    assert outcome.ran == runs and outcome.errors == 0, outcome
    table = Table(where / "rows.csv", [])
    table.columns = (where / "rows.csv").read_text(encoding="utf-8").splitlines()[0].split(",")
    table.open()
    table.appender.close()
    times = [row["task_time"] for row in table.rows]
    median = statistics.median(times)
    overhead = (outcome.run_seconds * workers - sum(times)) / runs  # per run
    return {
        "tasks_per_s": runs / outcome.run_seconds,
        "median_task_ms": median * 1e3,
        "overhead_ms": overhead * 1e3,
        "overhead_share": overhead / median,
        "span_s": outcome.run_seconds,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, help="runs per row (default: 2000 native, 400 scipy)")
    parser.add_argument("--engine", choices=("native", "scipy"), action="append", help="default: both")
    parser.add_argument("--chunk", type=int, action="append", help="runs per task (default: 1, and 32 for native)")
    args = parser.parse_args()
    print("| engine | runs per task | workers | runs | runs/s | median run | overhead per run | share of the median |")
    print("|---|---|---|---|---|---|---|---|")
    for engine in args.engine or ["native", "scipy"]:
        runs = args.runs or (2000 if engine == "native" else 400)
        for chunk in args.chunk or ([1, 32] if engine == "native" else [1]):
            for workers in (1, 2):
                m = measure(runs, engine, workers, chunk)
                print(
                    f"| {engine} | {chunk} | {workers} | {runs} | {m['tasks_per_s']:.0f} "
                    f"| {m['median_task_ms']:.2f} ms "
                    f"| {m['overhead_ms']:.2f} ms | {m['overhead_share']:.1%} (target ≤ {TARGET_OVERHEAD:.0%}) |",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
