"""The robot's parts in the plane — its discs (`robot_points`, `robot_radius`) and its bodies (a box,
polygon or circle in its own frame, placed by the pose expressions of `[[plan.bodies]]`) — and the
rule that the motion between two checked configurations cannot clip an obstacle.

**The clearance rule.** Between two allowed configurations a and b (consecutive substeps of a
planner's step, or consecutive samples of the check), a part's points move at most

    D = |Δorigin| + R · |Δheading|

(R: the part's farthest point from its frame's origin; a disc: its centre, R = 0; Δheading the
turn the short way round, at most π). *The rule assumes that at a fraction s of the interval every
point is within s·D of where it was and (1 - s)·D of where it will be*: exactly so when the origin
moves along the straight line and the heading turns at steady rates (|Δp| ≤ |ΔO| + |q|·|Δh| for a
point q of the body, as |R(h1) - R(h0)| = 2|sin(Δh/2)| ≤ |Δh|), and nearly so for an RK4 substep
short against the motion's curvature. The motion is clear when, for every part, its clearances at
both ends (its least distance to an obstacle or to the workspace's sides, less the margin) add up
to more than D: at any fraction s the part is then at least max(c_a - s·D, c_b - (1 - s)·D) > 0
from everything. A substep that fails the rule is integrated again in 2, 4, … 64 pieces (each piece
allowed and clear, its end then the finer integration's); when none clears, it is refused. The C
checker (`validity.c`: `plan_swept`, `plan_substep`) and the Python propagator apply the same rule
in the same order; the independent check applies it between its samples of the re-simulated motion
(simulating an interval again at 64 points where the rule does not clear it). Bounds and constraints
are judged at the checked configurations only.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from . import geometry
from .request import Body

if TYPE_CHECKING:
    from .planning_problem import Configuration, PlanningProblem

#: A substep the rule does not clear is integrated again in up to 2**SPLITS pieces (PLAN_SPLITS in C).
SPLITS = 6


@dataclass(frozen=True)
class BoundBody:
    """A body with its pose's expressions checked against the model: `pose(y)` → (x, y, heading)."""

    body: Body
    texts: tuple[str, str, str]  # x, y and heading as DCML expressions (the defaults filled in)
    pose: Callable[[Configuration], tuple[float, float, float]]

    @property
    def kind(self) -> str:
        """ "circle", or "polygon" (a box as its four corners)."""
        return "circle" if self.body.kind == "circle" else "polygon"

    @property
    def data(self) -> tuple:
        """The shape in its frame: (cx, cy, r), or the corners."""
        body = self.body
        return tuple(body.data) if body.kind == "circle" else tuple(geometry.corners(body.kind, body.data))

    @property
    def circle(self) -> tuple[float, float, float]:
        """Its bounding circle in its frame."""
        return geometry.bounding_circle(self.body.kind, self.body.data)

    @property
    def reach(self) -> float:
        """R: its farthest point from its frame's origin."""
        return geometry.reach(self.body.kind, self.body.data)


def placed(body: BoundBody, pose: tuple[float, float, float]) -> tuple[str, tuple, tuple[float, float, float]]:
    """(kind, shape in the plane, bounding circle in the plane) of `body` at `pose`."""
    x, y, heading = pose
    kind, shape = geometry.place(body.body.kind, body.body.data, x, y, heading)
    cx, cy, r = body.circle
    c, s = math.cos(heading), math.sin(heading)
    return kind, shape, (x + (c * cx - s * cy), y + (s * cx + c * cy), r)


def poses(problem: PlanningProblem, y: Configuration) -> list[tuple[float, float, float]]:
    return [b.pose(y) for b in problem.bodies]


