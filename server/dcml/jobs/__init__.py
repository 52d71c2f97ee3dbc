"""The motion commands' work — simulate, plan, analyze — as public functions over plain data, shared
by the command line (`dcml.cli`: argument parsing, printing, exit statuses) and the editors' child
process (`python -m dcml.jobs.motion_child`, driven by `dcml.lsp.motion`).

    from dcml.jobs import plan_scenario
    result = plan_scenario("examples/bart-plan.toml", seed=1)

A job reads and binds the scenario (the scenario reader), loads the model, runs the simulation or
planning layer on the bound values, and renders and writes its outputs. Mistakes come back as
exceptions the callers map to their own words: `InputError` (a file or an option that cannot be
used), `ModelErrors` (the model file has errors), the scenario's `ScenarioError`, the layers' own
`SimulationError` and `PlanError`. Nothing heavy is imported by this module.
"""

from __future__ import annotations

from typing import Any

from .job_errors import InputError, ModelErrors

__all__ = ["InputError", "ModelErrors", "plan_scenario"]


def __getattr__(name: str) -> Any:
    if name == "plan_scenario":  # the planning modules are loaded by the one who plans
        from .plan import plan_scenario

        return plan_scenario
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
