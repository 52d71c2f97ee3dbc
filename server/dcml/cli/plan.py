"""`dcml plan [FILE] [--model NAME] --scenario S.toml [--planner P] [--time T] [--seed N]
[--engine auto|cpp|native|python] [-o PATH.csv] [--plot OUT.png|OUT.svg] [--format text|json]`.

Reads the scenario (its `[plan]` table: docs/scenarios.md) and checks it against the model before
OMPL runs; plans; checks the plan by simulating its controls again; prints a summary (planner,
solved, time, propagations, tree size, path length, the check) and writes the path's CSV and the
plot, each atomically. On a terminal, a progress bar; Ctrl-C stops the planner, and the best path
found so far is still checked and written.

Exit status: 0 solved (an exact solution that passed the check), 1 not solved (approximate, or
failing its check) or a mistake in the model or the scenario; 2 usage or I/O error, or the `plan`
extra missing. Never a traceback.
"""

from __future__ import annotations

import argparse
import json
import signal
from typing import Any

from .. import scenario as scenarios
from ..jobs import InputError, ModelErrors, needs
from ..jobs import plan as job
from ..jobs.output_paths import check_outputs
from ..planning.plan_errors import MISSING_OMPL, PlanError
from ..planning.planners import MAX_SEED, MAX_TIME_LIMIT, PLANNERS
from ..planning.request import PLAN_ENGINES
from .input_files import UsageError, cannot_write
from .simulate import MISSING_EXTRA, load_model, model_report
from .streams import require_stdout, say, write_out

PROG = "dcml plan"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", nargs="?", metavar="FILE", help="the .dcml file (default: the scenario's [model] file)")
    parser.add_argument("--model", "-m", help="the model to plan for (needed when FILE has several)")
    parser.add_argument("--scenario", "-s", metavar="S.toml", required=True, help="a scenario with a [plan] table")
    parser.add_argument("--planner", choices=PLANNERS, help="the OMPL control planner (default: the scenario's)")
    parser.add_argument("--time", type=float, metavar="T", help="time limit [s] (default: the scenario's)")
    parser.add_argument("--seed", type=int, metavar="N", help="seed of OMPL's random numbers (0 to 2147483647)")
    parser.add_argument(
        "--engine",
        choices=PLAN_ENGINES,
        help="cpp: the system's OMPL in C++; native/python: the Python wheel with that propagator; "
        "auto: cpp where it works, else native, else python (default: the scenario's, else auto)",
    )
    parser.add_argument("-o", "--output", metavar="PATH.csv", help="write the path (every configuration) as CSV")
    parser.add_argument("--plot", metavar="OUT.png|OUT.svg", help="draw the plan (PNG or SVG)")
    parser.add_argument("--format", choices=("text", "json"), default="text", help="summary format (default: text)")


def run(args: argparse.Namespace) -> int:
    try:
        require_stdout()
        missing = needs.first_missing(job.NEEDS)
        if missing is not None and missing != "ompl":
            raise UsageError(MISSING_EXTRA)
        try:
            scenario = job.read_scenario(args.scenario, args.path, args.model)
        except (scenarios.ScenarioError, InputError):
            if missing == "ompl" and job.needs_wheel(args.engine):
                raise UsageError(MISSING_OMPL) from None  # said before the scenario's mistakes
            raise
        if missing == "ompl" and job.needs_wheel(args.engine, scenario):  # "cpp" plans without the wheel
            raise UsageError(MISSING_OMPL)
        outputs = check_outputs(args.output, args.plot, [args.scenario, scenario.model_path])
        check_time_and_seed(args)
        model, shown = load_model(scenario)
    except (UsageError, InputError) as e:
        return fail(str(e), 2)
    except scenarios.ScenarioError as e:
        return fail(e.message, 1)
    except ModelErrors as e:
        say(model_report(e))
        return 1
    from ..planning.progress import TerminalBar

    stop = Interrupt()
    try:
        with stop, TerminalBar() as bar:
            result = job.plan(
                scenario,
                model,
                planner=args.planner,
                time_limit=args.time,
                seed=args.seed,
                should_stop=stop,
                progress=bar,
                engine=args.engine,
            )
    except scenarios.ScenarioError as e:
        return fail(e.message, 1)
    except PlanError as e:
        return fail(e.message, 1)
    try:
        written = job.write(result, outputs)
    except OSError as e:
        return fail(cannot_write(e), 2)
    summary = {"file": shown, **result.summary(), "written": written}
    write_out(json.dumps(summary, indent=2) + "\n" if args.format == "json" else job.text(summary))
    return 0 if result.solved else 1


def fail(message: str, status: int) -> int:
    say(f"{PROG}: error: {message}")
    return status


def check_time_and_seed(args: argparse.Namespace) -> None:
    """`--time` and `--seed` within the planner's bounds (UsageError otherwise); `dcml track` plans too."""
    if args.time is not None and not 0 < args.time <= MAX_TIME_LIMIT:
        raise UsageError(f"--time {args.time:g}: give the time limit in seconds, > 0 and at most a day (86400)")
    if args.seed is not None and not 0 <= args.seed <= MAX_SEED:
        raise UsageError(f"--seed {args.seed}: give a whole number from 0 to {MAX_SEED}")


class Interrupt:
    """`should_stop` for the planner: True once Ctrl-C (SIGINT) came; the handler is ours only while
    planning (a second Ctrl-C then still stops the planner, not the process mid-write)."""

    def __init__(self) -> None:
        self.hit = False
        self.previous: Any = None

    def __call__(self) -> bool:
        return self.hit

    def _handle(self, signum: int, frame: Any) -> None:
        self.hit = True

    def __enter__(self) -> Interrupt:
        try:
            self.previous = signal.signal(signal.SIGINT, self._handle)
        except ValueError:  # not the main thread: no handler, no stopping by Ctrl-C
            self.previous = None
        return self

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
