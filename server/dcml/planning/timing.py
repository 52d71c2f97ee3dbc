"""When a plan's propagation steps fall: each control (action values, duration) is propagated in
`pieces(duration, step)` equal steps of at most `step`. A planner's controls last whole numbers of
steps (times k·step, as ever); an optimized plan's last T/N each, any duration, so its steps are
shorter than `step` (and its times sums of durations)."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

#: A duration this close (relative) to a whole number of steps is that many steps.
_WHOLE = 1e-9


def whole(duration: float, step: float) -> bool:
    k = duration / step
    return abs(k - round(k)) <= _WHOLE * max(1.0, k)


def pieces(duration: float, step: float) -> int:
    """The propagation steps of a control: its whole number of steps, else enough of at most `step`."""
    k = duration / step
    return max(1, round(k) if whole(duration, step) else math.ceil(k))


def all_whole(controls: Sequence[tuple[object, float]], step: float) -> bool:
    return all(whole(d, step) for _, d in controls)


def ends(controls: Sequence[tuple[object, float]], step: float) -> list[float]:
    """The time each control ends: k·step for a plan of whole steps (the planner's), else the sums
    of the durations."""
    found, steps, t = [], 0, 0.0
    exact = all_whole(controls, step)
    for _, duration in controls:
        if exact:
            steps += pieces(duration, step)
            found.append(steps * step)
        else:
            t += duration
            found.append(t)
    return found


def step_times(controls: Sequence[tuple[object, float]], step: float) -> list[float]:
    """The time of every propagation step, the start's (0) included."""
    if all_whole(controls, step):
        return [k * step for k in range(sum(pieces(d, step) for _, d in controls) + 1)]
    times, start = [0.0], 0.0
    for end, (_, duration) in zip(ends(controls, step), controls, strict=True):
        k = pieces(duration, step)
        times += [start + (end - start) * j / k for j in range(1, k)] + [end]
        start = end
    return times


def sample_times(controls: Sequence[tuple[object, float]], step: float, substeps: int) -> list[float]:
    """`substeps` points per propagation step (its start included, the plan's end last): where the
    independent check judges the motion. Point k·substeps is the k-th propagation step's time."""
    if all_whole(controls, step):
        total = sum(pieces(d, step) for _, d in controls)
        t_end = total * step
        return [min(t_end, k * step / substeps) for k in range(total * substeps + 1)]
    times = step_times(controls, step)
    found = [a + (b - a) * j / substeps for a, b in itertools.pairwise(times) for j in range(substeps)]
    return [*found, times[-1]]
