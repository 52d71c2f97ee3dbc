"""The picture of a plan: on the left the plane (equal scales, fitting the workspace or the planning
bounds) — obstacles with their clearance (the robot's radius), the workspace, the planner's tree
drawn faintly, the path, the bodies as their true shapes at intervals along it (the start and the
end stronger), the robot's discs at intervals along it with
an arrow for each disc's heading (for BART: each steering unit's own angle, and the chassis
between them), the start and the goal region; on the right, each extra constraint over time
between its bounds (BART's chassis length), the angles, and the actions.

matplotlib's object-oriented API on the Agg canvas only (no pyplot), as the simulation's plots.
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from ..simulation.trajectory_plot import format_of, save
from . import geometry

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.collections import LineCollection

    from .result import PlanResult

#: Above this many obstacles the plot rasterizes them (in an SVG too).
RASTER_ABOVE = 2_000


def plot_plan(result: PlanResult, path: str | os.PathLike[str], *, footprints: int | None = None) -> Path:
    """Draw `result` (a PlanResult) into `path` (.png or .svg), replaced atomically."""
    return save(path, render(result, format_of(path), footprints=footprints))


def headings(result: PlanResult) -> list[str | None]:
    """The angle drawn at each robot point: the angle configuration sharing the point's suffix
    (x_front, y_front: phi_front), else the plot's heading."""
    drawing = result.drawing
    found = []
    for xname, _ in drawing["points"]:
        suffix = xname.partition("_")[2]
        match = [a for a in drawing["periodic"] if suffix and a.endswith("_" + suffix)]
        found.append(match[0] if match else drawing["heading"])
    return found


def render(result: PlanResult, fmt: str = "png", *, footprints: int | None = None) -> bytes:
    import matplotlib
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    drawing = result.drawing
    size, dpi = drawing["size"], drawing["dpi"]
    figure = Figure(figsize=size, dpi=dpi, layout="constrained")
    FigureCanvasAgg(figure)
    side = [("constraint", k) for k in range(len(drawing["constraints"]))]
    side += [("angles", None)] if drawing["periodic"] else []
    side += [("actions", None)] if result.action_names else []
    grid = figure.add_gridspec(max(1, len(side)), 3)
    plane = figure.add_subplot(grid[:, :2])
    t = np.asarray(result.times, dtype=float)
    states = np.asarray(result.path, dtype=float).reshape(len(t), len(result.config_names))
    column = {name: states[:, i] for i, name in enumerate(result.config_names)}
    _plane(plane, result, drawing, column, footprints, np, LineCollection)
    first = None
    for row, (kind, k) in enumerate(side):
        axes = figure.add_subplot(grid[row, 2], sharex=first)
        first = first or axes
        if kind == "constraint":
            text, low, high = drawing["constraints"][k]
            axes.plot(t, drawing["constraint_values"][k], color="tab:purple", linewidth=1.2)
            for bound in (low, high):
                if math.isfinite(bound):
                    axes.axhline(bound, color="tab:red", linestyle="--", linewidth=0.8)
            axes.set_title(text, fontsize="x-small")
        elif kind == "angles":
            for name in drawing["periodic"]:
                axes.plot(t, np.unwrap(column[name]), linewidth=1.0, label=name)
            axes.set_ylabel("angles [rad]", fontsize="small")
            axes.legend(fontsize="xx-small", loc="best")
        else:
            nothing = [math.nan] * len(result.action_names)  # a plan stopped before its first control
            for j, name in enumerate(result.action_names):
                values = [(result.actions_at(i) or nothing)[j] for i in range(len(t))]
                axes.plot(t, values, drawstyle="steps-post", linewidth=0.8, label=name)
            axes.set_ylabel("actions", fontsize="small")
            axes.legend(fontsize="xx-small", loc="best")
        axes.grid(True, alpha=0.3)
        axes.tick_params(labelsize="x-small")
        if row == len(side) - 1:
            axes.set_xlabel("t [s]", fontsize="small")
    verdict = "solved" if result.solved else ("not solved: " + (result.check.first_problem or result.status))
    verdict += result.cost_label()
    figure.suptitle(f"{drawing['title'] or result.model_name + ': a plan'} — {result.planner}, {verdict}")
    out = io.BytesIO()
    metadata = {"Date": None} if fmt == "svg" else None
    with matplotlib.rc_context({"svg.hashsalt": "dcml"}):
        figure.savefig(out, format=fmt, dpi=dpi, metadata=metadata)
    return out.getvalue()


def _obstacles(axes: Axes, shapes: list, radius: float, lines: type[LineCollection]) -> None:
    """The obstacles filled and their clearance dotted, as two collections (one artist each, not two
    per obstacle: 100,000 obstacles drew in ten minutes and 3 GB); beyond RASTER_ABOVE of them both
    are rasterized, so that an SVG holds one image of them rather than millions of vertices."""
    from matplotlib.collections import PolyCollection

    if not shapes:
        return
    many = len(shapes) > RASTER_ABOVE
    body = PolyCollection(_outlines(shapes, 0.0), closed=True, facecolors="0.55", edgecolors="0.3")
    body.set_rasterized(many)
    axes.add_collection(body)
    if radius > 0:
        clearance = lines(_outlines(shapes, radius), colors="0.45", linestyles=":", linewidths=0.8, zorder=2)
        clearance.set_rasterized(many)
        axes.add_collection(clearance)


