"""The robustness job: a scenario's `[uncertainty]` table over a tracking law — N Monte Carlo runs of
the open loop and the closed loop (`dcml.control.montecarlo.robustness`), judged by the scenario's
`[plan]` (its goal region, bodies, obstacles, workspace) when it has one, and the fan plot written.
`dcml track` calls `robustness_study` with the law it made; with no law the study is the open loop
of the scenario's own actions (`[actions]`, sampled at each `[simulation] dt` step and held)."""

from __future__ import annotations

import dataclasses
import os

from .. import scenario as scenarios
from ..control.law import TrackingLaw
from ..control.montecarlo import RobustnessResult, robustness
from ..language import Model
from ..planning.planners import MAX_SEED
from .job_errors import InputError
from .output_paths import check_outputs, make_folders
from .plan import load


def robustness_study(
    scenario: str | os.PathLike[str] | scenarios.Scenario,
    law: TrackingLaw | None = None,
    *,
    model: Model | None = None,
    engine: str = "auto",
    runs: int | None = None,
    seed: int | None = None,
    plot: str | os.PathLike[str] | None = None,
    sample: int = 50,
) -> RobustnessResult:
    """The study of `scenario` (a path, or a scenario read already, with its `model` or the one it
    names) for `law` (None: the open loop of the scenario's actions); `runs` and `seed` over the
    table's. ScenarioError for a mistake in the scenario, InputError for a law of another model or
    a plot that cannot be written."""
    from ..scenario.plan_binding import bind_plan
    from ..scenario.uncertainty_table import MAX_RUNS, bind

    inputs: list[str | os.PathLike[str] | None] = []
    if isinstance(scenario, scenarios.Scenario):
        model = model or _model_of(scenario)
    else:
        inputs.append(scenario)
        scenario, model = load(scenario)
    outputs = check_outputs(None, None if plot is None else str(plot), [*inputs, scenario.model_path])
    uncertainty = bind(scenario, model)
    for name, value, low, high in (("runs", runs, 1, MAX_RUNS), ("seed", seed, 0, MAX_SEED)):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise InputError(f"{name}={value!r}: give a whole number in [{low}, {high}]")
        uncertainty = dataclasses.replace(uncertainty, **{name: value})
    if law is None:
        law = scenario_law(scenario, model)
    _check_law(law, model)
    problem = bind_plan(scenario, model) if "plan" in scenario.tables else None
    try:
        result = robustness(model, law, uncertainty, problem=problem, engine=engine, sample=sample)
    except ValueError as error:  # a study too large to start
        raise InputError(str(error)) from None
    if "plot" in outputs:
        from ..control.fan_plot import plot_fan

        make_folders(outputs)
        plot_fan(result, outputs["plot"], title=scenario.plot.title)
    return result


def _model_of(scenario: scenarios.Scenario) -> Model:
    import dcml

    path = scenarios.locate_model(scenario)
    return scenarios.choose_model(scenario, list(dcml.load(path).models), str(path))


def _check_law(law: TrackingLaw, model: Model) -> None:
    configs = tuple(c.name for c in model.configs)
    actions = tuple(a.name for a in model.actions)
    if law.model_name != model.name or law.config_names != configs or law.action_names != actions:
        raise InputError(
            f"the tracking law is for `{law.model_name}` ({', '.join(law.config_names)}), not the scenario's model"
            f" `{model.name}` ({', '.join(configs)}): make the law from this scenario"
        )


def scenario_law(scenario: scenarios.Scenario, model: Model) -> TrackingLaw:
    """The open loop of the scenario's actions as a law with zero gains (`montecarlo.replayed_law`):
    the actions at the start of each `[simulation] dt` step to `t_end`, held over the step."""
    from ..control.montecarlo import replayed_law

    setup = scenarios.bind_simulation(scenario, model)
    if setup.dt is None:
        raise scenario.fail(
            "simulation.dt", "missing: the open loop takes the actions every step", "give the step: dt = 0.1"
        )
    return replayed_law(model, setup.x0, setup.actions, setup.params, setup.t_end, setup.dt)
