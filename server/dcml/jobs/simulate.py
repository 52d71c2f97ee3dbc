"""The simulate job: run a bound scenario, render and write its CSV and plot, and summarize the run
(the command line and the editors' child print the same summary)."""

from __future__ import annotations

import io
import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .. import scenario as scenarios
from ..language import Model
from .output_paths import make_folders

if TYPE_CHECKING:
    from ..simulation.trajectory import Trajectory

#: The libraries a run needs (matplotlib too when it draws).
NEEDS = ("numpy", "scipy", "sympy")
NEEDS_TO_DRAW = (*NEEDS, "matplotlib")


@dataclass(frozen=True)
class Run:
    """A run's trajectory; `stopped`: why it stopped at a limit (its trajectory up to the crossing),
    None when it ran to its end."""

    trajectory: Trajectory
    stopped: str | None = None


def run(model: Model, setup: scenarios.Setup) -> Run:
    """`simulate` with a bound scenario's values; a limit crossed stops the run there (or, with
    on_limit "warn", is listed in the trajectory's `crossings`, not raised as a Python warning).
    SimulationError for a numerical failure."""
    import warnings

    from ..simulation import LimitError, LimitWarning, simulate

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", LimitWarning)
            return Run(
                simulate(
                    model,
                    setup.x0,
                    setup.actions,
                    setup.t_end,
                    params=setup.params,
                    method=setup.method,
                    rtol=setup.rtol,
                    atol=setup.atol,
                    outputs=setup.dt,
                    engine=setup.engine,
                    on_limit=setup.on_limit,
                    dense=setup.dense,
                )
            )
    except LimitError as e:
        return Run(e.trajectory, e.message)


def panel_size(size: tuple[float, float], width: float) -> tuple[float, float]:
    """A figure `width` CSS pixels wide (an SVG inch shows as 96 of them; no narrower than 4 inches, where
    the panels would crowd), of the aspect of `size` (inches)."""
    inches = max(4.0, width / 96)
    return inches, inches * size[1] / size[0]


def panel_svg(trajectory: Trajectory, model: Model, setup: scenarios.Setup, width: float) -> bytes:
    """The plot as `write` draws it, as an SVG for an editor's panel `width` pixels wide."""
    from ..simulation import trajectory_plot

    options = setup.plot
    return trajectory_plot.render(
        trajectory,
        "svg",
        x=options.x,
        y=options.y,
        heading=options.heading or False,
        angles=[c.name for c in model.periodic_configs],
        arrows=options.arrows,
        title=options.title or f"{model.name}: simulated to t = {setup.t_end:g} s",
        size=panel_size(options.size, width),
        dpi=options.dpi,
    )


def write(
    trajectory: Trajectory, model: Model, setup: scenarios.Setup, outputs: dict[str, Path], strict: bool = False
) -> dict[str, str]:
    """Everything rendered first, then each file replaced at once (`strict`: the editor's rules, see
    `dcml.outputs`); the files written by kind."""
    from ..simulation import trajectory_plot

    data = {}
    if "csv" in outputs:
        text = io.StringIO()
        trajectory.to_csv(text)
        data["csv"] = text.getvalue().encode("utf-8")
    if "plot" in outputs:
        options = setup.plot
        data["plot"] = trajectory_plot.render(
            trajectory,
            trajectory_plot.format_of(outputs["plot"]),
            x=options.x,
            y=options.y,
            heading=options.heading or False,
            angles=[c.name for c in model.periodic_configs],
            arrows=options.arrows,
            title=options.title or f"{model.name}: simulated to t = {setup.t_end:g} s",
            size=options.size,
            dpi=options.dpi,
        )
    make_folders({kind: outputs[kind] for kind in data})
    for kind, payload in data.items():
        trajectory_plot.save(outputs[kind], payload, strict)
    return {kind: str(outputs[kind]) for kind in data}


def distance(trajectory: Trajectory, setup: scenarios.Setup) -> float | None:
    """The length of the path in the plane, along the output points."""
    x, y = setup.plot.x, setup.plot.y
    if x is None or y is None:
        return None
    points = [
        (a, b) for a, b in zip(trajectory[x].tolist(), trajectory[y].tolist(), strict=True) if math.isfinite(a + b)
    ]
    return math.fsum(math.dist(p, q) for p, q in itertools.pairwise(points))


def summary(
    trajectory: Trajectory,
    model: Model,
    shown: str,
    setup: scenarios.Setup,
    written: dict[str, str],
    stopped: str | None = None,
) -> dict[str, Any]:
    """The run as plain data (`dcml simulate --format json`); `stopped`: see `Run`."""
    x, y = setup.plot.x, setup.plot.y
    return {
        "model": model.name,
        "file": shown,
        "engine": trajectory.engine,
        "engine_note": trajectory.engine_note,
        "method": trajectory.method,
        "rtol": setup.rtol,
        "atol": setup.atol,
        "t_end": setup.t_end,
        "outputs": len(trajectory.t),
        "steps": trajectory.steps,
        "nfev": trajectory.nfev,
        "final": trajectory.final,
        "distance": distance(trajectory, setup),
        "distance_in": [x, y] if x is not None and y is not None else None,
        "wall_time": trajectory.wall_time,
        "written": written,
        "stopped": stopped,
        "stopped_at": float(trajectory.t[-1]) if stopped is not None and len(trajectory) else None,
        "limits_left": [c.message for c in trajectory.crossings] if stopped is None else [],
    }


def text(summary: dict[str, Any]) -> str:
    """The summary as the command line prints it."""
    note = f" ({summary['engine_note']})" if summary["engine_note"] else ""
    lines = [
        f"{summary['model']} ({summary['file']}): "
        + (
            f"stopped at t = {summary['stopped_at']:.6g} s (of {summary['t_end']:g} s): a limit was left"
            if summary["stopped_at"] is not None
            else f"simulated to t = {summary['t_end']:g} s"
        ),
        f"  engine: {summary['engine']}, {summary['method']}, rtol {summary['rtol']:g}, atol {summary['atol']:g}{note}",
        f"  steps: {summary['steps']} ({summary['nfev']} evaluations of f, {summary['outputs']} outputs)",
        "  final configuration: " + ", ".join(f"{k} = {v:.6g}" for k, v in summary["final"].items()),
    ]
    if summary["stopped"] is not None:
        lines.append(f"  stopped: {summary['stopped']}")
    lines += [f"  warning: {message}" for message in summary["limits_left"]]
    if summary["distance"] is not None:
        x, y = summary["distance_in"]
        lines.append(f"  distance travelled: {summary['distance']:.6g} (in the plane of {x}, {y})")
    time_taken = seconds(summary["wall_time"])
    lines.append(f"  integration time: {time_taken} (the run alone, without loading or building the model)")
    lines += [f"  wrote {path}" for path in summary["written"].values()]
    return "\n".join(lines) + "\n"


def seconds(value: float) -> str:
    """A duration as the summaries show it: milliseconds below a second."""
    return f"{value * 1e3:.3g} ms" if value < 1 else f"{value:.3g} s"
