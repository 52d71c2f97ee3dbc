"""The track job: read a scenario, make its reference (its `[plan]` planned, or its `[actions]`
simulated), the LQR along it and the closed loop from the `[track]` table's offset start, then render,
write and summarize the result (the command line; `dcml.control.track` is the same over Python values)."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import scenario as scenarios
from ..control.track_request import DEFAULT_DT, TrackRequest
from ..language import Model
from ..planning.plan_errors import PlanError
from .job_errors import InputError
from .output_paths import make_folders
from .plan import load
from .simulate import seconds

if TYPE_CHECKING:
    from ..control.montecarlo import RobustnessResult
    from ..control.tracking import TrackResult

#: The libraries a tracking run needs (a plan's reference needs OMPL too: `PLAN_NEEDS`).
NEEDS = ("numpy", "scipy", "sympy", "matplotlib")
PLAN_NEEDS = (*NEEDS, "ompl")


def source(scenario: scenarios.Scenario) -> str:
    """Where the scenario's reference comes from: its [track] reference, else "plan" when it has a
    [plan] table, else "schedule"."""
    request = scenario.tables.get("track") or TrackRequest()
    return request.reference or ("plan" if "plan" in scenario.tables else "schedule")


def track_scenario(
    scenario_path: str | os.PathLike[str],
    *,
    model_name: str | None = None,
    engine: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
) -> TrackResult:
    """Track the scenario at `scenario_path` (see `track`). Raises ScenarioError (a mistake in the
    scenario, named by key) or PlanError (a plan's reference that cannot be planned)."""
    if not isinstance(scenario_path, str | os.PathLike):
        raise InputError(f"scenario_path must be the path of a scenario file (TOML), not {scenario_path!r:.40}")
    scenario, model = load(scenario_path, model_name)
    return track(scenario, model, engine=engine, time_limit=time_limit, seed=seed)


def track(
    scenario: scenarios.Scenario,
    model: Model,
    *,
    engine: str | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    should_stop: Callable[[], bool] | None = None,
    progress: Callable[[float, str], None] | None = None,
) -> TrackResult:
    """The reference, the law and the closed loop of a scenario already read, for its model; `engine`
    overrides the [track] table's, `time_limit` and `seed` the [plan] table's. ScenarioError names the
    value at fault, PlanError says why a plan cannot be made."""
    from .. import numeric
    from ..control import reference as references
    from ..control.tracking import TrackError, track_reference
    from ..scenario.track_table import check_names

    request: TrackRequest = scenario.tables.get("track") or TrackRequest()
    check_names(scenario, request, model)
    params, x0, algebraic = scenarios.bind_start(scenario, model)
    compiled = numeric.compile(model, params)
    plane, heading = _plane(scenario, model)
    where = source(scenario)
    plan_summary, note, obstacles = None, None, []
    try:
        if where == "plan":
            ref, plan_summary, note, obstacles = _plan_reference(
                scenario, model, compiled, request, time_limit, seed, should_stop, progress
            )
        else:
            ref = _schedule_reference(scenario, model, compiled, request, {**x0, **algebraic})
    except references.ReferenceError as error:
        if error.key is not None:
            raise scenario.fail(f"track.{error.key}", str(error)) from None
        raise scenario.fail("track.reference", str(error), _reference_fix(where)) from None
    try:
        result = track_reference(
            compiled,
            ref,
            offset=request.offset,
            Q=request.Q,
            R=request.R,
            Q_f=request.Q_f,
            t_end=request.t_end,
            settle=request.settle,
            engine=engine or request.engine,
            plane=plane,
            heading=heading,
            plan=plan_summary,
            note=note,
        )
    except TrackError as error:
        key = f"track.{error.key}" if error.key and error.key != "reference" else "track"
        raise scenario.fail(key, str(error), _fix(error.key)) from None
    drawing = {
        "title": scenario.plot.title,
        "size": scenario.plot.size,
        "dpi": scenario.plot.dpi,
        "obstacles": obstacles,
    }
    return dataclasses.replace(result, drawing=drawing)


def _plan_reference(scenario, model, compiled, request, time_limit, seed, should_stop, progress):
    from ..control import reference as references
    from .plan import plan

    if "plan" not in scenario.tables:
        raise scenario.fail(
            "track.reference",
            "is `plan`, but the scenario has no [plan] table",
            'add a [plan] table, or track the [actions]: reference = "schedule"',
        )
    planned = plan(scenario, model, time_limit=time_limit, seed=seed, should_stop=should_stop, progress=progress)
    if not planned.controls:
        raise PlanError(f"the plan has no controls ({planned.status}): there is nothing to track")
    dt = request.dt if request.dt is not None else scenario.tables["plan"].step
    ref = references.from_plan(compiled, planned, dt, request.substeps)
    summary = planned.summary()
    kept = ("planner", "solved", "status", "phase", "cost", "duration", "seed", "time", "goal_distance")
    bounds = compiled.config_bounds
    periods = [hi - lo if p else 0.0 for (lo, hi), p in zip(bounds.tolist(), compiled.periodic.tolist(), strict=True)]
    on_steps, end = references.deviation(ref, planned.times, planned.path, periods)
    summary["reference_deviation"] = {"on_steps": on_steps if on_steps == on_steps else None, "end": end}
    kept = (*kept, "reference_deviation")
    note = (
        None if planned.solved else f"the plan is not solved ({planned.status.lower()}): its path is tracked as it is"
    )
    return ref, {k: summary[k] for k in kept}, note, list(planned.drawing.get("obstacles", []))


def _schedule_reference(scenario, model, compiled, request, start: dict[str, float]):
    from ..control import reference as references

    setup = scenarios.bind_simulation(scenario, model)
    dt = request.dt if request.dt is not None else (scenario.dt or DEFAULT_DT)
    x0 = [start[name] for name in compiled.configurations]
    actions_at = references.schedule(compiled, setup.actions)
    return references.from_schedule(compiled, x0, actions_at, setup.t_end, dt, request.substeps)


def _plane(scenario: scenarios.Scenario, model: Model) -> tuple[tuple[str, str] | None, str | None]:
    """The plot's plane and heading: the [plot] table's (which must name configurations), else x, y, theta."""
    names = [c.name for c in model.configs]
    options = scenario.plot
    for key, name in (("plot.x", options.x), ("plot.y", options.y)):
        if name is not None and name not in names:
            raise scenario.fail(
                key, f"`{name}` is not a configuration of `{model.name}`", f"choose one of {', '.join(names)}"
            )
    x = options.x or ("x" if "x" in names else None)
    y = options.y or ("y" if "y" in names else None)
    heading = options.heading if isinstance(options.heading, str) else None
    if heading is not None and heading not in names:
        raise scenario.fail(
            "plot.heading", f"`{heading}` is not a configuration of `{model.name}`", f"choose one of {', '.join(names)}"
        )
    if heading is None and options.heading is not False and "theta" in names:
        heading = "theta"
    return ((x, y) if x is not None and y is not None else None), heading


def _reference_fix(where: str) -> str:
    if where == "plan":
        return "take a longer [track] dt, or check the [plan] table"
    return "check the [actions] and [simulation] t_end, or take a longer [track] dt"


def _fix(key: str | None) -> str:
    if key is None:
        return ""
    if key == "t_end":
        return ""  # the message says it
    if key == "engine":
        return 'write engine = "numpy" (or install a C compiler)'
    if key.startswith(("Q.", "R.", "Q_f.")):
        return "give a weight ≥ 0 (R > 0) to a name of the model"
    if key.startswith("offset."):
        return "offset the differential configurations"
    return ""


def wants_study(scenario: scenarios.Scenario, runs: int | None) -> bool:
    """Whether `dcml track` runs the Monte Carlo after the loop: an [uncertainty] table, or `--runs`."""
    return runs is not None or "uncertainty" in scenario.tables


def fan_path(plot: str | None, fan: str | None) -> str | None:
    """The fan plot's file: `fan`, else beside the plot (`OUT.png` → `OUT-fan.png`), else none."""
    if fan is not None or plot is None:
        return fan
    path = Path(plot)
    return str(path.with_name(f"{path.stem}-fan{path.suffix}"))


def study(
    scenario: scenarios.Scenario,
    model: Model,
    result: TrackResult,
    *,
    runs: int | None = None,
    engine: str | None = None,
) -> RobustnessResult:
    """The Monte Carlo of the scenario's [uncertainty] over the law `result` tracked with: the open
    loop (the reference's actions replayed) and the closed loop over the same draws, judged by the
    [plan] when there is one. `runs` over the table's; `engine` the loop's (the batch engine's)."""
    from .robustness import robustness_study

    loop_engine = engine or (scenario.tables.get("track") or TrackRequest()).engine or "auto"
    return robustness_study(scenario, result.law, model=model, runs=runs, engine=loop_engine)


def write(
    result: TrackResult,
    outputs: dict[str, Path],
    strict: bool = False,
    robustness: RobustnessResult | None = None,
) -> dict[str, str]:
    """Everything rendered first, then each file replaced at once (`strict`: the editor's rules, see
    `dcml.outputs`); the files written by kind (the fan plot when there is a `robustness` study)."""
    from ..control import tracking_plot
    from ..simulation.trajectory_plot import format_of, save

    data = {}
    if "csv" in outputs:
        data["csv"] = result.csv_text().encode("utf-8")
    if "plot" in outputs:
        data["plot"] = tracking_plot.render(result, format_of(outputs["plot"]))
    if "fan" in outputs and robustness is not None:
        from ..control import fan_plot

        title = result.drawing.get("title") if result.drawing else None
        data["fan"] = fan_plot.render(robustness, format_of(outputs["fan"]), title=title)
    make_folders({kind: outputs[kind] for kind in data})
    for kind, payload in data.items():
        save(outputs[kind], payload, strict)
    return {kind: str(outputs[kind]) for kind in data}


def text(summary: dict[str, Any]) -> str:
    """The summary as `dcml track` prints it."""
    note = f" ({summary['engine_note']})" if summary["engine_note"] else ""
    lines = [
        f"{summary['model']} ({summary['file']}): tracked the {summary['reference']} with a time-varying LQR",
        f"  reference: {summary['steps']} steps of {summary['dt']:g} s ({summary['substeps']} RK4 substeps each)"
        f" to t = {summary['reference_end']:.6g} s; closed loop to t = {summary['t_end']:.6g} s",
    ]
    plan = summary.get("plan")
    if plan is not None:
        verdict = "solved" if plan["solved"] else "NOT solved"
        lines.append(
            f"  plan: {verdict} by {plan['planner']} ({plan['phase']}), {plan['duration']:.4g} s long, "
            f"planned in {seconds(plan['time'])}, seed {plan['seed']}"
        )
        deviation = plan["reference_deviation"]
        on_steps = "" if deviation["on_steps"] is None else f"{_g(deviation['on_steps'])} from its path at most, "
        lines.append(f"  the plan simulated again on the law's steps: {on_steps}{_g(deviation['end'])} at its end")
    lines.append(
        f"  engine: {summary['engine']}{note}; law made in {seconds(summary['law_time'])}, "
        f"loop run in {seconds(summary['loop_time'])}"
    )
    if summary["offset"]:
        lines.append("  start offset: " + ", ".join(f"{k} = {v:.6g}" for k, v in summary["offset"].items()))
    plane = summary["plane_error"]
    if plane is not None:
        x, y = summary["plane"]
        lines.append(
            f"  distance from the reference in ({x}, {y}): {_g(plane['start'])} at the start, {_g(plane['final'])} at "
            f"the reference's end, {_g(plane['end'])} at t_end, at most {_g(plane['max'])}"
        )
    lines.append("  final error: " + ", ".join(f"{k} = {_g(v)}" for k, v in summary["final_error"].items()))
    lines.append(f"  saturated: {100 * summary['saturated_share']:.3g} % of the steps (an action at its limit)")
    if not summary["finite"]:
        lines.append("  warning: the closed loop left the finite numbers")
    if summary["note"]:
        lines.append(f"  note: {summary['note']}")
    if summary.get("robustness") is not None:
        lines += robustness_text(summary["robustness"])
    lines += [f"  wrote {path}" for path in summary["written"].values()]
    return "\n".join(lines) + "\n"


def robustness_text(study: dict[str, Any]) -> list[str]:
    """The Monte Carlo's lines of the summary: the success shares, then each loop's tracking error
    (in the plane when the model has one, else the weighted norm) at the end and at its peak."""
    loops = study["loops"]
    shares = ", ".join(f"{name} {100 * loop['success_share']:.3g} %" for name, loop in loops.items())
    lines = [
        f"  robustness: {study['runs']:,} runs (seed {study['seed']}, delay {study['delay_steps']} steps, "
        f"{study['engine']} engine); success: {shares}"
    ]
    for name, loop in loops.items():
        error = loop["position_error"] or loop["error"]
        what = "position error" if loop["position_error"] is not None else "error"
        final, peak = error["final"], error["peak"]
        failures = ", ".join(f"{n} {cause}" for cause, n in loop["failures"].items())
        lines.append(
            f"    {name}: final {what} mean {_g(final['mean'])}, p95 {_g(final['p95'])}, worst {_g(final['worst'])};"
            f" peak mean {_g(peak['mean'])}, p95 {_g(peak['p95'])}, worst {_g(peak['worst'])}"
            + (f"; failed: {failures}" if failures else "")
        )
    return lines


def _g(value: float | None) -> str:
    return "nan" if value is None or value != value else f"{value:.3g}"
