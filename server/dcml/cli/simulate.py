"""`dcml simulate [FILE] [--model NAME] (--scenario S.toml | -p NAME=VAL… --x0 NAME=VAL…
-u NAME=VALUE_OR_EXPR… --t END) [--method M] [--engine auto|scipy|native] [--rtol R] [--atol A]
[--dt OUT_STEP] [--on-limit stop|warn|ignore] [--no-dense] [-o OUT.csv] [--plot OUT.png|OUT.svg] [--format text|json]`.

The scenario (or the options alone) is read and checked against the model before anything runs;
options override the scenario's values. The run's CSV and plot are computed in memory and only then
written, each atomically, so a failure leaves no half-written file. Prints a summary: engine, steps,
final configuration, distance travelled in the plane, the time of the integration alone.

A start outside a configuration's limits is refused; a configuration or an action that leaves its
limits during the run stops it there (its trajectory up to the crossing is still written), or with
`--on-limit warn` is reported on standard error while the run goes on.

Exit status: 0 simulated, 1 an error in the model or the scenario, a numerical failure, or a run
stopped at a limit; 2 usage or I/O error, or the `sim` extra missing. Never a traceback.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import threading
import time

from .. import scenario as scenarios
from ..extras import missing_extra
from ..jobs import InputError, ModelErrors, needs, options, scenario_model
from ..jobs import simulate as job
from ..jobs.output_paths import check_outputs
from ..language import Model
from . import assignments
from .input_files import UsageError, cannot_write, read
from .report import FileReport, write
from .streams import require_stdout, say, write_out

PROG = "dcml simulate"
#: What a core-only install says instead of a ModuleNotFoundError.
MISSING_EXTRA = missing_extra("simulation", "sim")
#: A run longer than this shows its progress on a terminal.
PROGRESS_AFTER = 0.5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", nargs="?", metavar="FILE", help="the .dcml file (default: the scenario's [model] file)")
    parser.add_argument("--model", "-m", help="the model to simulate (needed when FILE has several)")
    parser.add_argument("--scenario", "-s", metavar="S.toml", help="a scenario file (docs/scenarios.md)")
    values = {"nargs": "+", "action": "extend", "default": []}
    parser.add_argument("-p", "--param", dest="params", metavar="NAME=VAL", help="parameter values", **values)
    parser.add_argument("--x0", dest="initial", metavar="NAME=VAL", help="the initial configuration", **values)
    parser.add_argument(
        "-u",
        "--action",
        dest="actions",
        metavar="NAME=VALUE_OR_EXPR",
        help="actions: numbers or DCML expressions of t",
        **values,
    )
    parser.add_argument("--t", "--t-end", dest="t_end", type=float, metavar="END", help="the end time [s]")
    parser.add_argument("--method", choices=scenarios.METHODS, help="integration method (default: auto)")
    parser.add_argument("--engine", choices=scenarios.ENGINES, help="engine (default: auto)")
    parser.add_argument("--rtol", type=float, help="relative tolerance (default 1e-8)")
    parser.add_argument("--atol", type=float, help="absolute tolerance (default 1e-10)")
    parser.add_argument("--dt", type=float, metavar="OUT_STEP", help="output step [s] (default: the solver's steps)")
    parser.add_argument(
        "--on-limit",
        choices=scenarios.POLICIES,
        help="when a configuration or an action leaves its limits: stop the run there (default), warn, or ignore",
    )
    parser.add_argument(
        "--dense",
        action=argparse.BooleanOptionalAction,
        help="outputs from the solver's interpolant (default); --no-dense: a step lands exactly on each output time",
    )
    parser.add_argument("-o", "--output", metavar="OUT.csv", help="write the trajectory as CSV")
    parser.add_argument("--plot", metavar="OUT.png|OUT.svg", help="draw the trajectory (PNG or SVG)")
    parser.add_argument("--format", choices=("text", "json"), default="text", help="summary format (default: text)")


def run(args: argparse.Namespace) -> int:
    try:
        require_stdout()
        if needs.first_missing(job.NEEDS_TO_DRAW if args.plot is not None else job.NEEDS) is not None:
            raise UsageError(MISSING_EXTRA)
    except UsageError as e:
        return fail(str(e), 2)
    try:
        scenario = _scenario(args)
        outputs = check_outputs(args.output, args.plot, [args.scenario, scenario.model_path])
        chosen, shown = load_model(scenario)
        setup = scenarios.bind_simulation(scenario, chosen, plotting=args.plot is not None)
    except (UsageError, InputError) as e:
        return fail(str(e), 2)
    except scenarios.ScenarioError as e:
        return fail(e.message, 1)
    except ModelErrors as e:
        say(model_report(e))
        return 1

    from ..simulation import SimulationError

    try:
        with Progress(f"simulating {chosen.name} to t = {setup.t_end:g} s"):
            done = job.run(chosen, setup)  # a run stopped at a limit is still written and summarized
    except SimulationError as e:
        return fail(e.message, 1)
    try:
        written = job.write(done.trajectory, chosen, setup, outputs)
    except OSError as e:
        return fail(cannot_write(e), 2)
    summary = job.summary(done.trajectory, chosen, shown, setup, written, done.stopped)
    write_out(json.dumps(summary, indent=2) + "\n" if args.format == "json" else job.text(summary))
    if done.stopped is not None:
        return fail(f"stopped: {done.stopped}", 1)
    return 0


def _scenario(args: argparse.Namespace) -> scenarios.Scenario:
    """The scenario file (or an empty one), with the command line's options applied over it."""
    scenario = options.read(args.scenario)
    options.check_file(args.path)
    given = options.Options(
        path=args.path,
        model=args.model,
        params=_numbers(args.params, "-p"),
        initial=_numbers(args.initial, "--x0"),
        actions=assignments.pairs(args.actions, "-u"),
        **{attribute: getattr(args, attribute) for attribute, _, _ in options.SETTINGS},
    )
    return options.apply(scenario, given)


