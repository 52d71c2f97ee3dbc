"""The cost of a plan, the one the anytime pipeline lowers (`[plan] objective`): a weighted sum of
its duration (`time`, s), the length of its path in the plane (`length`) and its control effort
(`effort`, the integral of the actions' squares, ∫‖u‖² dt). Pure functions of plain data: a plan is
its controls, (action values, duration [s]), and the path of every configuration at its steps."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence

#: (action values, duration [s]) of each piecewise-constant control
Controls = Sequence[tuple[Sequence[float], float]]


def duration(controls: Controls) -> float:
    return math.fsum(d for _, d in controls)


def effort(controls: Controls) -> float:
    """∫‖u‖² dt of piecewise-constant actions: exact, Σ ‖u_i‖² d_i."""
    return math.fsum(math.fsum(v * v for v in u) * d for u, d in controls)


def length(
    path: Sequence[Sequence[float]],
    plane: tuple[int, int] | None,
    difference: Callable[[int, float, float], float] = lambda i, a, b: b - a,
) -> float:
    """Along the path's steps in the plane (`plane`: the indices of x and y; nan without one);
    `difference(i, a, b)` is b - a for configuration i, the short way round for a periodic one, so
    that a step across its seam counts as the short move it is."""
    if plane is None:
        return math.nan
    ix, iy = plane
    steps = itertools.pairwise(path)
    return sum(math.hypot(difference(ix, a[ix], b[ix]), difference(iy, a[iy], b[iy])) for a, b in steps)


def terms(
    controls: Controls,
    path: Sequence[Sequence[float]],
    plane: tuple[int, int] | None,
    difference: Callable[[int, float, float], float] = lambda i, a, b: b - a,
) -> dict[str, float]:
    """Every term of the objective, by its name in `request.OBJECTIVES`."""
    return {"time": duration(controls), "length": length(path, plane, difference), "effort": effort(controls)}


def total(objective: Mapping[str, float], values: Mapping[str, float]) -> float:
    """Σ weight·term over the objective's terms of nonzero weight (a length without a plane is nan)."""
    return math.fsum(w * values[term] for term, w in objective.items() if w)


def cost(
    objective: Mapping[str, float],
    controls: Controls,
    path: Sequence[Sequence[float]],
    plane: tuple[int, int] | None,
    difference: Callable[[int, float, float], float] = lambda i, a, b: b - a,
) -> float:
    return total(objective, terms(controls, path, plane, difference))
