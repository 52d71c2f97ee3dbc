"""The picture of a tracking run: the closed loop against the reference in the plane, the tracking
error over time, and the actions with the reference's and their limits; PNG or SVG, chosen by the
file's extension, written atomically (never through a link). matplotlib's object-oriented API with
the Agg canvas only (no pyplot: no global state of the caller changes)."""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import TYPE_CHECKING

from ..simulation.trajectory_plot import format_of, save

if TYPE_CHECKING:
    from .tracking import TrackResult

#: Actions drawn in a panel each up to this many; more share one panel.
OWN_PANELS = 4


def plot_tracking(result: TrackResult, path: str | os.PathLike[str]) -> Path:
    """Draw `result` into `path` (.png or .svg), replacing it atomically; returns the path written."""
    return save(path, render(result, format_of(path)))


def render(result: TrackResult, fmt: str = "png") -> bytes:
    """The plot's bytes in `fmt` ("png" or "svg"); nothing is written."""
    import matplotlib
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    drawing = result.drawing
    size = tuple(drawing.get("size", (12.0, 7.0)))
    dpi = int(drawing.get("dpi", 100))
    law, loop = result.law, result.loop
    names = list(result.config_names)
    t, X, U = loop.times, loop.states, loop.actions
    ref_t = law.times
    errors = result.errors()
    figure = Figure(figsize=size, dpi=dpi, layout="constrained")
    FigureCanvasAgg(figure)
    m = len(result.action_names)
    action_rows = m if m <= OWN_PANELS else 1
    rows = 1 + max(1, action_rows)
    grid = figure.add_gridspec(rows, 4 if result.plane else 2)
    right = 2 if result.plane else 0
    if result.plane is not None:
        i, j = (names.index(n) for n in result.plane)
        axes = figure.add_subplot(grid[:, :2])
        _obstacles(axes, drawing.get("obstacles") or [])
        axes.plot(law.x_ref[:, i], law.x_ref[:, j], "--", color="0.45", linewidth=1.4, label="reference")
        axes.plot(X[:, i], X[:, j], color="tab:blue", linewidth=1.5, label="closed loop")
        axes.plot(X[0, i], X[0, j], "o", color="tab:green", markersize=7, label="start")
        axes.plot(law.x_ref[0, i], law.x_ref[0, j], "o", mfc="none", color="0.45", markersize=7)
        axes.plot(law.x_ref[-1, i], law.x_ref[-1, j], "s", color="tab:red", markersize=7, label="reference's end")
        axes.set_aspect("equal", adjustable="datalim")
        axes.set_xlabel(result.plane[0])
        axes.set_ylabel(result.plane[1])
        axes.grid(True, alpha=0.3)
        axes.legend(fontsize="small", loc="best")
    error_axes = figure.add_subplot(grid[0, right:])
    shown = [k for k in range(len(names)) if k not in set(result.algebraic)] or list(range(len(names)))
    plane_error = result.plane_error()
    if plane_error is not None:
        error_axes.plot(t, plane_error, color="black", linewidth=1.6, label=f"distance in ({', '.join(result.plane)})")
    for k in shown:
        if result.plane is None or names[k] not in result.plane:
            error_axes.plot(t, errors[:, k], linewidth=1.0, label=names[k])
    error_axes.axvline(law.t0 + result.reference_steps * law.dt, color="0.6", linestyle=":", linewidth=1)
    error_axes.set_ylabel("tracking error", fontsize="small")
    error_axes.legend(fontsize="x-small", loc="best", ncol=2)
    error_axes.grid(True, alpha=0.3)
    error_axes.tick_params(labelsize="x-small")
    colors = matplotlib.rcParams["axes.prop_cycle"].by_key()["color"]
    for a, action in enumerate(result.action_names):
        row = 1 + (a if m <= OWN_PANELS else 0)
        axes = figure.add_subplot(grid[row, right:], sharex=error_axes)
        color = colors[a % len(colors)]
        if len(U):
            axes.plot(t[:-1], U[:, a], drawstyle="steps-post", color=color, linewidth=1.2, label=action)
        axes.plot(ref_t[:-1], law.u_ref[:, a], drawstyle="steps-post", color=color, alpha=0.5, linestyle="--")
        for limit in (law.u_low[a], law.u_high[a]):
            if np.isfinite(limit):
                axes.axhline(limit, color="tab:red", linestyle=":", linewidth=1)
        axes.set_ylabel(action if m <= OWN_PANELS else "actions", fontsize="small")
        axes.grid(True, alpha=0.3)
        axes.tick_params(labelsize="x-small")
        if m > OWN_PANELS:
            axes.legend(fontsize="x-small", loc="best")
        if row == rows - 1:
            axes.set_xlabel("t [s] (dashed: the reference's; dotted: the limits)", fontsize="small")
    title = drawing.get("title") or f"{result.model_name}: tracking the {result.source} (LQR, dt = {law.dt:g} s)"
    figure.suptitle(title)
    out = io.BytesIO()
    metadata = {"Date": None} if fmt == "svg" else None
    with matplotlib.rc_context({"svg.hashsalt": "dcml"}):
        figure.savefig(out, format=fmt, dpi=dpi, metadata=metadata)
    return out.getvalue()


#: The most obstacles drawn (a plan may have 100,000: its own plot rasterizes them; here they are context).
MAX_OBSTACLES = 2_000


def _obstacles(axes, shapes: list) -> None:
    """A plan's obstacles ((kind, data) each, `dcml.planning.geometry`'s shapes), filled grey, in one collection."""
    if not shapes:
        return
    from matplotlib.collections import PolyCollection

    from ..planning.geometry import outline

    outlines = [outline(kind, data) for kind, data in shapes[:MAX_OBSTACLES]]
    axes.add_collection(PolyCollection(outlines, closed=True, facecolors="0.75", edgecolors="0.45", zorder=0))
