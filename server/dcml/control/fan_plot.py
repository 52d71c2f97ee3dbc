"""The fan plot of a robustness study (`montecarlo.RobustnessResult`): one column per loop (open,
closed) side by side — on top a sample of the runs' paths in the plane (succeeded ones blue, failed
ones red) with the obstacles, the goal region and the reference; below, the tracking error over time
as percentile bands over the runs (5–95 % and 25–75 %, the median, the worst dashed), on one scale
for both loops. matplotlib's object-oriented API on the Agg canvas (no pyplot), as the other plots.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from ..planning import geometry
from ..simulation.trajectory_plot import format_of, save

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from .montecarlo import LoopResult, RobustnessResult


def plot_fan(result: RobustnessResult, path: str | os.PathLike[str], *, title: str | None = None) -> Path:
    """Draw `result` into `path` (.png or .svg), replaced atomically."""
    return save(path, render(result, format_of(path), title=title))


def render(result: RobustnessResult, fmt: str = "png", *, title: str | None = None) -> bytes:
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    loops = result.loops
    figure = Figure(figsize=(6 * len(loops), 8), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    grid = figure.add_gridspec(2, len(loops), height_ratios=(3, 2))
    errors = [loop.position if loop.position is not None else loop.error for loop in loops]
    label = "position error [plane units]" if loops[0].position is not None else "tracking error (weighted norm)"
    finite = [v for e in errors for v in e.bands[:, -1].tolist() + e.worst.tolist() if math.isfinite(v)]
    top = max(finite, default=0.0) * 1.05 or 1.0  # one scale for both loops
    planes = []
    for column, (loop, error) in enumerate(zip(loops, errors, strict=True)):
        planes.append(figure.add_subplot(grid[0, column]))
        _plane(planes[-1], result, loop)
        axes = figure.add_subplot(grid[1, column])
        _bands(axes, result, error)
        axes.set_ylim(0, top)
        axes.set_ylabel(label, fontsize="small")
    _same_view(planes)
    figure.suptitle(
        title
        or f"{result.model_name}: {result.runs} runs (seed {result.seed}, delay {result.delay} steps), "
        + ", ".join(f"{loop.name} {loop.success_share:.0%} succeed" for loop in loops)
    )
    out = io.BytesIO()
    metadata = {"Date": None} if fmt == "svg" else None
    with matplotlib.rc_context({"svg.hashsalt": "dcml"}):
        figure.savefig(out, format=fmt, metadata=metadata)
    return out.getvalue()


def _plane(axes: Axes, result: RobustnessResult, loop: LoopResult) -> None:
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.patches import Circle

    if result.obstacles:
        outlines = [geometry.outline(kind, data) for kind, data in result.obstacles]
        axes.add_collection(PolyCollection(outlines, closed=True, facecolors="0.6", edgecolors="0.3"))
    if result.goal is not None:
        gx, gy, tolerance = result.goal
        axes.add_patch(Circle((gx, gy), tolerance, facecolor="tab:green", alpha=0.25, edgecolor="tab:green"))
    if loop.paths is not None:
        kept = len(loop.paths)
        good = loop.success[:kept]
        for ok, color in ((True, "tab:blue"), (False, "tab:red")):
            lines = [p for p, s in zip(loop.paths, good, strict=True) if bool(s) == ok]
            if lines:
                axes.add_collection(LineCollection(lines, colors=color, linewidths=0.6, alpha=0.45))
    if result.reference is not None:
        axes.plot(result.reference[:, 0], result.reference[:, 1], color="black", linewidth=1.6, label="reference")
        axes.plot(*result.reference[0], "o", color="black", markersize=4)
        axes.legend(fontsize="small", loc="best")
    axes.autoscale_view()
    if result.plane is not None:
        axes.set_xlabel(result.plane[0])
        axes.set_ylabel(result.plane[1])
    shown = 0 if loop.paths is None else len(loop.paths)
    axes.set_title(f"{loop.name}: {loop.success_share:.1%} of {loop.runs} succeed ({shown} paths drawn)")
    axes.grid(True, alpha=0.3)


def _same_view(planes: list) -> None:
    """One view of the plane for every loop (the union of what each shows), equal scales."""
    x0 = min(a.get_xlim()[0] for a in planes)
    x1 = max(a.get_xlim()[1] for a in planes)
    y0 = min(a.get_ylim()[0] for a in planes)
    y1 = max(a.get_ylim()[1] for a in planes)
    for axes in planes:
        axes.set_xlim(x0, x1)
        axes.set_ylim(y0, y1)
        axes.set_aspect("equal", adjustable="box")


def _bands(axes: Axes, result: RobustnessResult, error) -> None:
    import numpy as np

    from .montecarlo import BANDS

    t = result.times
    bands = np.where(np.isfinite(error.bands), error.bands, np.nan)
    low, q1, median, q3, high = (bands[:, BANDS.index(b)] for b in (5.0, 25.0, 50.0, 75.0, 95.0))
    axes.fill_between(t, low, high, color="tab:blue", alpha=0.2, linewidth=0, label="5–95 %")
    axes.fill_between(t, q1, q3, color="tab:blue", alpha=0.4, linewidth=0, label="25–75 %")
    axes.plot(t, median, color="tab:blue", linewidth=1.2, label="median")
    worst = np.where(np.isfinite(error.worst), error.worst, np.nan)
    axes.plot(t, worst, color="tab:red", linestyle="--", linewidth=0.9, label="worst")
    axes.set_xlabel("t [s]")
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="x-small", loc="upper left")
