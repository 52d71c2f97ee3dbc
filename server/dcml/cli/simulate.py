"""`dcml simulate [FILE] [--model NAME] (--scenario S.toml | -p NAME=VAL… --x0 NAME=VAL…
-u NAME=VALUE_OR_EXPR… --t END) [--method M] [--engine auto|scipy|native] [--rtol R] [--atol A]
[--dt OUT_STEP] [--on-limit stop|warn|ignore] [-o OUT.csv] [--plot OUT.png|OUT.svg] [--format text|json]`.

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
import itertools
import json
import math
import os
import sys
import threading
import time
from pathlib import Path
from typing import Any, ClassVar

from .. import outputs as output_files
from .. import scenario as scenarios
from ..extras import missing_extra
from ..language import Analyzer
from ..simulation.plot import FORMATS
from . import assignments
from .files import UsageError, cannot_write, read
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
    parser.add_argument("-o", "--output", metavar="OUT.csv", help="write the trajectory as CSV")
    parser.add_argument("--plot", metavar="OUT.png|OUT.svg", help="draw the trajectory (PNG or SVG)")
    parser.add_argument("--format", choices=("text", "json"), default="text", help="summary format (default: text)")


def run(args: argparse.Namespace) -> int:
    try:
        require_stdout()
        _require_extra(plotting=args.plot is not None)
    except UsageError as e:
        return _fail(str(e), 2)
    try:
        scenario = _scenario(args)
        outputs = _outputs(args, scenario)
        model, shown = _model(scenario)
        setup = scenarios.bind_simulation(scenario, model, plotting=args.plot is not None)
    except UsageError as e:
        return _fail(str(e), 2)
    except scenarios.ScenarioError as e:
        return _fail(e.message, 1)
    except _ModelErrors as e:
        say(e.report)
        return 1

    from ..simulation import LimitError, SimulationError

    stopped = None
    try:
        with _Progress(f"simulating {model.name} to t = {setup.t_end:g} s"):
            trajectory = simulate_setup(model, setup)
    except LimitError as e:  # the run up to the crossing is still written and summarized
        trajectory, stopped = e.trajectory, e.message
    except SimulationError as e:
        return _fail(e.message, 1)
    try:
        written = _write(trajectory, model, setup, outputs)
    except OSError as e:
        return _fail(cannot_write(e), 2)
    summary = _summary(trajectory, model, shown, setup, written, stopped)
    write_out(json.dumps(summary, indent=2) + "\n" if args.format == "json" else _text(summary))
    if stopped is not None:
        return _fail(f"stopped: {stopped}", 1)
    return 0


def simulate_setup(model: Any, setup: scenarios.Setup) -> Any:
    """`simulate` with a bound scenario's values (this command's run and the editors' share it);
    with on_limit "warn" the crossings are in the trajectory's `crossings`, not Python warnings."""
    import warnings

    from ..simulation import LimitWarning, simulate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LimitWarning)
        return simulate(
            model,
            setup.x0,
            setup.actions,
            setup.t_end,
            params=setup.params,
            method=setup.method,
            rtol=setup.rtol,
            atol=setup.atol,
            outputs=setup.dt,
            engine=setup.engine,
            on_limit=setup.on_limit,
        )


# -- the scenario and its overrides -------------------------------------------------------------
def _require_extra(plotting: bool) -> None:
    import importlib.util

    needed = ["numpy", "scipy", "sympy"] + (["matplotlib"] if plotting else [])
    for name in needed:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            raise UsageError(MISSING_EXTRA)


def _scenario(args: argparse.Namespace) -> scenarios.Scenario:
    """The scenario file (or an empty one), with the command line's options applied over it."""
    if args.scenario is not None:
        try:
            scenario = scenarios.read(args.scenario)
        except OSError as e:
            raise UsageError(f"cannot read {args.scenario}: {e.strerror or e}") from None
    else:
        scenario = scenarios.Scenario(source="command line", folder=Path.cwd(), origins=_OptionNames())
    origins = dict(scenario.origins)
    changes: dict[str, Any] = {}
    model_options(args, changes, origins)
    for option, table, dest in (("-p", "params", "params"), ("--x0", "initial", "initial")):
        pairs = assignments.pairs(getattr(args, dest), option)
        if pairs:
            values = dict(getattr(scenario, table))
            for name, text in pairs:
                values[name] = assignments.number(text, option, name)
                origins[f"{table}.{name}"] = f"{option} {name}={text}"
            changes[table] = values
    pairs = assignments.pairs(args.actions, "-u")
    if pairs:
        actions = dict(scenario.actions)
        for name, text in pairs:
            try:
                actions[name] = float(text)
            except ValueError:
                actions[name] = text  # an expression, parsed when the scenario is bound to the model
            origins[f"actions.{name}"] = f"-u {name}={text}"
        # an action given on the command line holds throughout: no schedule entry overrides it
        given = {name for name, _ in pairs}
        changes["actions"] = actions
        changes["schedule"] = [
            scenarios.Segment(s.until, {n: v for n, v in s.values.items() if n not in given}) for s in scenario.schedule
        ]
    for dest, key, option in (
        ("t_end", "t_end", "--t"),
        ("dt", "dt", "--dt"),
        ("method", "method", "--method"),
        ("engine", "engine", "--engine"),
        ("rtol", "rtol", "--rtol"),
        ("atol", "atol", "--atol"),
        ("on_limit", "on_limit", "--on-limit"),
    ):
        value = getattr(args, dest)
        if value is not None:
            changes[key] = value
            origins[f"simulation.{key}"] = f"{option} {value:g}" if isinstance(value, float) else f"{option} {value}"
    if isinstance(scenario.origins, _OptionNames):
        origins = _OptionNames(origins)
    changes["origins"] = origins
    return scenarios.override(scenario, **changes)