def _outlines(shapes: list, clearance: float) -> list:
    """`geometry.outline` of each shape grown by `clearance`; the circles' all at once (NumPy)."""
    import numpy as np

    found: list = [None] * len(shapes)
    circles = [k for k, (kind, _) in enumerate(shapes) if kind == "circle"]
    if circles:
        cx, cy, r = np.array([shapes[k][1] for k in circles], dtype=float).T
        angles = 2 * np.pi * np.arange(97) / 96  # as geometry.outline
        r = r[:, None] + clearance
        rings = np.stack([cx[:, None] + r * np.cos(angles), cy[:, None] + r * np.sin(angles)], axis=2)
        for k, ring in zip(circles, rings, strict=True):
            found[k] = ring
    for k, (kind, data) in enumerate(shapes):
        if kind != "circle":
            found[k] = geometry.outline(kind, data, clearance)
    return found


def _plane(
    axes: Axes,
    result: PlanResult,
    drawing: dict,
    column: dict,
    footprints: int | None,
    np: ModuleType,
    lines: type[LineCollection],
) -> None:
    from matplotlib.patches import Circle

    radius = drawing["radius"]
    workspace = drawing.get("workspace")
    if workspace is not None:  # every body stays inside it
        x0, y0, x1, y1 = workspace
        axes.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.1", linewidth=1.6, label="workspace")
    if drawing["area"] is not None:  # the planning bounds of the robot's position
        x0, x1, y0, y1 = drawing["area"]
        axes.plot([x0, x1, x1, x0, x0], [y0, y0, y1, y1, y0], color="0.3", linewidth=1.0, label="bounds")
    _obstacles(axes, drawing["obstacles"], radius, lines)
    if drawing["tree"]:
        axes.add_collection(lines(drawing["tree"], colors="tab:blue", linewidths=0.4, alpha=0.12, label="tree"))
    px, py = drawing["plane"]
    axes.plot(column[px], column[py], color="tab:blue", linewidth=1.6, label=f"path ({px}, {py})")
    count = footprints if footprints is not None else drawing["arrows"]
    picks = np.unique(np.linspace(0, len(result.times) - 1, max(2, count)).round().astype(int))
    angles = headings(result)
    length = max(radius * 1.6, 0.05)
    for k in picks:
        centres = [(column[a][k], column[b][k]) for a, b in drawing["points"]]
        if len(centres) > 1:
            xs, ys = zip(*centres, strict=True)
            axes.plot(xs, ys, color="tab:orange", linewidth=1.0, alpha=0.8)
        for (cx, cy), angle in zip(centres, angles, strict=True):
            if radius > 0:
                axes.add_patch(Circle((cx, cy), radius, fill=False, edgecolor="tab:orange", linewidth=0.8))
            if angle is not None:
                a = column[angle][k]
                axes.annotate(
                    "",
                    (cx + length * math.cos(a), cy + length * math.sin(a)),
                    (cx, cy),
                    arrowprops={"arrowstyle": "->", "color": "tab:red", "linewidth": 0.9},
                )
    _bodies(axes, drawing, picks)
    axes.plot(column[px][0], column[py][0], "o", color="tab:green", markersize=8, label="start")
    goal = drawing["goal"]
    if px in goal and py in goal:
        axes.add_patch(
            Circle((goal[px], goal[py]), drawing["tolerance"], color="tab:green", alpha=0.25, label="goal region")
        )
        axes.plot(goal[px], goal[py], "*", color="tab:green", markersize=10)
    _limits(axes, drawing)
    axes.set_xlabel(px)
    axes.set_ylabel(py)
    axes.grid(True, alpha=0.3)
    # "best" weighs every vertex drawn (55 s for 100,000 obstacles): a fixed corner beyond RASTER_ABOVE
    axes.legend(fontsize="x-small", loc="best" if len(drawing["obstacles"]) <= RASTER_ABOVE else "upper right")


def _bodies(axes: Axes, drawing: dict, picks) -> None:
    """Each body as its true shape at the picked states (the start and the end among them): the
    start's and end's drawn stronger."""
    from matplotlib.collections import PolyCollection

    bodies = drawing.get("bodies") or []
    if not bodies:
        return
    last = int(picks[-1]) if len(picks) else 0
    for n, body in enumerate(bodies):
        outlines, strong = [], []
        for k in picks:
            kind, shape = geometry.place(body["kind"], body["data"], *body["poses"][int(k)])
            ring = geometry.outline(kind, shape) if kind == "circle" else list(shape)
            (strong if int(k) in (0, last) else outlines).append(ring)
        colour = f"C{(n + 1) % 10}"
        axes.add_collection(
            PolyCollection(outlines, closed=True, facecolors="none", edgecolors=colour, linewidths=0.7, alpha=0.7)
        )
        axes.add_collection(
            PolyCollection(
                strong, closed=True, facecolors=colour, edgecolors=colour, linewidths=1.0, alpha=0.35,
                label=body["key"],
            )
        )  # fmt: skip


def _limits(axes: Axes, drawing: dict) -> None:
    """Equal scales, the limits fitting the workspace (or the planning bounds of the robot's
    position) with a little room, else the data."""
    box = drawing.get("workspace")
    if box is None and drawing["area"] is not None:
        x0, x1, y0, y1 = drawing["area"]
        box = (x0, y0, x1, y1)
    if box is None:
        axes.set_aspect("equal", adjustable="datalim")
        axes.autoscale_view()
        return
    x0, y0, x1, y1 = box
    pad = 0.03 * max(x1 - x0, y1 - y0)
    axes.set_xlim(x0 - pad, x1 + pad)
    axes.set_ylim(y0 - pad, y1 + pad)
    axes.set_aspect("equal", adjustable="box")
