"""Scenario files: a simulation (and a planning problem) described in TOML (`docs/scenarios.md`).

A layer of its own, above simulation and planning (it may import them; they never import it).
Reading happens in two steps, both before anything runs or is written:

- `read(path)` parses the TOML and checks its shape (`read`, the tables' readers in `plan_table`):
  known tables and keys, the type of every value, numbers in their ranges. It needs no model.
- `bind_simulation(scenario, model)` checks it against the model through the core's binder
  (`dcml.language.values`) and gives a `Setup`, what `simulate` takes (`bind`);
  `plan_binding.bind_plan(scenario, model)` gives the planner's `PlanningProblem`.

Every mistake is a `ScenarioError` whose message names the file, the dotted key
(`actions.schedule[2].until`) and the fix. Importing this package costs the standard library, the
language core and the light modules of the simulation layer; the planning layer is imported by
`plan` only.
"""

from __future__ import annotations

from .bind import bind_simulation, bind_start
from .read import EXTENSIONS, check_ranges, choose_model, from_document, loads, locate_model, override, parse, read
from .schema import (
    DEFAULTS,
    ENGINES,
    METHODS,
    POLICIES,
    TABLES,
    PlotOptions,
    Reader,
    Scenario,
    ScenarioChecks,
    ScenarioError,
    Segment,
    Setup,
)

__all__ = [
    "DEFAULTS",
    "ENGINES",
    "EXTENSIONS",
    "METHODS",
    "POLICIES",
    "TABLES",
    "PlotOptions",
    "Reader",
    "Scenario",
    "ScenarioChecks",
    "ScenarioError",
    "Segment",
    "Setup",
    "bind_simulation",
    "bind_start",
    "check_ranges",
    "choose_model",
    "from_document",
    "loads",
    "locate_model",
    "override",
    "parse",
    "read",
]
