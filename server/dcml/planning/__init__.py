"""Motion planning with OMPL's control planners (the README's "Planning" section).

    from dcml.jobs import plan_scenario       # a scenario file, read and bound, then planned here
    result = plan_scenario("examples/bart-plan.toml", seed=1)
    result.solved, result.check.max_deviation, result.summary()
    result.to_csv("bart.plan.csv"); result.plot("bart.plan.png")

A bound problem (`dcml.scenario.plan_binding.bind_plan`: a scenario's `[plan]` table, docs/scenarios.md,
checked against its model) becomes an OMPL control `SimpleSetup` in `plan(problem)`: a state space over the model's
differential configurations, a control space over its actions, a state propagator on the simulation
layer's native step (a Python RK4 fallback), a validity checker (bounds, obstacles with the robot's
clearance, extra constraints as DCML expressions) and a goal region. The solution is then checked
independently, by simulating its controls again, and improved within the time limit under the plan's
objective (`cost`): shortcut (`shortcut`), then optimized by multiple shooting over the generated
CasADi step (`shooting`), each phase's plan kept only when cheaper and verified. Nothing here reads
a scenario file.

OMPL (the `plan` extra) is imported only when a plan is made; without it, `PlanError` says how
to install it. This module imports nothing until one of its names is used, so that the scenario
layer's `[plan]` reader can take the planner's accepted options (`planners`) without the rest.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .plan_errors import MISSING_OMPL, PlanError
    from .result import PlanResult
    from .run import plan

__all__ = ["MISSING_OMPL", "PlanError", "PlanResult", "plan"]
_HOME = {"MISSING_OMPL": "plan_errors", "PlanError": "plan_errors", "PlanResult": "result", "plan": "run"}


def __getattr__(name: str) -> Any:
    if name not in _HOME:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from importlib import import_module

    return getattr(import_module(f".{_HOME[name]}", __name__), name)