def model_options(args: argparse.Namespace, changes: dict[str, Any], origins: dict[str, str]) -> None:
    """FILE and --model over the scenario's [model] table, each remembered as where its value came
    from (also for dcml plan)."""
    if args.path is not None:
        if not os.path.isfile(args.path):
            raise UsageError(
                f"{args.path}: no such file" if not os.path.exists(args.path) else f"{args.path}: not a file"
            )
        changes["model_file"] = os.path.abspath(args.path)
        origins["model.file"] = "FILE"
    if args.model is not None:
        changes["model_name"] = args.model
        origins["model.name"] = "--model"


class _OptionNames(dict):
    """For a run without a scenario file: every key is named by the option that gives it."""

    OPTIONS: ClassVar[dict[str, str]] = {
        "params": "-p",
        "initial": "--x0",
        "actions": "-u",
        "model.file": "FILE",
        "model.name": "--model",
        "simulation.t_end": "--t",
        "simulation.dt": "--dt",
        "simulation.rtol": "--rtol",
        "simulation.atol": "--atol",
    }

    def __contains__(self, key: object) -> bool:
        return True

    def __missing__(self, key: str) -> str:
        table, _, name = key.partition(".")
        if key in self.OPTIONS:
            return self.OPTIONS[key]
        if table in self.OPTIONS:
            return f"{self.OPTIONS[table]} {name.split('.')[-1]}"
        return key


def _outputs(args: argparse.Namespace, scenario: scenarios.Scenario) -> dict[str, Path]:
    """The files to write, checked before the run: a known plot format, an existing folder, and
    never the model or the scenario itself."""
    outputs = {}
    if args.output is not None:
        outputs["csv"] = Path(args.output)
    if args.plot is not None:
        if Path(args.plot).suffix.lower() not in FORMATS:
            raise UsageError(f"--plot {args.plot}: a plot is written as .png or .svg")
        outputs["plot"] = Path(args.plot)
    inputs = {os.path.realpath(p) for p in (args.scenario, scenario.model_path) if p is not None}
    seen: set[str] = set()
    for kind, path in outputs.items():
        real = os.path.realpath(path)
        if real in inputs:
            raise UsageError(f"{path}: refusing to overwrite an input of this run with the {kind} output")
        if real in seen:
            raise UsageError(f"{path}: the CSV and the plot would be the same file")
        seen.add(real)
        _check_folder(path, Path(real).parent)
        if path.is_dir():
            raise UsageError(f"cannot write {path}: it is a folder")
        try:
            output_files.check(path)  # no link, no file with other hard links: refused before the run
        except OSError as e:
            raise UsageError(f"cannot write {path}: {e.strerror or e}") from None
    return outputs


def _check_folder(path: Path, folder: Path) -> None:
    """A missing folder is made when the output is written (as `dcml generate` does), so only the
    nearest one that exists is checked here: it must be a folder, not a file."""
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise UsageError(f"cannot write {path}: {existing} is not a folder")


def make_folders(outputs: dict[str, Path]) -> None:
    """Make the missing folders of the outputs (after the run: a failed run leaves none behind)."""
    for path in outputs.values():
        os.makedirs(path.parent, exist_ok=True)


class _ModelErrors(Exception):
    def __init__(self, report: str) -> None:
        self.report = report


def _model(scenario: scenarios.Scenario) -> tuple[Any, str]:
    """The model to simulate, and its file as shown to the user."""
    if scenario.model_file is None and scenario.source == "command line":
        raise UsageError("give the model FILE, or a --scenario that names one")
    path = scenarios.locate_model(scenario)
    shown = str(path) if scenario.origins.get("model.file") != "FILE" else os.path.relpath(path)
    try:
        source = read(str(path))
    except UsageError as e:
        raise UsageError(str(e)) from None
    document = Analyzer().analyze_bytes(source.data)
    errors = [d for d in document.diagnostics if d.is_error]
    if errors:
        text = io.StringIO()
        write([FileReport(shown, tuple(errors))], "text", text)
        raise _ModelErrors(text.getvalue().rstrip("\n"))
    return scenarios.choose_model(scenario, list(document.models), shown), shown


