"""Reading a scenario (TOML, with `tomllib`): its shape checked, no model needed — known tables
and keys, the type of every value, numbers in their ranges (t_end > 0, tolerances) — and the
options that override it, and finding its model. The `[plan]` table's reader is `plan_table`, the
`[uncertainty]` table's `uncertainty_table`."""

from __future__ import annotations

import dataclasses
import math
import os
import tomllib
from pathlib import Path
from typing import Any, NoReturn

from ..language.model import Model
from ..language.suggest import closest
from . import plan_table, track_table, uncertainty_table
from .schema import (
    ENGINES,
    FLAT,
    MAX_T_END,
    METHODS,
    MIN_RTOL,
    POLICIES,
    TABLES,
    Reader,
    Scenario,
    ScenarioChecks,
    ScenarioError,
    Segment,
    home_of,
    known_words,
    ordinal,
    show_number,
    type_of,
)

#: The tables of other commands (`dcml plan`'s `[plan]`): name → its reader. The other commands
#: accept and ignore them.
EXTENSIONS: dict[str, Reader] = {
    "plan": plan_table.read,
    "track": track_table.read,
    "uncertainty": uncertainty_table.read,
}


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
    return from_document(parse(text, source), source, folder)


def parse(text: str, source: str = "<scenario>") -> dict[str, Any]:
    """The TOML document of a scenario's text, not yet checked (ScenarioError when it is no TOML)."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(source, None, f"not valid TOML: {e}", "fix the syntax at that place") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables by recursion
        raise ScenarioError(
            source, None, "nested too deeply to read (arrays or inline tables inside each other)", FLAT
        ) from None


def from_document(
    document: dict[str, Any],
    source: str = "<scenario>",
    folder: Path | None = None,
    origins: dict[str, str] | None = None,
) -> Scenario:
    """A scenario from its parsed TOML document (`parse`); `origins`: dotted key → where a value
    came from when not from `source` (a sweep's value: its mistakes are named there)."""
    scenario = Scenario(source=source, folder=folder if folder is not None else Path.cwd(), origins=dict(origins or {}))
    context = ScenarioChecks(scenario)
    known = (*TABLES, *EXTENSIONS)
    for key, value in document.items():
        if key not in known:
            home = home_of(key)
            if home is not None:
                raise context.fail(key, f"`{key}` belongs in the [{home}] table", f"write it under a [{home}] header")
            raise context.fail(key, "unknown table", known_words("tables", known, key))
        if not isinstance(value, dict):
            raise context.fail(key, f"must be a table, not {type_of(value)}", f"write it as a [{key}] header")
    _read_model(context, document.get("model", {}))
    for name in ("params", "initial"):
        getattr(scenario, name).update(_read_numbers(context, name, document.get(name, {})))
    _read_actions(context, document.get("actions", {}))
    _read_simulation(context, document.get("simulation", {}))
    _read_plot(context, document.get("plot", {}))
    for name, reader in EXTENSIONS.items():
        if name in document:
            scenario.tables[name] = reader(document[name], context)
    return scenario


def _read_model(context: ScenarioChecks, table: dict[str, Any]) -> None:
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


def _read_numbers(context: ScenarioChecks, table_name: str, table: dict[str, Any]) -> dict[str, float]:
    """A table of name = number (parameters, initial configuration)."""
    example = {"params": "L = 0.5", "initial": "x = 0"}[table_name]
    values = {}
    for name, value in table.items():
        key = f"{table_name}.{name}"
        if isinstance(value, dict):
            raise context.fail(key, "must be a number, not a table", f"write e.g. {example}")
        values[name] = context.number(value, key, example)
    return values


def _action_value(context: ScenarioChecks, value: Any, key: str) -> float | str:
    """A number, or an expression of t and the configurations (a string, parsed in `bind`)."""
    if isinstance(value, str):
        if not value.strip():
            raise context.fail(key, "is an empty expression", 'write a number or an expression, e.g. "0.5 * sin(t)"')
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise context.fail(
            key, f"must be a number or an expression string, not {type_of(value)}", 'write e.g. 0.5 or "0.5 * sin(t)"'
        )
    return context.number(value, key, "0.5")


def _read_actions(context: ScenarioChecks, table: dict[str, Any]) -> None:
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
            f"must be an array of tables, not {type_of(entries)}",
            "write each piece as an [[actions.schedule]] header followed by `until = …` and the actions' values",
        )
    if not entries:
        raise context.fail("actions.schedule", "is empty", "give at least one [[actions.schedule]] entry")
    previous = 0.0
    for i, entry in enumerate(entries):
        key = f"actions.schedule[{i}]"
        which = f"(the {ordinal(i + 1)} [[actions.schedule]])"
        last = i == len(entries) - 1
        until = None
        if "until" in entry:
            until = context.number(entry["until"], f"{key}.until", "until = 2.5")
            if until <= previous:
                raise context.fail(
                    f"{key}.until",
                    f"{show_number(until)} {which} does not come after {show_number(previous)}",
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


def _read_simulation(context: ScenarioChecks, table: dict[str, Any]) -> None:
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
    if "dense" in table:
        scenario.dense = context.boolean(table["dense"], "simulation.dense", "dense = false")
    check_ranges(scenario)


def check_ranges(scenario: Scenario) -> None:
    """t_end, the output step and the tolerances in their ranges (again after options override them)."""
    if scenario.t_end is not None and not 0 < scenario.t_end < math.inf:
        raise scenario.fail(
            "simulation.t_end",
            f"must be greater than 0, not {show_number(scenario.t_end)}",
            "give the end time in s: t_end = 10",
        )
    if scenario.t_end is not None and scenario.t_end > MAX_T_END:
        raise scenario.fail(
            "simulation.t_end",
            f"{show_number(scenario.t_end)} s is later than {MAX_T_END:g} s (31 years)",
            "give the end time in s: t_end = 10",
        )
    if scenario.dt is not None:
        if not 0 < scenario.dt < math.inf:
            raise scenario.fail(
                "simulation.dt",
                f"must be greater than 0, not {show_number(scenario.dt)}",
                "give the output step in s: dt = 0.01",
            )
        if scenario.t_end is not None and scenario.dt > scenario.t_end:
            raise scenario.fail(
                "simulation.dt",
                f"the output step {show_number(scenario.dt)} is longer than t_end = {show_number(scenario.t_end)}",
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
            f"{show_number(scenario.rtol)} is out of range: a relative tolerance lies in [{MIN_RTOL:.3g}, 1)",
            "write e.g. rtol = 1e-8",
        )
    if not 0 < scenario.atol < math.inf:
        raise scenario.fail(
            "simulation.atol",
            f"{show_number(scenario.atol)} is out of range: an absolute tolerance is greater than 0",
            "write e.g. atol = 1e-10",
        )


def _read_plot(context: ScenarioChecks, table: dict[str, Any]) -> None:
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
                "plot.size", f"must be [width, height] in inches, not {type_of(size)}", "write size = [10, 7]"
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


def choose_model(scenario: Scenario, models: list[Model], shown: str) -> Model:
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


def _raise(error: Exception) -> NoReturn:
    raise error
