"""`dcml sweep SWEEP.toml [-o TABLE.csv|TABLE.parquet] [--workers N | --scheduler tcp://HOST:PORT]
[--format text|json]`.

Runs every run of a sweep file (a grid and/or a random sample over a scenario's values, each run a
`simulate`, `plan` or `robustness` job) as one Dask task, on a local cluster of worker processes or on
an existing cluster, and appends each run's row to the table as it arrives; a plan sweep also writes OMPL's
benchmark log per problem. Run it again after a kill or Ctrl-C: the runs already in the table are
skipped. A progress bar on a terminal.

Exit status: 0 every run done without error, 1 some runs failed (their rows say why) or a mistake in
the sweep or its scenarios; 2 usage or I/O error, or the `sweep` extra missing; 130 interrupted (the
rows so far are kept). Never a traceback.
"""

from __future__ import annotations

import argparse
import json
import logging

from .streams import require_stdout, say, write_out

PROG = "dcml sweep"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", metavar="SWEEP.toml", help="the sweep file (docs/commands.md, dcml sweep)")
    parser.add_argument(
        "-o", "--output", metavar="TABLE", help="the results table, .csv or .parquet (default: the file's)"
    )
    where = parser.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, metavar="N", help="worker processes of the local cluster (default: the processors)"
    )
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT", help="run on this existing Dask cluster")
    parser.add_argument(
        "--chunk",
        type=int,
        default=1,
        metavar="K",
        help="runs per Dask task (default 1; more for runs of milliseconds)",
    )
    parser.add_argument("--format", choices=("text", "json"), default="text", help="summary format (default: text)")


def run(args: argparse.Namespace) -> int:
    from ..sweep import SweepError
    from ..sweep import run as run_sweep

    logging.getLogger("distributed").setLevel(logging.ERROR)  # a restarted worker is the sweep's business
    require_stdout()  # closed: an error of status 2 before any run (run_guarded words it)
    try:
        outcome = run_sweep(
            args.path, output=args.output, workers=args.workers, scheduler=args.scheduler, chunk=args.chunk
        )
    except SweepError as e:
        say(f"{PROG}: error: {e.message}")
        return 2 if "extra" in e.message and "install" in e.message else 1
    if args.format == "json":
        write_out(json.dumps(outcome.summary(), indent=2) + "\n")
    else:
        write_out(text(outcome))
    return 1 if outcome.errors else 0


def text(outcome) -> str:
    where = (
        f"on {outcome.scheduler}"
        if outcome.scheduler not in ("local", "none")
        else f"on {outcome.workers} local workers"
    )
    lines = [
        f"{outcome.sweep}: {outcome.runs} runs, {outcome.done_before} in the table already, {outcome.ran} run now"
        + (f" {where}" if outcome.ran else "")
        + f" ({outcome.seconds:.3g} s)",
    ]
    if outcome.solved is not None:
        lines.append(f"  solved: {outcome.solved} of {outcome.runs}")
    if outcome.errors:
        lines.append(f"  {outcome.errors} runs failed: their rows' `error` says why")
    lines.append(f"  wrote {outcome.table}")
    lines += [f"  wrote {path} (OMPL benchmark log)" for path in outcome.logs]
    return "\n".join(lines) + "\n"
