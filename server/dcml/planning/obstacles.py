"""A plan's obstacles as arrays, with a uniform grid over their bounding circles: the data the native
validity checker (`validity.c`) reads at run time, and the index `PlanningProblem.collision` searches, so
that a check costs about the same with 10 obstacles or 100,000 and no obstacle is ever C code.

The grid only narrows the candidates: each obstacle sits in every cell its bounding box (its
bounding circle's, widened by a relative 1e-9 against rounding) covers, a disc of radius r at (x, y)
looks in the cells its own box covers, and every candidate is then judged by the exact rule (the
bounding circle, then the distance). A disc that touches an obstacle passes its bounding circle's
test, so its box meets the obstacle's; floating-point subtraction, division and floor are monotone,
so the cells meet too, and no touching obstacle is missed.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

#: The obstacle kinds' codes in the checker's data (`PLAN_CIRCLE`, … in validity.c).
KINDS = {"circle": 0, "box": 1, "polygon": 2}
#: A grid has at most this many cells per obstacle (plus a few), and holds at most this many entries
#: per obstacle (plus a few): larger cells when big obstacles would cover too many.
CELLS_PER_OBSTACLE = 4
ENTRIES_PER_OBSTACLE = 16
_SLACK = 1e-9  # relative widening of each bounding box (rounding in the queries is ~1e-16 relative)


@dataclass(frozen=True, eq=False)
class Obstacles:
    """The obstacles' arrays (each with one element at least, so that it has an address)."""

    count: int
    kind: np.ndarray  # int32 (N,): KINDS
    offset: np.ndarray  # int64 (N,): where each obstacle's numbers start in `data`
    size: np.ndarray  # int32 (N,): how many numbers it has (a polygon: 2 per corner, x then y)
    data: np.ndarray  # float64
    reach: np.ndarray  # float64 (N, 3): each bounding circle (cx, cy, r)
    cells: np.ndarray  # int32 (N, 4): (i0, j0, i1, j1), the cells each covers
    origin: tuple[float, float]  # the grid's lower left corner
    cell: float  # its cells' side
    shape: tuple[int, int]  # (columns, rows)
    cell_start: np.ndarray  # int64 (columns * rows + 1): cell k holds cell_items[cell_start[k]:cell_start[k + 1]]
    cell_items: np.ndarray  # int32: obstacle indices, in index order within a cell

    def near(self, points: Iterable[tuple[float, float]], r: float) -> list[int]:
        """The obstacles (indices, in order) that a disc of radius `r` at one of `points` may touch:
        every one it touches among them (see the module docstring). Points not finite touch none."""
        if self.count == 0:
            return []
        found: set[int] = set()
        (x0, y0), h = self.origin, self.cell
        columns, rows = self.shape
        start, items = self.cell_start, self.cell_items
        for px, py in points:
            if not (math.isfinite(px) and math.isfinite(py)):
                continue
            across, up = _span(px - r, px + r, x0, h, columns), _span(py - r, py + r, y0, h, rows)
            if across is None or up is None:
                continue
            for j in range(up[0], up[1] + 1):
                for i in range(across[0], across[1] + 1):
                    k = j * columns + i
                    found.update(items[start[k] : start[k + 1]].tolist())
        return sorted(found)


def _span(low: float, high: float, origin: float, cell: float, count: int) -> tuple[int, int] | None:
    """The first and last cell along one axis that [low, high] covers, clamped (as `plan_span` in C)."""
    a, b = math.floor((low - origin) / cell), math.floor((high - origin) / cell)
    if b < 0 or a >= count:
        return None
    return max(a, 0), min(b, count - 1)


def index(kinds: Sequence[str], data: Sequence[Sequence], reaches: Sequence[tuple[float, float, float]], radius: float):
    """The arrays and grid of obstacles of `kinds` with `data` (as in a `[plan]` table: a polygon's
    data its corners) and bounding circles `reaches`, for a robot of `radius` (half of it: the cells' least size)."""
    n = len(kinds)
    flat: list[float] = []
    offset = np.zeros(max(1, n), dtype=np.int64)
    size = np.zeros(max(1, n), dtype=np.int32)
    for k, (kind, values) in enumerate(zip(kinds, data, strict=True)):
        offset[k] = len(flat)
        if kind == "polygon":
            for x, y in values:
                flat += (x, y)
        else:
            flat += values
        size[k] = len(flat) - offset[k]
    kind = np.array([KINDS[k] for k in kinds] or [0], dtype=np.int32)
    reach = np.array(list(reaches) or [(0.0, 0.0, 0.0)], dtype=np.float64).reshape(-1, 3)
    values = np.array(flat or [0.0], dtype=np.float64)
    if n == 0:
        empty = np.zeros(2, dtype=np.int64)
        cells = np.zeros((1, 4), dtype=np.int32)
        return Obstacles(
            0, kind, offset, size, values, reach, cells, (0.0, 0.0), 1.0, (1, 1), empty, np.zeros(1, np.int32)
        )
    cx, cy, r = reach[:, 0], reach[:, 1], reach[:, 2]
    slack = _SLACK * (np.abs(cx) + np.abs(cy) + r + radius + 1.0)
    low_x, high_x, low_y, high_y = cx - r - slack, cx + r + slack, cy - r - slack, cy + r + slack
    x0, y0 = float(low_x.min()), float(low_y.min())
    width, height = float(high_x.max()) - x0, float(high_y.max()) - y0
    tiny = 1e-12 * max(width, height, 1.0)
    # about one obstacle a cell, but cells no smaller than half the robot's radius (a disc's box then
    # covers at most 5 × 5 of them), nor so thin a strip of obstacles makes too many
    h = max(math.sqrt(width * height / n), max(width, height) / (CELLS_PER_OBSTACLE * n), radius / 2, tiny)
    while True:
        columns, rows = math.floor(width / h) + 1, math.floor(height / h) + 1
        i0, i1 = np.floor((low_x - x0) / h), np.floor((high_x - x0) / h)
        j0, j1 = np.floor((low_y - y0) / h), np.floor((high_y - y0) / h)
        count = (i1 - i0 + 1) * (j1 - j0 + 1)
        small = columns * rows <= CELLS_PER_OBSTACLE * n + 16
        if small and float(count.sum()) <= ENTRIES_PER_OBSTACLE * n + 1024:
            break
        h *= 2.0
    i0, i1, j0, j1 = (a.astype(np.int64) for a in (i0, i1, j0, j1))
    count = count.astype(np.int64)
    total = int(count.sum())
    owner = np.repeat(np.arange(n, dtype=np.int64), count)
    within = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(count) - count, count)
    wide = np.repeat(i1 - i0 + 1, count)
    cell = (np.repeat(j0, count) + within // wide) * columns + np.repeat(i0, count) + within % wide
    order = np.argsort(cell, kind="stable")  # stable: each cell's obstacles in index order
    start = np.zeros(columns * rows + 1, dtype=np.int64)
    np.cumsum(np.bincount(cell, minlength=columns * rows), out=start[1:])
    cells = np.stack([i0, j0, i1, j1], axis=1).astype(np.int32)
    items = owner[order].astype(np.int32)
    return Obstacles(n, kind, offset, size, values, reach, cells, (x0, y0), h, (columns, rows), start, items)
