"""`dcml plan [FILE] [--model NAME] --scenario S.toml [--planner P] [--time T] [--seed N]
[--engine auto|native|python] [-o PATH.csv] [--plot OUT.png|OUT.svg] [--format text|json]`.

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
from pathlib import Path
from typing import Any

from .. import scenario as scenarios
from ..planning.errors import MISSING_OMPL, PlanError
from ..scenario.plan_table import MAX_SEED, MAX_TIME_LIMIT, PLANNERS
from .files import UsageError, cannot_write
from .simulate import MISSING_EXTRA, _model, _ModelErrors, _outputs, _seconds, make_folders, model_options
from .streams import require_stdout, say, write_out

PROG = "dcml plan"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", nargs="?", metavar="FILE", help="the .dcml file (default: the scenario's [model] file)")
    parser.add_argument("--model", "-m", help="the model to plan for (needed when FILE has several)")
    parser.add_argument("--scenario", "-s", metavar="S.toml", required=True, help="a scenario with a [plan] table")
    parser.add_argument("--planner", choices=PLANNERS, help="the OMPL control planner (default: the scenario's)")
    parser.add_argument("--time", type=float, metavar="T", help="time limit [s] (default: the scenario's)")
    parser.add_argument("--seed", type=int, metavar="N", help="seed of OMPL's random numbers (0 to 2147483647)")
    parser.add_argument("--engine", choices=("auto", "native", "python"), default="auto", help="the propagator")
    parser.add_argument("-o", "--output", metavar="PATH.csv", help="write the path (every configuration) as CSV")
    parser.add_argument("--plot", metavar="OUT.png|OUT.svg", help="draw the plan (PNG or SVG)")
    parser.add_argument("--format", choices=("text", "json"), default="text", help="summary format (default: text)")


def run(args: argparse.Namespace) -> int:
    try:
        require_stdout()
        _require_extras()
        scenario = _scenario(args)
        outputs = _outputs(args, scenario)
        if args.time is not None and not 0 < args.time <= MAX_TIME_LIMIT:
            raise UsageError(f"--time {args.time:g}: give the time limit in seconds, > 0 and at most a day (86400)")
        if args.seed is not None and not 0 <= args.seed <= MAX_SEED:
            raise UsageError(f"--seed {args.seed}: give a whole number from 0 to {MAX_SEED}")
        model, shown = _model(scenario)
    except UsageError as e:
        return _fail(str(e), 2)
    except scenarios.ScenarioError as e:
        return _fail(e.message, 1)
    except _ModelErrors as e:
        say(e.report)
        return 1
    from ..planning.progress import TerminalBar
    from ..planning.run import plan

    stop = _Interrupt()
    try:
        with stop, TerminalBar() as bar:
            result = plan(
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
        return _fail(e.message, 1)
    except PlanError as e:
        return _fail(e.message, 1)
    try:
        written = _write(result, outputs)
    except OSError as e:
        return _fail(cannot_write(e), 2)
    summary = {"file": shown, **result.summary(), "written": written}
    write_out(json.dumps(summary, indent=2) + "\n" if args.format == "json" else _text(summary))
    return 0 if result.solved else 1


def _fail(message: str, status: int) -> int:
    say(f"{PROG}: error: {message}")
    return status


def _require_extras() -> None:
    import importlib.util

    for name, message in (("numpy", MISSING_EXTRA), ("scipy", MISSING_EXTRA), ("ompl", MISSING_OMPL)):
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            raise UsageError(message)


def _scenario(args: argparse.Namespace) -> scenarios.Scenario:
    try:
        scenario = scenarios.read(args.scenario)
    except OSError as e:
        raise UsageError(f"cannot read {args.scenario}: {e.strerror or e}") from None
    changes: dict[str, Any] = {}
    origins = dict(scenario.origins)
    model_options(args, changes, origins)
    return scenarios.override(scenario, origins=origins, **changes) if changes else scenario


def _write(result: Any, outputs: dict[str, Path], strict: bool = False) -> dict[str, str]:
    """Everything rendered first, then each file replaced at once (`strict`: the editor's rules, see
    `dcml.outputs`)."""
    from ..planning import plot
    from ..simulation.plot import save

    data = {}
    if "csv" in outputs:
        data["csv"] = result.csv_text().encode("utf-8")
    if "plot" in outputs:
        data["plot"] = plot.render(result, plot.format_of(outputs["plot"]))
    make_folders({kind: outputs[kind] for kind in data})
    for kind, payload in data.items():
        save(outputs[kind], payload, strict)
    return {kind: str(outputs[kind]) for kind in data}


def _text(summary: dict) -> str:
    check = summary["check"]
    verdict = "solved" if summary["solved"] else "NOT solved"
    stopped = " (stopped)" if summary["stopped"] else ""
    length = summary["path_length"]
    lines = [
        f"{summary['model']} ({summary['file']}): {verdict}{stopped} — "
        f"{summary['status'].lower()} by {summary['planner']}",
        f"  time: {_seconds(summary['time'])}, {summary['propagations']} propagations ({summary['engine']}), "
        f"tree of {summary['tree_size']} states, seed {summary['seed']}",
        f"  path: {len(summary['controls'])} controls, {summary['duration']:.4g} s"
        + (f", {length:.4g} long in the plane" if length is not None else "")
        + f", ends {summary['goal_distance']:.3g} from the goal",
        f"  check (simulated again): {'passed' if check['passed'] else 'FAILED'} — largest deviation "
        f"{check['max_deviation']:.3g}"
        + (f" (of {', '.join(check['compared'])})" if check["compared"] else "")
        + f", reaches the goal: {_yes(check['reaches_goal'])}, clear of obstacles: "
        f"{_yes(check['clear_of_obstacles'])}, constraints: {_yes(check['constraints_satisfied'])}",
    ]
    if summary["note"]:
        lines.append(f"  note: {summary['note']}")
    if check["first_problem"]:
        lines.append(f"  first problem: {check['first_problem']}")
    lines += [f"  wrote {path}" for path in summary["written"].values()]
    return "\n".join(lines) + "\n"


def _yes(value: bool) -> str:
    return "yes" if value else "no"


class _Interrupt:
    """`should_stop` for the planner: True once Ctrl-C (SIGINT) came; the handler is ours only while
    planning (a second Ctrl-C then still stops the planner, not the process mid-write)."""

    def __init__(self) -> None:
        self.hit = False
        self.previous: Any = None

    def __call__(self) -> bool:
        return self.hit

    def _handle(self, signum: int, frame: Any) -> None:
        self.hit = True

    def __enter__(self) -> _Interrupt:
        try:
            self.previous = signal.signal(signal.SIGINT, self._handle)
        except ValueError:  # not the main thread: no handler, no stopping by Ctrl-C
            self.previous = None
        return self

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
