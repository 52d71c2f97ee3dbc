"""A plan's obstacles as arrays, with a hashed grid of levels over their bounding circles: the data
the native validity checker (`validity.c`) reads at run time, and the index
`PlanningProblem.collision` searches, so that a check costs about the same with 10 obstacles or
100,000, however they lie, and no obstacle is ever C code.

The index: level L has square cells of side `cell · 2**L` from a common origin (level 0's side is
half the robot's radius, so a disc's box covers at most 5 × 5 of its cells, or smaller when the
coordinates' spread asks it: cell numbers stay below 2**50). Each obstacle sits on the lowest level
whose cells are at least as wide as its bounding box (its bounding circle's, widened by a relative
1e-9 against rounding), in the (at most 2 × 2) cells that box covers. Only occupied cells are
stored, found by a hash of (level, column, row) in buckets: a far outlier, a line or a cluster cost
no empty cells, and a huge obstacle sits in a few large cells instead of thousands of small ones.

A disc of radius r at (x, y) looks, on every occupied level, in the cells its own box covers (or
over that level's cells, when its box covers more cells than the level has), and every candidate is
then judged once by the exact rule (the bounding circle, then the distance). A disc that touches an
obstacle passes its bounding circle's test, so its box meets the obstacle's; floating-point
subtraction, division by a power of two and floor are monotone, so the cells meet too, and no
touching obstacle is missed.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

#: The obstacle kinds' codes in the checker's data (`PLAN_CIRCLE`, … in validity.c).
KINDS = {"circle": 0, "box": 1, "polygon": 2}
#: Cell numbers (from the origin, on level 0) stay below 2**SPAN_BITS: exact in a double, and far from
#: int64's end; with coordinates within ±1e9 level 0's cells are then 4e-6 m at the least.
SPAN_BITS = 50
_SLACK = 1e-9  # relative widening of each bounding box (rounding in the queries is ~1e-16 relative)
#: The bucket hash's odd multipliers (as `plan_hash` in validity.c): (level, column, row) → 64 bits.
_HASH = (0x165667B19E3779F9, 0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F)


#: Up to this many obstacles `near` gives them all: each is judged by the exact rule anyway, in index
#: order, so the first touching one is the same; the index's Python search costs more than that.
SCAN_BELOW = 16


@dataclass(frozen=True, eq=False)
class Obstacles:
    """The obstacles' arrays and their index (each array with one element at least, so that it has an address)."""

    count: int
    kind: np.ndarray  # int32 (N,): KINDS
    offset: np.ndarray  # int64 (N,): where each obstacle's numbers start in `data`
    size: np.ndarray  # int32 (N,): how many numbers it has (a polygon: 2 per corner, x then y)
    data: np.ndarray  # float64
    reach: np.ndarray  # float64 (N, 3): each bounding circle (cx, cy, r)
    first: np.ndarray  # int64 (N, 2): the first (column, row) each covers, on its level
    origin: tuple[float, float]  # the cells' common lower left corner
    cell: float  # level 0's cells' side; level L's is cell * 2**L
    levels: np.ndarray  # int32: the occupied levels, ascending
    level_range: np.ndarray  # int64 (levels, 4): (i0, j0, i1, j1), the span of each level's occupied cells
    level_cells: np.ndarray  # int64 (levels + 1): level l's cells are cells level_cells[l]:level_cells[l + 1]
    cell_key: np.ndarray  # int64 (cells, 2): each occupied cell's (column, row)
    cell_start: np.ndarray  # int64 (cells + 1): cell e holds cell_items[cell_start[e]:cell_start[e + 1]]
    cell_items: np.ndarray  # int32: obstacle indices, in index order within a cell
    mask: int  # buckets - 1 (buckets: a power of two)
    bucket_start: np.ndarray  # int64 (buckets + 1): bucket b holds bucket_cells[bucket_start[b]:bucket_start[b + 1]]
    bucket_cells: np.ndarray  # int32: cell numbers

    def near(self, points: Iterable[tuple[float, float]], r: float) -> list[int]:
        """The obstacles (indices, in order) that a disc of radius `r` at one of `points` may touch:
        every one it touches among them (see the module docstring). Points not finite touch none."""
        if self.count <= SCAN_BELOW:  # judging a few obstacles costs less than finding the near ones
            return list(range(self.count))
        found: set[int] = set()
        for px, py in points:
            found.update(self.candidates(px, py, r))
        return sorted(found)

    def candidates(self, px: float, py: float, r: float) -> set[int]:
        """The obstacles of the cells a disc of radius `r` at (px, py) looks in: those the checker
        judges for it (each once; `examined` in validity.c counts them)."""
        found: set[int] = set()
        if self.count == 0 or not (math.isfinite(px) and math.isfinite(py)):
            return found
        (x0, y0), cells, items = self.origin, self._cells, self._items
        for level, h, low_i, low_j, high_i, high_j, begin, end in self._levels:
            across = _span(px - r, px + r, x0, h, low_i, high_i)
            up = _span(py - r, py + r, y0, h, low_j, high_j)
            if across is None or up is None:
                continue
            (i0, i1), (j0, j1) = across, up
            if (i1 - i0 + 1) * (j1 - j0 + 1) > end - begin:  # fewer cells on the level than in the box
                if end - begin > 64:
                    keys = self.cell_key[begin:end]
                    inside = (keys[:, 0] >= i0) & (keys[:, 0] <= i1) & (keys[:, 1] >= j0) & (keys[:, 1] <= j1)
                    chosen = (np.flatnonzero(inside) + begin).tolist()
                else:
                    chosen = [
                        e for e in range(begin, end) if i0 <= self._keys[e][0] <= i1 and j0 <= self._keys[e][1] <= j1
                    ]
                for e in chosen:
                    found.update(items[self._starts[e] : self._starts[e + 1]])
                continue
            for j in range(j0, j1 + 1):
                for i in range(i0, i1 + 1):
                    e = cells.get((level, i, j))
                    if e is not None:
                        found.update(items[self._starts[e] : self._starts[e + 1]])
        return found

    # Python's views of the arrays (built on first use: the native checker needs none of them)
    @functools.cached_property
    def _levels(self) -> list[tuple]:
        return [
            (int(level), math.ldexp(self.cell, int(level)), *map(int, span), int(begin), int(end))
            for level, span, begin, end in zip(
                self.levels, self.level_range, self.level_cells[:-1], self.level_cells[1:], strict=True
            )
        ]

    @functools.cached_property
    def _cells(self) -> dict[tuple[int, int, int], int]:
        level_of = np.repeat(self.levels, np.diff(self.level_cells)).tolist()
        cells = self.cell_key[: len(level_of)]
        keys = zip(level_of, cells[:, 0].tolist(), cells[:, 1].tolist(), strict=True)
        return dict(zip(keys, range(len(level_of)), strict=True))

    @functools.cached_property
    def _keys(self) -> list[list[int]]:
        return self.cell_key.tolist()

    @functools.cached_property
    def _starts(self) -> list[int]:
        return self.cell_start.tolist()

    @functools.cached_property
    def _items(self) -> list[int]:
        return self.cell_items.tolist()


