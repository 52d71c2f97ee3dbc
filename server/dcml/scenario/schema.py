"""A scenario's schema: its tables and keys, the values they hold once read (`Scenario`) and once
bound to a model (`Setup`), `ScenarioError`, and `ScenarioChecks`, the checks every table's reader shares
(each failing with the value's dotted key and a fix). Only the standard library is imported."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..language.suggest import closest
from ..simulation.actions import Actions
from ..simulation.inputs import MAX_T_END
from ..simulation.limits import POLICIES
from ..simulation.methods import SIMULATE as SIMULATE_METHODS

__all__ = ["MAX_T_END", "POLICIES"]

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
    "simulation": ("t_end", "dt", "method", "engine", "rtol", "atol", "on_limit", "dense"),
    "plot": ("x", "y", "heading", "arrows", "title", "size", "dpi"),
}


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
    dense: bool = True  # outputs from the interpolant (False: a step lands on each output time)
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
    actions: Actions
    t_end: float
    dt: float | None
    method: str
    engine: str
    rtol: float
    atol: float
    plot: PlotOptions  # x, y and heading resolved to names of configurations (or None)
    on_limit: str = "stop"
    dense: bool = True


class ScenarioChecks:
    """Checks of one scenario's values, each failing with the value's dotted key (also for the
    readers of other commands' tables)."""

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario

    def fail(self, key: str, problem: str, fix: str = "") -> ScenarioError:
        return self.scenario.fail(key, problem, fix)

    def keys(self, table: Mapping[str, Any], key: str, allowed: tuple[str, ...]) -> None:
        for name in table:
            if name not in allowed:
                raise self.fail(f"{key}.{name}", f"unknown key in [{key}]", known_words("keys", allowed, name))

    def number(self, value: Any, key: str, example: str) -> float:
        """A finite number (an integer is taken as a float)."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(key, f"must be a number, not {type_of(value)}", f"write e.g. {example}")
        if not math.isfinite(value):
            raise self.fail(key, f"must be a finite number, not {value}", f"write e.g. {example}")
        return float(value)

    def positive(self, value: Any, key: str, example: str) -> float:
        number = self.number(value, key, example)
        if number <= 0:
            raise self.fail(key, f"must be greater than 0, not {show_number(number)}", f"write e.g. {example}")
        return number

    def string(self, value: Any, key: str, example: str) -> str:
        if not isinstance(value, str):
            raise self.fail(key, f"must be a string, not {type_of(value)}", f"write e.g. {example}")
        return value

    def integer(self, value: Any, key: str, low: int, high: int, example: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be an integer, not {type_of(value)}", f"write e.g. {example}")
        if not low <= value <= high:
            raise self.fail(key, f"must be between {low} and {high}, not {value}", f"write e.g. {example}")
        return value

    def boolean(self, value: Any, key: str, example: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(key, f"must be true or false, not {type_of(value)}", f"write e.g. {example}")
        return value

    def choice(self, value: Any, key: str, choices: tuple[str, ...]) -> str:
        text = self.string(value, key, f'{key.rsplit(".", 1)[-1]} = "{choices[0]}"')
        if text not in choices:
            raise self.fail(key, f"unknown value `{text}`", known_words("values", choices, text))
        return text


#: The reader of a table of its own (`[plan]`): `reader(table, context)`, its result kept in `Scenario.tables`.
Reader = Callable[[Mapping[str, Any], ScenarioChecks], Any]

FLAT = "a scenario's values are numbers, strings and short arrays: write them flat"


# -- wording ----------------------------------------------------------------------------------
def known_words(what: str, known: tuple[str, ...], name: str) -> str:
    suggestion = closest(name, known)
    listed = ", ".join(known)
    return (f"did you mean `{suggestion}`? " if suggestion else "") + f"the {what} are: {listed}"


def home_of(key: str) -> str | None:
    """The table a key belongs in, when a scenario put it at the top level."""
    for table, keys in TABLES.items():
        if keys and key in keys:
            return table
    return None


def type_of(value: Any) -> str:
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


def show_number(value: float) -> str:
    return f"{value:g}"


def a_noun(noun: str) -> str:
    return ("an " if noun[0] in "aeiou" else "a ") + noun


def ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"
