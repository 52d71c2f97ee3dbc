"""Motion planning with OMPL's control planners (the README's "Planning" section).

    from dcml.planning import plan_scenario
    result = plan_scenario("examples/bart-plan.toml", seed=1)
    result.solved, result.check.max_deviation, result.summary()
    result.to_csv("bart.plan.csv"); result.plot("bart.plan.png")

A scenario's `[plan]` table (`docs/scenarios.md`) becomes an OMPL control `SimpleSetup`: a state
space over the model's differential configurations, a control space over its actions, a state
propagator on the simulation layer's native step (a Python RK4 fallback), a validity checker
(bounds, obstacles with the robot's clearance, extra constraints as DCML expressions) and a goal
region. The solution is then checked independently, by simulating its controls again.

OMPL (the `plan` extra) is imported only when a plan is made; without it, `PlanError` says how
to install it. Nothing heavy is imported by this module.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from .errors import MISSING_OMPL, PlanError

if TYPE_CHECKING:
    from .result import PlanResult

__all__ = ["MISSING_OMPL", "PlanError", "PlanResult", "plan_scenario"]


def plan_scenario(
    scenario_path: Any,
    *,
    model_name: str | None = None,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
    engine: str = "auto",
) -> PlanResult:
    """Plan the scenario at `scenario_path` (a TOML file with a `[plan]` table); the keyword
    arguments override the scenario's values. `should_stop` is polled while solving (True: stop,
    and return the best path found so far); `progress(fraction, message)` hears how far the time
    limit has run; `engine`: the propagator, "native" (compiled C), "python" or "auto" (native when
    a C compiler works). Raises ScenarioError (a mistake in the scenario, named by key), PlanError
    (OMPL missing, a planner this OMPL cannot build, a seed it cannot take)."""
    from .run import plan_scenario as run

    return run(
        scenario_path,
        model_name=model_name,
        planner=planner,
        time_limit=time_limit,
        seed=seed,
        should_stop=should_stop,
        progress=progress,
        engine=engine,
    )


def __getattr__(name: str) -> Any:
    if name == "PlanResult":
        from .result import PlanResult

        return PlanResult
    raise AttributeError(name)
