"""Scenario files: a simulation (and, later, a planning problem) described in TOML.

Reading happens in two steps, both before anything runs or is written:

- `read(path)` parses the TOML (with `tomllib`) and checks its shape: known tables and keys, the
  type of every value, numbers in their ranges (t_end > 0, tolerances). It needs no model.
- `bind(scenario, model)` checks the names against the model (parameters, configurations,
  actions, with a suggestion for a misspelt one), fills the parameters from the model's defaults,
  requires every other value, computes the algebraic configurations and refuses a given one that
  disagrees, and parses the action expressions. The result, a `Setup`, is what `simulate` takes.

Every mistake is a `ScenarioError` whose message names the file, the dotted key
(`actions.schedule[2].until`) and the fix. The schema (`docs/scenarios.md`) is shared by the
commands that read scenarios: a command that needs a table of its own (`dcml plan`'s `[plan]`)
adds its reader to `EXTENSIONS`, and the other commands then accept and ignore that table.

Only the standard library and the language core are imported here; NumPy (to compute algebraic
configurations) and the simulation layer's expression parser are imported by `bind` when needed.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import os
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..language import values
from ..language.model import Model
from ..language.suggest import closest
from .limits import POLICIES
from .problem import MAX_T_END
from .problem import METHODS as SIMULATE_METHODS

#: The engines `simulate` offers.
ENGINES = ("auto", "scipy", "native")
#: The integration methods: "auto" (the engine's choice), then `simulate`'s own list (SciPy's
#: `solve_ivp` methods and the fixed-step RK4).
METHODS = ("auto", *SIMULATE_METHODS)
#: Below 100 machine epsilons a relative tolerance cannot be met (SciPy raises it to this).
MIN_RTOL = 100 * 2.220446049250313e-16
DEFAULTS = {"method": "auto", "engine": "auto", "rtol": 1e-8, "atol": 1e-10}
PLOT_DEFAULTS = {"arrows": 12, "size": (10.0, 7.0), "dpi": 100}

#: table → its keys; `None`: the keys are names of the model (parameters, configurations, actions).
TABLES: dict[str, tuple[str, ...] | None] = {
    "model": ("file", "name"),
    "params": None,
    "initial": None,
    "actions": None,
    "simulation": ("t_end", "dt", "method", "engine", "rtol", "atol", "on_limit"),
    "plot": ("x", "y", "heading", "arrows", "title", "size", "dpi"),
}
#: Tables read by other commands: name → "module:function" of their reader, called as
#: `reader(table, context)` with a `Context` to report errors through; the result is kept in
#: `Scenario.tables`.
EXTENSIONS: dict[str, str] = {"plan": "dcml.planning.table:read"}


class ScenarioError(Exception):
    """A mistake in a scenario (or in the options that override it): exit status 1."""

    def __init__(self, where: str, key: str | None, problem: str, fix: str = "") -> None:
        self.where, self.key, self.problem, self.fix = where, key, problem, fix
        place = f"{where}: {key}" if key else where
        self.message = f"{place}: {problem}" + (f"; {fix}" if fix else "")
        super().__init__(self.message)


@dataclass(frozen=True)
class Segment:
    """One entry of a piecewise-constant schedule: these values until `until` (None: to the end)."""

    until: float | None
    values: dict[str, float | str]


@dataclass
class PlotOptions:
    x: str | None = None  # None: the model's `x`, if it has one
    y: str | None = None
    heading: str | bool | None = None  # None: `theta` when present; False: no heading arrows
    arrows: int = PLOT_DEFAULTS["arrows"]
    title: str | None = None
    size: tuple[float, float] = PLOT_DEFAULTS["size"]  # inches
    dpi: int = PLOT_DEFAULTS["dpi"]


@dataclass
class Scenario:
    """A scenario as written: plain data, checked for shape but not against a model."""

    source: str  # the file as shown in messages
    folder: Path  # where the paths it names are relative to
    model_file: str | None = None
    model_name: str | None = None
    params: dict[str, float] = field(default_factory=dict)
    initial: dict[str, float] = field(default_factory=dict)
    actions: dict[str, float | str] = field(default_factory=dict)  # hold throughout (a schedule may override)
    schedule: list[Segment] = field(default_factory=list)
    t_end: float | None = None
    dt: float | None = None
    method: str = DEFAULTS["method"]
    engine: str = DEFAULTS["engine"]
    rtol: float = DEFAULTS["rtol"]
    atol: float = DEFAULTS["atol"]
    on_limit: str = "stop"  # what a value leaving its limits does (dcml.simulation.limits)
    plot: PlotOptions = field(default_factory=PlotOptions)
    tables: dict[str, Any] = field(default_factory=dict)  # the tables of other commands, as their readers made them
    #: dotted key → what to show instead of `source: key`, for a value given on the command line
    origins: dict[str, str] = field(default_factory=dict)

    def fail(self, key: str, problem: str, fix: str = "") -> ScenarioError:
        """The error for the value at `key`, named where it came from (the file, or an option)."""
        if key in self.origins:
            return ScenarioError(self.origins[key], None, problem, fix)
        return ScenarioError(self.source, key, problem, fix)

    @property
    def model_path(self) -> Path | None:
        return None if self.model_file is None else self.folder / self.model_file


@dataclass(frozen=True)
class Setup:
    """A scenario checked against its model: every value `simulate` needs, by name."""

    params: dict[str, float]  # every parameter
    x0: dict[str, float]  # every differential configuration
    algebraic: dict[str, float]  # the algebraic configurations at the start, computed
    actions: Any  # a dcml.simulation.actions.Actions
    t_end: float
    dt: float | None
    method: str
    engine: str
    rtol: float
    atol: float
    plot: PlotOptions  # x, y and heading resolved to names of configurations (or None)
    on_limit: str = "stop"


# -- reading --------------------------------------------------------------------------------------
def read(path: str | os.PathLike[str], shown: str | None = None) -> Scenario:
    """Read and check a scenario file. OSError when it cannot be read; ScenarioError otherwise."""
    path = Path(path)
    shown = str(path) if shown is None else shown
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError(shown, None, f"not UTF-8 text (byte {e.start})", "save the file as UTF-8") from None
    return loads(text, shown, path.parent)


def loads(text: str, source: str = "<scenario>", folder: Path | None = None) -> Scenario:
    """A scenario from TOML text; `folder` is where the paths it names are relative to."""
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(source, None, f"not valid TOML: {e}", "fix the syntax at that place") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables by recursion
        raise ScenarioError(
            source, None, "nested too deeply to read (arrays or inline tables inside each other)", _FLAT
        ) from None
    scenario = Scenario(source=source, folder=folder if folder is not None else Path.cwd())
    context = Context(scenario)
    known = (*TABLES, *EXTENSIONS)
    for key, value in document.items():
        if key not in known:
            home = _home_of(key)
            if home is not None:
                raise context.fail(key, f"`{key}` belongs in the [{home}] table", f"write it under a [{home}] header")
            raise context.fail(key, "unknown table", _known_words("tables", known, key))
        if not isinstance(value, dict):
            raise context.fail(key, f"must be a table, not {_type(value)}", f"write it as a [{key}] header")
    _read_model(context, document.get("model", {}))
    for name in ("params", "initial"):
        getattr(scenario, name).update(_read_numbers(context, name, document.get(name, {})))
    _read_actions(context, document.get("actions", {}))
    _read_simulation(context, document.get("simulation", {}))
    _read_plot(context, document.get("plot", {}))
    for name, where in EXTENSIONS.items():
        if name in document:
            module, function = where.split(":")
            scenario.tables[name] = getattr(importlib.import_module(module), function)(document[name], context)
    return scenario


_FLAT = "a scenario's values are numbers, strings and short arrays: write them flat"


class Context:
    """Checks of one scenario's values, each failing with the value's dotted key (also for the
    readers of other commands' tables)."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario

    def fail(self, key: str, problem: str, fix: str = "") -> ScenarioError:
        return self.scenario.fail(key, problem, fix)

    def keys(self, table: Mapping[str, Any], key: str, allowed: tuple[str, ...]) -> None:
        for name in table:
            if name not in allowed:
                raise self.fail(f"{key}.{name}", f"unknown key in [{key}]", _known_words("keys", allowed, name))

    def number(self, value: Any, key: str, example: str) -> float:
        """A finite number (an integer is taken as a float)."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(key, f"must be a number, not {_type(value)}", f"write e.g. {example}")
        if not math.isfinite(value):
            raise self.fail(key, f"must be a finite number, not {value}", f"write e.g. {example}")
        return float(value)

    def positive(self, value: Any, key: str, example: str) -> float:
        number = self.number(value, key, example)
        if number <= 0:
            raise self.fail(key, f"must be greater than 0, not {_show(number)}", f"write e.g. {example}")
        return number

    def string(self, value: Any, key: str, example: str) -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"must be a string, not {_type(value)}", f"write e.g. {example}")
        return value

    def integer(self, value: Any, key: str, low: int, high: int, example: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be an integer, not {_type(value)}", f"write e.g. {example}")
        if not low <= value <= high:
            raise self.fail(key, f"must be between {low} and {high}, not {value}", f"write e.g. {example}")
        return value

    def choice(self, value: Any, key: str, choices: tuple[str, ...]) -> str:
        text = self.string(value, key, f'{key.rsplit(".", 1)[-1]} = "{choices[0]}"')
        if text not in choices:
            raise self.fail(key, f"unknown value `{text}`", _known_words("values", choices, text))
        return text


def _read_model(context: Context, table: dict[str, Any]) -> None:
    context.keys(table, "model", TABLES["model"])  # type: ignore[arg-type]
    scenario = context.scenario
    if "file" in table:
        scenario.model_file = context.string(table["file"], "model.file", 'file = "robot.dcml"')
        if not scenario.model_file:
            raise context.fail(
                "model.file", "is empty", 'name the model file, relative to the scenario: file = "robot.dcml"'
            )
    if "name" in table:
        scenario.model_name = context.string(table["name"], "model.name", 'name = "Bart"')


def _read_numbers(context: Context, table_name: str, table: dict[str, Any]) -> dict[str, float]:
    """A table of name = number (parameters, initial configuration)."""
    example = {"params": "L = 0.5", "initial": "x = 0"}[table_name]
    values = {}
    for name, value in table.items():
        key = f"{table_name}.{name}"
        if isinstance(value, dict):
            raise context.fail(key, "must be a number, not a table", f"write e.g. {example}")
        values[name] = context.number(value, key, example)
    return values


def _action_value(context: Context, value: Any, key: str) -> float | str:
    """A number, or an expression of t and the configurations (a string, parsed in `bind`)."""
    if isinstance(value, str):
        if not value.strip():
            raise context.fail(key, "is an empty expression", 'write a number or an expression, e.g. "0.5 * sin(t)"')
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise context.fail(
            key, f"must be a number or an expression string, not {_type(value)}", 'write e.g. 0.5 or "0.5 * sin(t)"'
        )
    return context.number(value, key, "0.5")


def _read_actions(context: Context, table: dict[str, Any]) -> None:
    scenario = context.scenario
    for name, value in table.items():
        if name == "schedule":
            continue
        scenario.actions[name] = _action_value(context, value, f"actions.{name}")
    if "schedule" not in table:
        return
    entries = table["schedule"]
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise context.fail(
            "actions.schedule",
            f"must be an array of tables, not {_type(entries)}",
            "write each piece as an [[actions.schedule]] header followed by `until = …` and the actions' values",
        )
    if not entries:
        raise context.fail("actions.schedule", "is empty", "give at least one [[actions.schedule]] entry")
    previous = 0.0
    for i, entry in enumerate(entries):
        key = f"actions.schedule[{i}]"
        which = f"(the {_ordinal(i + 1)} [[actions.schedule]])"
        last = i == len(entries) - 1
        until = None
        if "until" in entry:
            until = context.number(entry["until"], f"{key}.until", "until = 2.5")
            if until <= previous:
                raise context.fail(
                    f"{key}.until",
                    f"{_show(until)} {which} does not come after {_show(previous)}",
                    "the times must increase from one entry to the next (each entry holds until its `until`, in s)",
                )
            previous = until
        elif not last:
            raise context.fail(
                f"{key}.until",
                f"missing {which}",
                "give the time this entry holds until (only the last entry may leave it out: it then holds to t_end)",
            )
        values = {n: _action_value(context, v, f"{key}.{n}") for n, v in entry.items() if n != "until"}
        scenario.schedule.append(Segment(until, values))


def _read_simulation(context: Context, table: dict[str, Any]) -> None:
    context.keys(table, "simulation", TABLES["simulation"])  # type: ignore[arg-type]
    scenario = context.scenario
    if "t_end" in table:
        scenario.t_end = context.number(table["t_end"], "simulation.t_end", "t_end = 10")
    if "dt" in table:
        scenario.dt = context.number(table["dt"], "simulation.dt", "dt = 0.01")
    if "method" in table:
        scenario.method = context.choice(table["method"], "simulation.method", METHODS)
    if "engine" in table:
        scenario.engine = context.choice(table["engine"], "simulation.engine", ENGINES)
    if "rtol" in table:
        scenario.rtol = context.number(table["rtol"], "simulation.rtol", "rtol = 1e-8")
    if "atol" in table:
        scenario.atol = context.number(table["atol"], "simulation.atol", "atol = 1e-10")
    if "on_limit" in table:
        scenario.on_limit = context.choice(table["on_limit"], "simulation.on_limit", POLICIES)
    check_ranges(scenario)


def check_ranges(scenario: Scenario) -> None:
    """t_end, the output step and the tolerances in their ranges (again after options override them)."""
    if scenario.t_end is not None and not 0 < scenario.t_end < math.inf:
        raise scenario.fail(
            "simulation.t_end",
            f"must be greater than 0, not {_show(scenario.t_end)}",
            "give the end time in s: t_end = 10",
        )
    if scenario.t_end is not None and scenario.t_end > MAX_T_END:
        raise scenario.fail(
            "simulation.t_end",
            f"{_show(scenario.t_end)} s is later than {MAX_T_END:g} s (31 years)",
            "give the end time in s: t_end = 10",
        )
    if scenario.dt is not None:
        if not 0 < scenario.dt < math.inf:
            raise scenario.fail(
                "simulation.dt",
                f"must be greater than 0, not {_show(scenario.dt)}",
                "give the output step in s: dt = 0.01",
            )
        if scenario.t_end is not None and scenario.dt > scenario.t_end:
            raise scenario.fail(
                "simulation.dt",
                f"the output step {_show(scenario.dt)} is longer than t_end = {_show(scenario.t_end)}",
                "give a step no longer than the run (or leave dt out: the solver's own steps)",
            )
    if scenario.method == "RK4" and scenario.dt is None:
        raise scenario.fail(
            "simulation.dt",
            "missing: the RK4 method takes fixed steps, of the output step",
            "give it: dt = 0.01 (or --dt 0.01)",
        )
    if not MIN_RTOL <= scenario.rtol < 1:
        raise scenario.fail(
            "simulation.rtol",
            f"{_show(scenario.rtol)} is out of range: a relative tolerance lies in [{MIN_RTOL:.3g}, 1)",
            "write e.g. rtol = 1e-8",
        )
    if not 0 < scenario.atol < math.inf:
        raise scenario.fail(
            "simulation.atol",
            f"{_show(scenario.atol)} is out of range: an absolute tolerance is greater than 0",
            "write e.g. atol = 1e-10",
        )


def _read_plot(context: Context, table: dict[str, Any]) -> None:
    context.keys(table, "plot", TABLES["plot"])  # type: ignore[arg-type]
    plot = context.scenario.plot
    for axis in ("x", "y"):
        if axis in table:
            setattr(plot, axis, context.string(table[axis], f"plot.{axis}", f'{axis} = "x_front"'))
    if "heading" in table:
        heading = table["heading"]
        if heading is False:
            plot.heading = False
        else:
            plot.heading = context.string(heading, "plot.heading", 'heading = "theta" (or false: no heading arrows)')
    if "arrows" in table:
        plot.arrows = context.integer(table["arrows"], "plot.arrows", 0, 1000, "arrows = 12")
    if "title" in table:
        plot.title = context.string(table["title"], "plot.title", 'title = "BART, S-curve"')
    if "size" in table:
        size = table["size"]
        if not isinstance(size, list) or len(size) != 2:
            raise context.fail(
                "plot.size", f"must be [width, height] in inches, not {_type(size)}", "write size = [10, 7]"
            )
        width = context.positive(size[0], "plot.size[0]", "size = [10, 7]")
        height = context.positive(size[1], "plot.size[1]", "size = [10, 7]")
        if width > 100 or height > 100:
            raise context.fail("plot.size", "is larger than 100 inches", "write e.g. size = [10, 7]")
        plot.size = (width, height)
    if "dpi" in table:
        plot.dpi = context.integer(table["dpi"], "plot.dpi", 10, 1000, "dpi = 100")


# -- overriding by options ----------------------------------------------------------------------
def override(scenario: Scenario, **changes: Any) -> Scenario:
    """A copy with `changes` applied (the command line's options win over the file); t_end, dt and
    the tolerances are checked again."""
    updated = dataclasses.replace(scenario, **changes)
    check_ranges(updated)
    return updated


# -- finding the model ------------------------------------------------------------------------------
def locate_model(scenario: Scenario) -> Path:
    """The model file the scenario names (relative to the scenario), which must exist."""
    path = scenario.model_path
    if path is None:
        raise scenario.fail(
            "model.file", "missing", 'name the model file, relative to the scenario: [model] file = "robot.dcml"'
        )
    if not path.is_file():
        problem = f"no such file {path}" if not path.exists() else f"{path} is not a file"
        siblings = sorted(p.name for p in path.parent.glob("*.dcml")) if path.parent.is_dir() else []
        suggestion = closest(path.name, siblings)
        fix = (
            f"did you mean `{suggestion}`?" if suggestion else "give the path of a .dcml file, relative to the scenario"
        )
        raise scenario.fail("model.file", problem, fix)
    return path


def choose_model(scenario: Scenario, models: list[Any], shown: str) -> Any:
    """The model `scenario.model_name` names among `models` (of the file `shown`), or the only one."""
    names = [m.name for m in models]
    if scenario.model_name is None:
        if len(models) == 1:
            return models[0]
        raise scenario.fail(
            "model.name",
            f"missing: {shown} has several models ({', '.join(names)})",
            f'choose one: name = "{names[0]}"',
        )
    if scenario.model_name in names:
        return models[names.index(scenario.model_name)]
    suggestion = closest(scenario.model_name, names)
    listed = f"its models: {', '.join(names)}"
    return _raise(
        scenario.fail(
            "model.name",
            f"no model `{scenario.model_name}` in {shown}",
            f"did you mean `{suggestion}`? {listed}" if suggestion else listed,
        )
    )


def _raise(error: Exception) -> Any:
    raise error


# -- binding to a model ---------------------------------------------------------------------------
def bind(scenario: Scenario, model: Model, *, plotting: bool = False) -> Setup:
    """Check the scenario against `model` (a checked `dcml.Model`) and give every value by name.

    `plotting`: a plot will be drawn, so its default configurations must exist."""
    if scenario.t_end is None:
        raise scenario.fail(
            "simulation.t_end", "missing", "give the end time in s: [simulation] t_end = 10 (or --t 10)"
        )
    params = _bind_params(scenario, model)
    x0, given_algebraic = _bind_initial(scenario, model)
    plan = _bind_actions(scenario, model, scenario.t_end)
    plot = _bind_plot(scenario, model, plotting)
    actions = _parse_actions(scenario, model, plan)
    algebraic = _algebraic(scenario, model, params, x0, given_algebraic, actions)
    if scenario.on_limit != "ignore":
        _check_start_limits(scenario, model, {**x0, **algebraic})
    return Setup(
        params=params,
        x0=x0,
        algebraic=algebraic,
        actions=actions,
        t_end=scenario.t_end,
        dt=scenario.dt,
        method=scenario.method,
        engine=scenario.engine,
        rtol=scenario.rtol,
        atol=scenario.atol,
        plot=plot,
        on_limit=scenario.on_limit,
    )


def _check_start_limits(scenario: Scenario, model: Model, start: dict[str, float]) -> None:
    """Every configuration with limits (not periodic: its range is a wrap) starts inside them."""
    try:
        values.check_start(model, start, computed=[n for n in start if n not in scenario.initial])
    except values.ValuesError as e:
        raise scenario.fail(
            f"initial.{e.name}" if e.name in scenario.initial else "initial", e.problem, e.fix
        ) from None


def bind_start(scenario: Scenario, model: Model) -> tuple[dict[str, float], dict[str, float], dict[str, float]]:
    """The parameters, the differential start and the algebraic start (computed; a given one must
    agree): what a command without actions or an end time (`dcml plan`) binds."""
    params = _bind_params(scenario, model)
    x0, given_algebraic = _bind_initial(scenario, model)
    return params, x0, _algebraic(scenario, model, params, x0, given_algebraic)


_TABLE_OF = {"parameter": "params", "configuration": "initial", "action": "actions"}


def _worded(scenario: Scenario, key: str, error: values.ValuesError) -> ScenarioError:
    """The core binder's error at the scenario's `key`, its fix in the scenario's words."""
    fix = error.fix
    if error.reason == "unknown" and error.actually is not None:
        fix = f"move it to [{_TABLE_OF[error.actually]}]"
    elif error.reason == "missing" and error.kind == "parameter":
        fix = f"give its value: [params] {error.name} = … (or -p {error.name}=…)"
    elif error.reason == "missing":
        fix = f"give it: [initial] {error.name} = 0 (or --x0 {error.name}=0)"
    return scenario.fail(key, error.problem, fix)


def _unknown(scenario: Scenario, model: Model, key: str, name: str, kind: str, names: list[str]) -> ScenarioError:
    return _worded(scenario, key, values.unknown(model, name, kind, names))


def _bind_params(scenario: Scenario, model: Model) -> dict[str, float]:
    try:
        return values.parameters(model, scenario.params)
    except values.ValuesError as e:
        raise _worded(scenario, f"params.{e.name}", e) from None


def _bind_initial(scenario: Scenario, model: Model) -> tuple[dict[str, float], dict[str, float]]:
    try:
        return values.start(model, scenario.initial)
    except values.ValuesError as e:
        raise _worded(scenario, f"initial.{e.name}", e) from None


def _bind_actions(scenario: Scenario, model: Model, t_end: float) -> Any:
    """The actions as `simulate` takes them: {name: value} or [(until, {name: value}), …]."""
    names = [a.name for a in model.actions]
    for name in scenario.actions:
        if name not in names:
            raise _unknown(scenario, model, f"actions.{name}", name, "action", names)
    for i, segment in enumerate(scenario.schedule):
        for name in segment.values:
            if name not in names:
                raise _unknown(scenario, model, f"actions.schedule[{i}].{name}", name, "action", names)

    def checked(key: str, name: str, value: float | str) -> float | str:
        try:
            return values.check_action(model, name, value)
        except values.ValuesError as e:
            raise _worded(scenario, key, e) from None

    if not scenario.schedule:
        for name in names:
            if name not in scenario.actions:
                raise scenario.fail(
                    f"actions.{name}",
                    "missing: every action needs a value",
                    f'give it: [actions] {name} = 0 or "sin(t)" (or -u {name}=0)',
                )
        return {n: checked(f"actions.{n}", n, scenario.actions[n]) for n in names}
    pieces = []
    for i, segment in enumerate(scenario.schedule):
        row = {}
        for name in names:
            if name in segment.values:
                row[name] = checked(f"actions.schedule[{i}].{name}", name, segment.values[name])
            elif name in scenario.actions:
                row[name] = checked(f"actions.{name}", name, scenario.actions[name])
            else:
                raise scenario.fail(
                    f"actions.schedule[{i}].{name}",
                    f"missing (the {_ordinal(i + 1)} [[actions.schedule]]): every action needs a value in every entry",
                    f"give it in that entry, or once for every entry under [actions]: {name} = 0",
                )
        pieces.append((math.inf if segment.until is None else segment.until, row))  # t_end may be earlier
    last = scenario.schedule[-1].until
    if last is not None and last < t_end:
        n = len(scenario.schedule) - 1
        raise scenario.fail(
            f"actions.schedule[{n}].until",
            f"the schedule ends at {_show(last)} s, before t_end = {_show(t_end)} s",
            "extend it, or leave `until` out of the last entry (it then holds to the end)",
        )
    return pieces


def _bind_plot(scenario: Scenario, model: Model, plotting: bool) -> PlotOptions:
    """The names to plot: those the scenario gives (which must exist), else `x`, `y` and `theta`
    when the model has them. Without both axes there is no path panel, which is an error only when
    the scenario named one axis and a plot is drawn."""
    configs = [c.name for c in model.configs]
    plot = dataclasses.replace(scenario.plot)
    named = [axis for axis in ("x", "y") if getattr(plot, axis) is not None]
    for axis in named:
        if getattr(plot, axis) not in configs:
            raise _unknown(scenario, model, f"plot.{axis}", getattr(plot, axis), "configuration", configs)
    for axis in ("x", "y"):
        if getattr(plot, axis) is None and axis in configs:
            setattr(plot, axis, axis)
    if (plot.x is None) != (plot.y is None):
        missing = "x" if plot.x is None else "y"
        if plotting and named:
            raise scenario.fail(
                f"plot.{missing}",
                f"{model.name} has no configuration `{missing}`",
                f'name the one to plot against plot.{named[0]}: [plot] {missing} = "…"',
            )
        plot.x = plot.y = None
    if plot.heading is None:
        plot.heading = "theta" if "theta" in configs else None
    elif plot.heading is False:
        plot.heading = None
    elif plot.heading not in configs:
        raise _unknown(scenario, model, "plot.heading", str(plot.heading), "configuration", configs)
    return plot


def _algebraic(
    scenario: Scenario,
    model: Model,
    params: dict[str, float],
    x0: dict[str, float],
    given: dict[str, float],
    actions: Any = None,
) -> dict[str, float]:
    """The algebraic configurations at the start, computed with the actions at t = 0 (`actions`, an
    `Actions`; none: zeros); a given one must agree (angles up to full turns)."""
    if not model.algebraic_configs:
        return {}
    import numpy as np  # the sim extra; imported only for a model with algebraic configurations

    from .. import numeric

    system = numeric.compile(model, params=params)
    state = np.zeros(len(model.configs))
    for i, c in enumerate(model.configs):
        state[i] = x0.get(c.name, 0.0)
    if actions is None:
        projected = system.project(state)
    else:
        from .problem import Scalar

        scalar = Scalar(model, system)
        u0 = actions.values(actions.segment_at(0.0), 0.0, state.tolist(), system.params, scalar.project)
        projected = scalar.project(state.tolist(), u0)
    computed = {c.name: float(projected[model.state_index(c.name)]) for c in model.algebraic_configs}
    periodic = {c.name for c in model.periodic_configs}
    for name, value in given.items():
        difference = value - computed[name]
        if name in periodic:
            difference = math.remainder(difference, 2 * math.pi)
        if not math.isfinite(computed[name]) or abs(difference) > 1e-9 * max(1.0, abs(value)):
            raise scenario.fail(
                f"initial.{name}",
                f"{_show(value)} disagrees with {_show(computed[name])}, the value {model.name}'s equation for "
                f"`{name}` gives from the other configurations",
                f"leave `{name}` out (it is computed), or change the configurations it is computed from",
            )
    return computed


def _parse_actions(scenario: Scenario, model: Model, plan: Any) -> Any:
    """The engine's Actions, parsed from `plan` (so a bad expression is refused before the run),
    each expression checked alone so that the error names its key."""
    from .actions import Actions
    from .errors import SimulationError

    names = [a.name for a in model.actions]
    for key, name, text in _expressions(plan):
        try:
            Actions.parse(model, {n: (text if n == name else 0.0) for n in names})
        except SimulationError as e:
            reason = e.message.removeprefix(f"actions: `{name}` = ")
            fix = "" if "write" in reason else "write a DCML expression of t, the configurations and the parameters"
            raise scenario.fail(key, reason, fix) from None
    try:
        return Actions.parse(model, plan)
    except SimulationError as e:  # one that needs the whole schedule (an algebraic loop, say)
        raise scenario.fail("actions", e.message, "") from None


def _expressions(plan: Any) -> list[tuple[str, str, str]]:
    """(key, action, text) of every expression in the specification, keyed as in the scenario."""
    found = []
    if isinstance(plan, dict):
        found = [(f"actions.{n}", n, v) for n, v in plan.items() if isinstance(v, str)]
    else:
        for i, (_, row) in enumerate(plan):
            found += [(f"actions.schedule[{i}].{n}", n, v) for n, v in row.items() if isinstance(v, str)]
    return found


# -- wording ----------------------------------------------------------------------------------
def _known_words(what: str, known: tuple[str, ...], name: str) -> str:
    suggestion = closest(name, known)
    listed = ", ".join(known)
    return (f"did you mean `{suggestion}`? " if suggestion else "") + f"the {what} are: {listed}"


def _home_of(key: str) -> str | None:
    """The table a key belongs in, when a scenario put it at the top level."""
    for table, keys in TABLES.items():
        if keys and key in keys:
            return table
    return None


def _type(value: Any) -> str:
    if isinstance(value, bool):
        return f"the boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"the string {value!r}"
    if isinstance(value, int | float):
        return f"the number {value}"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, dict):
        return "a table"
    return f"a {type(value).__name__}"


def _show(value: float) -> str:
    return f"{value:g}"


def _a(noun: str) -> str:
    return ("an " if noun[0] in "aeiou" else "a ") + noun


def _ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


#: The scenario readers other modules may call.
Reader = Callable[[Mapping[str, Any], Context], Any]