def _numbers(words: list[str], option: str) -> list[tuple[str, float, str]]:
    return [(name, assignments.number(text, option, name), text) for name, text in assignments.pairs(words, option)]


def load_model(scenario: scenarios.Scenario) -> tuple[Model, str]:
    """The model to run and its file as shown (also for dcml plan), read as every command reads."""
    return scenario_model.load(scenario, lambda path: read(path).data)


def model_report(error: ModelErrors) -> str:
    """The model's errors as `dcml check` prints them."""
    text = io.StringIO()
    write([FileReport(error.shown, error.errors)], "text", text)
    return text.getvalue().rstrip("\n")


class Progress:
    """On a terminal, a line on standard error saying that a long run is still going (the engines
    run in one call and report no fraction done): elapsed seconds, shown once the run has taken
    longer than PROGRESS_AFTER. Nothing on a non-terminal."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.stop = threading.Event()
        self.thread: threading.Thread | None = None
        self.shown = False

    def __enter__(self) -> Progress:
        err = sys.stderr
        if err is not None and err.isatty():
            self.thread = threading.Thread(target=self._show, daemon=True)
            self.thread.start()
        return self

    def _show(self) -> None:
        started = time.monotonic()
        if self.stop.wait(PROGRESS_AFTER):
            return
        spinner = "|/-\\"
        tick = 0
        while not self.stop.wait(0.1):
            tick += 1
            self._line(f"\r{spinner[tick % 4]} {self.label}: {time.monotonic() - started:.1f} s")

    def _line(self, text: str) -> None:
        try:
            sys.stderr.write(text)
            sys.stderr.flush()
            self.shown = True
        except (OSError, ValueError, AttributeError):
            self.stop.set()

    def __exit__(self, *exc: object) -> None:
        self.stop.set()
        if self.thread is not None:
            self.thread.join()
            if self.shown:
                self._line("\r\033[K")


def fail(message: str, status: int) -> int:
    say(f"{PROG}: error: {message}")
    return status
