"""The plan job: read a scenario, bind its `[plan]` table to its model, plan (`dcml.planning.plan`),
and render, write and summarize the result (the command line and the editors' child)."""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .. import scenario as scenarios
from ..language import Model
from ..planning.plan_errors import PlanError
from ..planning.result import PlanResult
from .job_errors import InputError
from .options import choose_model
from .output_paths import make_folders
from .simulate import seconds

#: The libraries a plan needs (OMPL is the `plan` extra, the others the `sim` extra).
NEEDS = ("numpy", "scipy", "ompl")


def needs_wheel(engine: str | None, scenario: scenarios.Scenario | None = None) -> bool:
    """Whether a plan on `engine` (None: the scenario's) needs OMPL's Python wheel: every engine but
    "cpp", which plans in C++ against the system's OMPL."""
    if engine is None and scenario is not None:
        table = scenario.tables.get("plan")
        engine = getattr(table, "engine", None)
    return engine != "cpp"


def require_wheel(engine: str | None, scenario: scenarios.Scenario | None = None) -> None:
    """PlanError (OMPL missing) when a plan on `engine` needs the wheel and it is not installed."""
    if needs_wheel(engine, scenario):
        from ..planning.solve import ompl

        ompl()


def read_scenario(path: str, model_file: str | None, model_name: str | None) -> scenarios.Scenario:
    """The scenario at `path`, with FILE and --model over its [model] table."""
    try:
        scenario = scenarios.read(path)
    except OSError as e:
        raise InputError(f"cannot read {path}: {e.strerror or e}") from None
    changes: dict[str, Any] = {}
    origins = dict(scenario.origins)
    choose_model(model_file, model_name, changes, origins)
    return scenarios.override(scenario, origins=origins, **changes) if changes else scenario


def load(
    scenario_path: str | os.PathLike[str],
    model_name: str | None = None,
    shown: str | None = None,
) -> tuple[scenarios.Scenario, Model]:
    """The scenario and its model (ScenarioError for a mistake in either, or an unreadable file)."""
    import dcml

    try:
        scenario = scenarios.read(scenario_path, shown)
    except OSError as e:
        raise scenarios.ScenarioError(str(scenario_path), None, f"cannot read it: {e.strerror or e}") from None
    if model_name is not None:
        scenario = scenarios.override(scenario, model_name=model_name)
    path = scenarios.locate_model(scenario)
    document = dcml.load(path)
    errors = [d for d in document.diagnostics if d.is_error]
    if errors:
        first = errors[0]
        raise scenarios.ScenarioError(
            f"{path}:{first.span.line + 1}:{first.span.column + 1}",
            None,
            first.message,
            "fix the model first (dcml check)",
        )
    return scenario, scenarios.choose_model(scenario, list(document.models), str(path))


def plan_scenario(
    scenario_path: str | os.PathLike[str],
    *,
    model_name: str | None = None,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
    engine: str | None = None,
) -> PlanResult:
    """Plan the scenario at `scenario_path` (a TOML file with a `[plan]` table); the keyword
    arguments override the scenario's values (see `dcml.planning.plan`). Raises ScenarioError (a
    mistake in the scenario, named by key), PlanError (OMPL missing, a planner this OMPL cannot
    build, a propagator that is unavailable)."""
    if not isinstance(scenario_path, str | os.PathLike):
        raise PlanError(f"scenario_path must be the path of a scenario file (TOML), not {scenario_path!r:.40}")
    if model_name is not None and not isinstance(model_name, str):
        raise PlanError(f"model_name must be a model's name (text), not {model_name!r:.40}")
    try:
        scenario, model = load(scenario_path, model_name)
    except scenarios.ScenarioError:
        require_wheel(engine)  # OMPL missing where the plan needs it: said before the scenario's mistakes
        raise
    return plan(
        scenario,
        model,
        planner=planner,
        time_limit=time_limit,
        seed=seed,
        should_stop=should_stop,
        progress=progress,
        engine=engine,
    )


def plan(
    scenario: scenarios.Scenario,
    model: Model,
    *,
    planner: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
    engine: str | None = None,
) -> PlanResult:
    """Plan a scenario already read, for its model: its `[plan]` table bound to the model, then
    planned (see `plan_scenario`)."""
    from .. import planning
    from ..scenario.plan_binding import bind_plan

    require_wheel(engine, scenario)  # OMPL missing where the plan needs it: said before the scenario's mistakes
    problem = bind_plan(scenario, model)
    return planning.plan(
        problem,
        figure=scenario.plot,
        planner=planner,
        time_limit=time_limit,
        seed=seed,
        should_stop=should_stop,
        progress=progress,
        engine=engine,
    )


