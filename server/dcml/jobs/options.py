"""A scenario with the command line's options applied over it (options win over the file), each
value remembered as where it came from so that a message names the option the user wrote."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from .. import scenario as scenarios
from .job_errors import InputError


@dataclass(frozen=True)
class Options:
    """What `dcml simulate` was given besides the scenario: `params` and `initial` as (name, value,
    the word as written), `actions` as (name, the word: a number or an expression of t); None where
    an option is not given."""

    path: str | None = None
    model: str | None = None
    params: list[tuple[str, float, str]] = field(default_factory=list)
    initial: list[tuple[str, float, str]] = field(default_factory=list)
    actions: list[tuple[str, str]] = field(default_factory=list)
    t_end: float | None = None
    dt: float | None = None
    method: str | None = None
    engine: str | None = None
    rtol: float | None = None
    atol: float | None = None
    on_limit: str | None = None
    dense: bool | None = None


#: Options field → (the scenario's key, the option's name).
SETTINGS = (
    ("t_end", "t_end", "--t"),
    ("dt", "dt", "--dt"),
    ("method", "method", "--method"),
    ("engine", "engine", "--engine"),
    ("rtol", "rtol", "--rtol"),
    ("atol", "atol", "--atol"),
    ("on_limit", "on_limit", "--on-limit"),
    ("dense", "dense", "--no-dense"),
)


def read(path: str | None) -> scenarios.Scenario:
    """The scenario file at `path`, or for None an empty scenario of the command line."""
    if path is None:
        return scenarios.Scenario(source="command line", folder=Path.cwd(), origins=OptionNames())
    try:
        return scenarios.read(path)
    except OSError as e:
        raise InputError(f"cannot read {path}: {e.strerror or e}") from None


def check_file(path: str | None) -> None:
    """FILE, when given, is an existing file."""
    if path is not None and not os.path.isfile(path):
        raise InputError(f"{path}: no such file" if not os.path.exists(path) else f"{path}: not a file")


def apply(scenario: scenarios.Scenario, options: Options) -> scenarios.Scenario:
    """`scenario` with `options` over it (its ranges checked again: ScenarioError)."""
    origins = dict(scenario.origins)
    changes: dict[str, Any] = {}
    choose_model(options.path, options.model, changes, origins)
    for table, option, given in (("params", "-p", options.params), ("initial", "--x0", options.initial)):
        if given:
            values = dict(getattr(scenario, table))
            for name, value, text in given:
                values[name] = value
                origins[f"{table}.{name}"] = f"{option} {name}={text}"
            changes[table] = values
    if options.actions:
        actions = dict(scenario.actions)
        for name, text in options.actions:
            try:
                actions[name] = float(text)
            except ValueError:
                actions[name] = text  # an expression, parsed when the scenario is bound to the model
            origins[f"actions.{name}"] = f"-u {name}={text}"
        # an action given on the command line holds throughout: no schedule entry overrides it
        given = {name for name, _ in options.actions}
        changes["actions"] = actions
        changes["schedule"] = [
            scenarios.Segment(s.until, {n: v for n, v in s.values.items() if n not in given}) for s in scenario.schedule
        ]
    for attribute, key, option in SETTINGS:
        value = getattr(options, attribute)
        if value is not None:
            changes[key] = value
            origins[f"simulation.{key}"] = _origin(option, value)
    if isinstance(scenario.origins, OptionNames):
        origins = OptionNames(origins)
    changes["origins"] = origins
    return scenarios.override(scenario, **changes)


def _origin(option: str, value: Any) -> str:
    """The option as written: `--rtol 1e-06`, `--dense` or `--no-dense`."""
    if isinstance(value, bool):
        return option.replace("--no-", "--") if value else option
    return f"{option} {value:g}" if isinstance(value, float) else f"{option} {value}"


def choose_model(path: str | None, model: str | None, changes: dict[str, Any], origins: dict[str, str]) -> None:
    """FILE and --model over the scenario's [model] table, each remembered as where its value came
    from (also for dcml plan)."""
    if path is not None:
        check_file(path)
        changes["model_file"] = os.path.abspath(path)
        origins["model.file"] = "FILE"
    if model is not None:
        changes["model_name"] = model
        origins["model.name"] = "--model"


class OptionNames(dict):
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
