"""The picture of a trajectory: the path in the plane with heading arrows and start and end marks,
every configuration over time (angles unwrapped), and the actions over time; PNG or SVG, chosen by
the file's extension, written atomically.

matplotlib is imported only when a plot is drawn, and only its object-oriented API with the Agg
canvas: no pyplot, so drawing changes no global state (backend, open figures) of the caller.
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

from .. import outputs

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from .trajectory import Trajectory

FORMATS = {".png": "png", ".svg": "svg"}
#: Time panels per column on the right of the path.
ROWS = 5


class PlotError(ValueError):
    """A plot that cannot be drawn as asked (an unknown name, an unsupported extension)."""


def format_of(path: str | os.PathLike[str]) -> str:
    """ "png" or "svg", from the file's extension."""
    suffix = Path(path).suffix.lower()
    if suffix not in FORMATS:
        raise PlotError(f"{path}: a plot is written as .png or .svg, not {suffix or 'a file without extension'}")
    return FORMATS[suffix]


def plot_trajectory(
    trajectory: Trajectory,
    path: str | os.PathLike[str],
    *,
    x: str | None = None,
    y: str | None = None,
    heading: str | bool | None = None,
    angles: Iterable[str] = (),
    arrows: int = 12,
    title: str | None = None,
    size: tuple[float, float] = (10.0, 7.0),
    dpi: int = 100,
) -> Path:
    """Draw `trajectory` (t, y, u, config_names, action_names) into `path` (.png or .svg), replacing
    it atomically; returns the path written.

    `x`, `y`: the configurations of the path in the plane (by default `x` and `y`; no path panel
    when the trajectory has neither); `heading`: the angle of the arrows along it (by default
    `theta` when there is one; False: no arrows); `angles`: the configurations to unwrap (the
    periodic ones); `size` in inches. A name given that is not a configuration is a PlotError."""
    data = render(
        trajectory,
        format_of(path),
        x=x,
        y=y,
        heading=heading,
        angles=angles,
        arrows=arrows,
        title=title,
        size=size,
        dpi=dpi,
    )
    return save(path, data)


def render(
    trajectory: Trajectory,
    fmt: str = "png",
    *,
    x: str | None = None,
    y: str | None = None,
    heading: str | bool | None = None,
    angles: Iterable[str] = (),
    arrows: int = 12,
    title: str | None = None,
    size: tuple[float, float] = (10.0, 7.0),
    dpi: int = 100,
) -> bytes:
    """The plot's bytes in `fmt` ("png" or "svg"); nothing is written."""
    import matplotlib
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    configs = list(trajectory.config_names)
    actions = list(trajectory.action_names)
    x, y, heading = _names(configs, x, y, heading)
    t = np.asarray(trajectory.t, dtype=float)
    states = np.asarray(trajectory.y, dtype=float).reshape(len(t), len(configs))
    inputs = np.asarray(trajectory.u, dtype=float).reshape(len(t), len(actions))
    unwrap = set(angles)
    columns = {}
    for i, name in enumerate(configs):
        column = states[:, i]
        if name in unwrap:
            finite = np.isfinite(column)
            column = column.copy()
            column[finite] = np.unwrap(column[finite])
        columns[name] = column

    figure = Figure(figsize=size, dpi=dpi, layout="constrained")
    FigureCanvasAgg(figure)
    planar = x is not None and y is not None
    panels = len(configs) + (1 if actions else 0)
    rows = min(ROWS, max(panels, 1))
    panel_columns = max(1, math.ceil(panels / rows))
    grid = figure.add_gridspec(rows, panel_columns + (2 if planar else 0))
    if planar:
        _path(figure.add_subplot(grid[:, :2]), columns, x, y, heading, arrows, np)
    offset = 2 if planar else 0
    first = None
    names: list[str | None] = [*configs, *([None] if actions else [])]
    for k, name in enumerate(names):
        row, col = k % rows, k // rows
        axes = figure.add_subplot(grid[row, offset + col], sharex=first)
        first = first or axes
        if name is None:
            for j, action in enumerate(actions):
                axes.plot(t, inputs[:, j], drawstyle="steps-post", label=action, linewidth=1.2)
            axes.set_ylabel("actions")
            axes.legend(fontsize="x-small", loc="best")
        else:
            axes.plot(t, columns[name], linewidth=1.2)
            axes.set_ylabel(name + (" (unwrapped)" if name in unwrap else ""), fontsize="small")
        axes.grid(True, alpha=0.3)
        axes.tick_params(labelsize="x-small")
        if row == rows - 1 or k == len(names) - 1:
            axes.set_xlabel("t [s]", fontsize="small")
    if title:
        figure.suptitle(title)
    out = io.BytesIO()
    # the same bytes for the same trajectory: no date, and SVG element ids from a fixed salt
    metadata = {"Date": None} if fmt == "svg" else None
    with matplotlib.rc_context({"svg.hashsalt": "dcml"}):
        figure.savefig(out, format=fmt, dpi=dpi, metadata=metadata)
    return out.getvalue()


def _names(
    configs: list[str], x: str | None, y: str | None, heading: str | bool | None
) -> tuple[str | None, str | None, str | None]:
    """The path's and the arrows' configurations: those given (which must exist), else the defaults
    when present."""
    for name, role in ((x, "x"), (y, "y"), (heading, "heading")):
        if isinstance(name, str) and name not in configs:
            raise PlotError(f"the plot's {role} `{name}` is not a configuration (they are: {', '.join(configs)})")
    x = x if x is not None else ("x" if "x" in configs else None)
    y = y if y is not None else ("y" if "y" in configs else None)
    if heading is None or heading is True:
        heading = "theta" if "theta" in configs else None
    return x, y, heading or None


def _path(axes: Axes, columns: dict, x: str, y: str, heading: str | None, arrows: int, np: ModuleType) -> None:
    """The path in the plane, heading arrows spread along it, start and end marked."""
    px, py = columns[x], columns[y]
    axes.plot(px, py, color="tab:blue", linewidth=1.5, label="path")
    finite = np.flatnonzero(np.isfinite(px) & np.isfinite(py))
    if finite.size:
        start, end = finite[0], finite[-1]
        axes.plot(px[start], py[start], "o", color="tab:green", markersize=8, label="start")
        axes.plot(px[end], py[end], "s", color="tab:red", markersize=8, label="end")
        if heading is not None and arrows > 0:
            angle = columns[heading]
            picks = np.unique(np.linspace(start, end, arrows).round().astype(int))
            picks = picks[np.isfinite(angle[picks])]
            span = max(np.ptp(px[finite]), np.ptp(py[finite]), 1e-9)
            length = 0.07 * span
            axes.quiver(
                px[picks],
                py[picks],
                length * np.cos(angle[picks]),
                length * np.sin(angle[picks]),
                angles="xy",
                scale_units="xy",
                scale=1,
                width=0.006,
                headwidth=4,
                color="tab:orange",
                zorder=3,  # over the path, which they are tangent to
                label=f"heading ({heading})",
            )
    axes.set_aspect("equal", adjustable="datalim")
    axes.set_xlabel(x)
    axes.set_ylabel(y)
    axes.grid(True, alpha=0.3)
    axes.legend(fontsize="small", loc="best")


def save(path: str | os.PathLike[str], data: bytes, strict: bool = False) -> Path:
    """Replace `path` with `data` all at once, keeping an existing file's permissions; never through a
    symbolic link nor onto a file with other hard links; a device or a named pipe is written into
    (`dcml.outputs.write`; `strict`: regular files only, as the editor's commands write)."""
    return outputs.write(path, data, strict)
