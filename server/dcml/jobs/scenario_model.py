"""The model a scenario runs: its file found, read and checked, and the model chosen in it."""

from __future__ import annotations

import os
from collections.abc import Callable

from .. import scenario as scenarios
from ..language import Analyzer, Model
from .job_errors import InputError, ModelErrors


def load(scenario: scenarios.Scenario, read: Callable[[str], bytes]) -> tuple[Model, str]:
    """The model to run, and its file as shown to the user. `read(path)` gives the file's bytes (the
    caller's reader, with its own refusals of pipes and folders); a model file with errors raises
    ModelErrors, a scenario naming no file or no such model a ScenarioError."""
    if scenario.model_file is None and scenario.source == "command line":
        raise InputError("give the model FILE, or a --scenario that names one")
    path = scenarios.locate_model(scenario)
    shown = str(path) if scenario.origins.get("model.file") != "FILE" else os.path.relpath(path)
    document = Analyzer().analyze_bytes(read(str(path)))
    errors = tuple(d for d in document.diagnostics if d.is_error)
    if errors:
        raise ModelErrors(shown, errors)
    return scenarios.choose_model(scenario, list(document.models), shown), shown