def _span(low: float, high: float, origin: float, cell: float, first: int, last: int) -> tuple[int, int] | None:
    """The first and last cell along one axis that [low, high] covers, clamped to [first, last] (as
    `plan_span` in C)."""
    a, b = (low - origin) / cell, (high - origin) / cell  # inf far away: clamped before floor
    if not (b >= first and a < last + 1):
        return None
    return math.floor(max(a, first)), math.floor(min(b, last))


def _buckets(level: np.ndarray, i: np.ndarray, j: np.ndarray, mask: int) -> np.ndarray:
    u = np.uint64
    h = level.astype(u) * u(_HASH[0]) + i.astype(u) * u(_HASH[1]) + j.astype(u) * u(_HASH[2])  # wraps, as in C
    return ((h ^ (h >> u(31))) & u(mask)).astype(np.int64)


def index(kinds: Sequence[str], data: Sequence[Sequence], reaches: Sequence[tuple[float, float, float]], radius: float):
    """The arrays and index of obstacles of `kinds` with `data` (as in a `[plan]` table: a polygon's
    data its corners) and bounding circles `reaches`, for a robot of `radius` (half of it: level 0's cells)."""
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
        one, two = np.zeros(1, np.int32), np.zeros(2, np.int64)
        return Obstacles(
            0, kind, offset, size, values, reach, np.zeros((1, 2), np.int64), (0.0, 0.0), 1.0,
            one, np.zeros((1, 4), np.int64), two, np.zeros((1, 2), np.int64), two, one, 0, two, one,
        )  # fmt: skip
    cx, cy, r = reach[:, 0], reach[:, 1], reach[:, 2]
    slack = _SLACK * (np.abs(cx) + np.abs(cy) + r + radius + 1.0)
    low_x, high_x, low_y, high_y = cx - r - slack, cx + r + slack, cy - r - slack, cy + r + slack
    x0, y0 = float(low_x.min()), float(low_y.min())
    spread = max(float(high_x.max()) - x0, float(high_y.max()) - y0, 1e-300)
    h = max(radius / 2, math.ldexp(spread, -SPAN_BITS), 1e-300)
    width = 2 * (r + slack)
    level = np.maximum(0, np.ceil(np.log2(width / h))).astype(np.int64)
    level += np.ldexp(h, level) < width  # log2's rounding: the cells at least as wide as the box
    side = np.ldexp(h, level)
    i0, i1 = np.floor((low_x - x0) / side).astype(np.int64), np.floor((high_x - x0) / side).astype(np.int64)
    j0, j1 = np.floor((low_y - y0) / side).astype(np.int64), np.floor((high_y - y0) / side).astype(np.int64)
    # one entry per (obstacle, cell it covers): 1 to 4 each (a few more only where rounding widens a box)
    count = (i1 - i0 + 1) * (j1 - j0 + 1)
    total = int(count.sum())
    owner = np.repeat(np.arange(n, dtype=np.int64), count)
    within = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(count) - count, count)
    wide = np.repeat(i1 - i0 + 1, count)
    entry_level = level[owner]
    entry_i = i0[owner] + within % wide
    entry_j = j0[owner] + within // wide
    order = np.lexsort((owner, entry_i, entry_j, entry_level))  # by level, row, column; index order within a cell
    entry_level, entry_i, entry_j, owner = entry_level[order], entry_i[order], entry_j[order], owner[order]
    new = np.ones(total, dtype=bool)
    new[1:] = (np.diff(entry_level) != 0) | (np.diff(entry_i) != 0) | (np.diff(entry_j) != 0)
    heads = np.flatnonzero(new)
    cell_start = np.append(heads, total).astype(np.int64)
    cell_level, cell_i, cell_j = entry_level[heads], entry_i[heads], entry_j[heads]
    levels, level_first = np.unique(cell_level, return_index=True)
    level_cells = np.append(level_first, len(heads)).astype(np.int64)
    level_range = np.array(
        [
            (cell_i[a:b].min(), cell_j[a:b].min(), cell_i[a:b].max(), cell_j[a:b].max())
            for a, b in itertools.pairwise(level_cells)
        ],
        dtype=np.int64,
    )
    buckets = 1 << max(0, (len(heads) - 1).bit_length())
    where = _buckets(cell_level, cell_i, cell_j, buckets - 1)
    bucket_cells = np.argsort(where, kind="stable").astype(np.int32)
    bucket_start = np.zeros(buckets + 1, dtype=np.int64)
    np.cumsum(np.bincount(where, minlength=buckets), out=bucket_start[1:])
    return Obstacles(
        n, kind, offset, size, values, reach, np.stack([i0, j0], axis=1), (x0, y0), h,
        levels.astype(np.int32), level_range, level_cells, np.stack([cell_i, cell_j], axis=1), cell_start,
        owner.astype(np.int32), buckets - 1, bucket_start, bucket_cells,
    )  # fmt: skip