# -- the run ----------------------------------------------------------------------------------
class _Progress:
    """On a terminal, a line on standard error saying that a long run is still going (the engines
    run in one call and report no fraction done): elapsed seconds, shown once the run has taken
    longer than PROGRESS_AFTER. Nothing on a non-terminal."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.stop = threading.Event()
        self.thread: threading.Thread | None = None
        self.shown = False

    def __enter__(self) -> _Progress:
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


def _write(
    trajectory: Any, model: Any, setup: scenarios.Setup, outputs: dict[str, Path], strict: bool = False
) -> dict[str, str]:
    """Everything rendered first, then each file replaced at once (`strict`: the editor's rules, see
    `dcml.outputs`)."""
    from ..simulation import plot

    data = {}
    if "csv" in outputs:
        text = io.StringIO()
        trajectory.to_csv(text)
        data["csv"] = text.getvalue().encode("utf-8")
    if "plot" in outputs:
        options = setup.plot
        data["plot"] = plot.render(
            trajectory,
            plot.format_of(outputs["plot"]),
            x=options.x,
            y=options.y,
            heading=options.heading or False,
            angles=[c.name for c in model.periodic_configs],
            arrows=options.arrows,
            title=options.title or f"{model.name}: simulated to t = {setup.t_end:g} s",
            size=options.size,
            dpi=options.dpi,
        )
    make_folders({kind: outputs[kind] for kind in data})
    for kind, payload in data.items():
        plot.save(outputs[kind], payload, strict)
    return {kind: str(outputs[kind]) for kind in data}


def _distance(trajectory: Any, setup: scenarios.Setup) -> float | None:
    """The length of the path in the plane, along the output points."""
    x, y = setup.plot.x, setup.plot.y
    if x is None or y is None:
        return None
    points = [
        (a, b) for a, b in zip(trajectory[x].tolist(), trajectory[y].tolist(), strict=True) if math.isfinite(a + b)
    ]
    return math.fsum(math.dist(p, q) for p, q in itertools.pairwise(points))


def _summary(
    trajectory: Any, model: Any, shown: str, setup: scenarios.Setup, written: dict[str, str], stopped: str | None = None
) -> dict:
    """`stopped`: why the run stopped at a limit (`LimitError`), else None."""
    x, y = setup.plot.x, setup.plot.y
    return {
        "model": model.name,
        "file": shown,
        "engine": trajectory.engine,
        "engine_note": trajectory.engine_note,
        "method": trajectory.method,
        "rtol": setup.rtol,
        "atol": setup.atol,
        "t_end": setup.t_end,
        "outputs": len(trajectory.t),
        "steps": trajectory.steps,
        "nfev": trajectory.nfev,
        "final": trajectory.final,
        "distance": _distance(trajectory, setup),
        "distance_in": [x, y] if x is not None and y is not None else None,
        "wall_time": trajectory.wall_time,
        "written": written,
        "stopped": stopped,
        "stopped_at": float(trajectory.t[-1]) if stopped is not None and len(trajectory) else None,
        "limits_left": [c.message for c in trajectory.crossings] if stopped is None else [],
    }


def _text(summary: dict) -> str:
    note = f" ({summary['engine_note']})" if summary["engine_note"] else ""
    lines = [
        f"{summary['model']} ({summary['file']}): "
        + (
            f"stopped at t = {summary['stopped_at']:.6g} s (of {summary['t_end']:g} s): a limit was left"
            if summary["stopped_at"] is not None
            else f"simulated to t = {summary['t_end']:g} s"
        ),
        f"  engine: {summary['engine']}, {summary['method']}, rtol {summary['rtol']:g}, atol {summary['atol']:g}{note}",
        f"  steps: {summary['steps']} ({summary['nfev']} evaluations of f, {summary['outputs']} outputs)",
        "  final configuration: " + ", ".join(f"{k} = {v:.6g}" for k, v in summary["final"].items()),
    ]
    if summary["stopped"] is not None:
        lines.append(f"  stopped: {summary['stopped']}")
    lines += [f"  warning: {message}" for message in summary["limits_left"]]
    if summary["distance"] is not None:
        x, y = summary["distance_in"]
        lines.append(f"  distance travelled: {summary['distance']:.6g} (in the plane of {x}, {y})")
    time_taken = _seconds(summary["wall_time"])
    lines.append(f"  integration time: {time_taken} (the run alone, without loading or building the model)")
    lines += [f"  wrote {path}" for path in summary["written"].values()]
    return "\n".join(lines) + "\n"


def _seconds(value: float) -> str:
    return f"{value * 1e3:.3g} ms" if value < 1 else f"{value:.3g} s"


def _fail(message: str, status: int) -> int:
    say(f"{PROG}: error: {message}")
    return status