def write(result: PlanResult, outputs: dict[str, Path], strict: bool = False) -> dict[str, str]:
    """Everything rendered first, then each file replaced at once (`strict`: the editor's rules, see
    `dcml.outputs`); the files written by kind."""
    from ..planning import plan_plot
    from ..simulation.trajectory_plot import save

    data = {}
    if "csv" in outputs:
        data["csv"] = result.csv_text().encode("utf-8")
    if "plot" in outputs:
        data["plot"] = plan_plot.render(result, plan_plot.format_of(outputs["plot"]))
    make_folders({kind: outputs[kind] for kind in data})
    for kind, payload in data.items():
        save(outputs[kind], payload, strict)
    return {kind: str(outputs[kind]) for kind in data}


def panel_svg(result: PlanResult, width: float) -> bytes:
    """The plot as `write` draws it, as an SVG for an editor's panel `width` pixels wide."""
    import dataclasses

    from ..planning import plan_plot
    from .simulate import panel_size

    drawing = {**result.drawing, "size": panel_size(tuple(result.drawing["size"]), width)}
    return plan_plot.render(dataclasses.replace(result, drawing=drawing), "svg")


def text(summary: dict[str, Any]) -> str:
    """The summary as `dcml plan` prints it."""
    check = summary["check"]
    verdict = "solved" if summary["solved"] else "NOT solved"
    stopped = " (stopped)" if summary["stopped"] else ""
    length = summary["path_length"]
    lines = [
        f"{summary['model']} ({summary['file']}): {verdict}{stopped} — "
        f"{summary['status'].lower()} by {summary['planner']}"
        + (", brought into the goal by the optimizer" if summary.get("solved_by") == "optimize" else ""),
        f"  time: {seconds(summary['time'])}, {summary['propagations']} propagations ({summary['engine']}), "
        f"tree of {summary['tree_size']} states, seed {summary['seed']}",
        f"  path: {len(summary['controls'])} controls, {summary['duration']:.4g} s"
        + (f", {length:.4g} long in the plane" if length is not None else "")
        + f", ends {summary['goal_distance']:.3g} from the goal",
        f"  check (simulated again): {'passed' if check['passed'] else 'FAILED'} — largest deviation "
        f"{check['max_deviation']:.3g}"
        + (f" (of {', '.join(check['compared'])})" if check["compared"] else "")
        + f", reaches the goal: {_yes(check['reaches_goal'])}, clear of obstacles: "
        f"{_yes(check['clear_of_obstacles'])}, constraints: {_yes(check['constraints_satisfied'])}",
    ]
    lines += _phases(summary)
    if summary["note"]:
        lines.append(f"  note: {summary['note']}")
    if check["first_problem"]:
        lines.append(f"  first problem: {check['first_problem']}")
    lines += [f"  wrote {path}" for path in summary["written"].values()]
    return "\n".join(lines) + "\n"


def brief(summary: dict[str, Any], stopped: bool) -> str:
    """The shorter summary the editors show beside the plot."""
    verdict = "solved" if summary["solved"] else f"not solved ({summary['status']})"
    lines = [f"{summary['model']}: {verdict} with {summary['planner']} in {summary['time']:.3g} s"]
    if stopped:
        lines.append("  stopped early: the best path found so far")
    length = summary["path_length"]
    lines.append(
        f"  {summary['steps']} steps over {summary['duration']:.3g} s"
        + (f", path length {length:.4g}" if length is not None else "")
        + f", goal distance {summary['goal_distance']:.3g}"
    )
    lines.append(f"  {len(summary['controls'])} controls, {summary['propagations']} propagations ({summary['engine']})")
    if summary.get("cost") is not None:
        lines.append(f"  cost {summary['cost']:.4g} from the {summary['phase']}")
    return "\n".join(lines)


def _phases(summary: dict[str, Any]) -> list[str]:
    """The cost under the objective, and what each phase of the pipeline gave."""
    if summary.get("cost") is None:
        return []
    objective = " + ".join(f"{w:g}·{t}" if w != 1 else t for t, w in summary["objective"].items() if w)
    lines = [f"  cost ({objective}): {summary['cost']:.6g}, from the {summary['phase']}"]
    for phase in summary["phases"]:
        cost = "none" if phase["cost"] is None else f"{phase['cost']:.6g}"
        verified = "verified" if phase["verified"] else "not verified"
        note = f" — {phase['note']}" if phase["note"] else ""
        lines.append(f"    {phase['name']}: {cost} ({verified}, {seconds(phase['time'])}){note}")
    return lines


def _yes(value: bool) -> str:
    return "yes" if value else "no"