def parts_moved(problem: PlanningProblem, a: Configuration, b: Configuration, pa: list, pb: list) -> list[float]:
    """D of each part (discs first, then bodies) from a to b."""
    moved = [math.hypot(b[ix] - a[ix], b[iy] - a[iy]) for ix, iy in problem.points]
    for body, (xa, ya, ha), (xb, yb, hb) in zip(problem.bodies, pa, pb, strict=True):
        turn = math.remainder(hb - ha, math.tau)
        moved.append(math.hypot(xb - xa, yb - ya) + body.reach * abs(turn))
    return moved


def clearance(problem: PlanningProblem, y: Configuration, pose: list, k: int, margin: float, cap: float) -> float:
    """Part k's least distance to an obstacle or the workspace's sides, less the margin, up to `cap`
    (as `plan_clearance` in C)."""
    table, points = problem.table, problem.points
    shapes, reaches = table.obstacles, problem.reaches_of
    if k < len(points):
        ix, iy = points[k]
        px, py = y[ix], y[iy]
        r = table.robot_radius + margin
        kind, shape, (qx, qy, qr) = "circle", (px, py, table.robot_radius), (px, py, r + cap)
    else:
        kind, shape, (qx, qy, qr) = placed(problem.bodies[k - len(points)], pose[k - len(points)])
        qr += margin + cap
    least = cap
    if problem.workspace is not None:
        least = min(least, geometry.inside_box(kind, shape, problem.workspace) - margin)
    if not shapes or not least > 0:
        return least
    for j in problem.obstacle_index.near([(qx, qy)], qr):
        cx, cy, reach = reaches[j]
        dx, dy, far = qx - cx, qy - cy, reach + qr
        if not dx * dx + dy * dy <= far * far:
            continue
        obstacle = shapes[j]
        if k < len(points):
            distance = geometry.distance(obstacle.kind, obstacle.data, shape[0], shape[1]) - r
        else:
            distance = geometry.shapes(kind, shape, obstacle.kind, obstacle.data) - margin
        least = min(least, distance)
        if least <= 0:
            break
    return least


def swept(problem: PlanningProblem, a: Configuration, b: Configuration, margin: float = 0.0) -> bool:
    """Whether the motion from the allowed a to the allowed b is clear by the clearance rule."""
    pa, pb = poses(problem, a), poses(problem, b)
    for k, moved in enumerate(parts_moved(problem, a, b, pa, pb)):
        if moved == 0.0:
            continue
        ca = clearance(problem, a, pa, k, margin, moved)
        if ca >= moved:
            continue
        cb = clearance(problem, b, pb, k, margin, moved)
        if not ca + cb > moved:
            return False
    return True


def judged(problem: PlanningProblem) -> bool:
    """Whether the motion between checks is judged (there is something to clip)."""
    return bool(problem.table.obstacles) or problem.workspace is not None


def substep(
    problem: PlanningProblem,
    start: list[float],
    step: Callable[[list[float], float], list[float]],
    h: float,
    margin: float,
) -> tuple[list[float], bool]:
    """One substep of `h` from `start` by `step(y, h)`: (its end, allowed) — integrated again in 2, 4,
    … 2**SPLITS pieces until every piece is allowed and clear (as `plan_substep` in C)."""
    end = step(start, h)
    if problem.valid(end, margin) is not None:
        return end, False
    if not judged(problem) or swept(problem, start, end, margin):
        return end, True
    for level in range(1, SPLITS + 1):
        pieces = 1 << level
        y, clear = start, True
        for _ in range(pieces):
            nxt = step(y, h / pieces)
            if problem.valid(nxt, margin) is not None or not swept(problem, y, nxt, margin):
                clear = False
                break
            y = nxt
        if clear:
            return y, True
    return end, False


def drawing(problem: PlanningProblem, full: list) -> dict:
    """What the plot needs of the bodies and the workspace, as plain data: each body's shape (in its
    frame) and its pose at every state of the path."""
    bodies = [
        {"key": b.body.key, "kind": b.body.kind, "data": b.body.data, "poses": [list(b.pose(y)) for y in full]}
        for b in problem.bodies
    ]
    return {"bodies": bodies, "workspace": problem.workspace}
