"""`dcml track [FILE] [--model NAME] --scenario S.toml [--engine auto|native|numpy] [--time T] [--seed N]
[-o PATH.csv] [--plot OUT.png|OUT.svg] [--runs N] [--fan OUT.png|OUT.svg] [--format text|json]`.

Reads the scenario (its `[track]` table: docs/scenarios.md) and checks it against the model; makes
the reference (the `[plan]` planned, or the `[actions]` simulated), the time-varying LQR along it and
the closed loop from the offset start; prints a summary (the reference, the engine, the tracking
error at the reference's end, the saturation) and writes the loop's CSV (with the reference and the
errors) and the plot, each atomically. With an `[uncertainty]` table (or `--runs N`) the Monte Carlo
of the open loop and the closed loop follows (`dcml.jobs.robustness`): the success shares and the
tracking error's figures, and the fan plot (`--fan`, else `OUT-fan.png` beside the `--plot`).

Exit status: 0 tracked; 1 a mistake in the model or the scenario, or a reference that cannot be
made; 2 usage or I/O error, or an extra missing. Never a traceback.
"""

from __future__ import annotations

import argparse
import json

from .. import scenario as scenarios
from ..control.track_request import LOOP_ENGINES
from ..jobs import InputError, ModelErrors, needs
from ..jobs import plan as plan_job
from ..jobs import track as job
from ..jobs.output_paths import check_outputs
from ..planning.plan_errors import MISSING_OMPL, PlanError
from ..scenario.uncertainty_table import MAX_RUNS
from .input_files import UsageError, cannot_write
from .plan import Interrupt, check_time_and_seed
from .simulate import MISSING_EXTRA, load_model, model_report
from .streams import require_stdout, say, write_out

PROG = "dcml track"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", nargs="?", metavar="FILE", help="the .dcml file (default: the scenario's [model] file)")
    parser.add_argument("--model", "-m", help="the model to track with (needed when FILE has several)")
    parser.add_argument("--scenario", "-s", metavar="S.toml", required=True, help="a scenario (its [track] table)")
    parser.add_argument(
        "--engine", choices=LOOP_ENGINES, help="the closed loop in C (native), NumPy, or auto (default: the scenario's)"
    )
    parser.add_argument("--time", type=float, metavar="T", help="a plan's time limit [s] (default: the scenario's)")
    parser.add_argument("--seed", type=int, metavar="N", help="a plan's seed (0 to 2147483647)")
    parser.add_argument("-o", "--output", metavar="PATH.csv", help="write the closed loop, reference and errors as CSV")
    parser.add_argument("--plot", metavar="OUT.png|OUT.svg", help="draw the closed loop against the reference")
    parser.add_argument(
        "--runs", type=int, metavar="N", help="Monte Carlo runs of the [uncertainty] table, open vs closed loop"
    )
    parser.add_argument(
        "--fan", metavar="OUT.png|OUT.svg", help="the Monte Carlo's fan plot (default: OUT-fan.png beside --plot)"
    )
    parser.add_argument("--format", choices=("text", "json"), default="text", help="summary format (default: text)")


def run(args: argparse.Namespace) -> int:
    try:
        require_stdout()
        scenario = plan_job.read_scenario(args.scenario, args.path, args.model)
        planning = job.source(scenario) == "plan"
        missing = needs.first_missing(job.PLAN_NEEDS if planning else job.NEEDS)
        if missing is not None:
            raise UsageError(MISSING_OMPL if missing == "ompl" else MISSING_EXTRA)
        robust = job.wants_study(scenario, args.runs)
        if args.fan is not None and not robust:
            raise UsageError(
                f"--fan {args.fan}: there is no Monte Carlo to draw; add an [uncertainty] table or give --runs N"
            )
        if args.runs is not None and not 1 <= args.runs <= MAX_RUNS:
            raise UsageError(f"--runs {args.runs}: give a whole number of runs from 1 to {MAX_RUNS:,}")
        fan = job.fan_path(args.plot, args.fan) if robust else None
        outputs = check_outputs(args.output, args.plot, [args.scenario, scenario.model_path], fan)
        check_time_and_seed(args)
        model, shown = load_model(scenario)
    except (UsageError, InputError) as e:
        return fail(str(e), 2)
    except scenarios.ScenarioError as e:
        return fail(e.message, 1)
    except ModelErrors as e:
        say(model_report(e))
        return 1
    stop = Interrupt()
    try:
        if planning:
            from ..planning.progress import TerminalBar

            with stop, TerminalBar() as bar:
                result = job.track(
                    scenario, model, engine=args.engine, time_limit=args.time, seed=args.seed, should_stop=stop,
                    progress=bar,
                )  # fmt: skip
        else:
            result = job.track(scenario, model, engine=args.engine)
        study = job.study(scenario, model, result, runs=args.runs, engine=args.engine) if robust else None
    except scenarios.ScenarioError as e:
        return fail(e.message, 1)
    except PlanError as e:
        return fail(e.message, 1)
    except InputError as e:  # a study too large to start
        return fail(str(e), 2)
    try:
        written = job.write(result, outputs, robustness=study)
    except OSError as e:
        return fail(cannot_write(e), 2)
    summary = {"file": shown, **result.summary(), "written": written}
    if study is not None:
        summary["robustness"] = study.summary()
    write_out(json.dumps(summary, indent=2) + "\n" if args.format == "json" else job.text(summary))
    return 0


def fail(message: str, status: int) -> int:
    say(f"{PROG}: error: {message}")
    return status
