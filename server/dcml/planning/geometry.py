"""Obstacles in the plane: the distance from a point to each shape (negative inside), so a disc of
the robot's radius is clear of a shape when the distance is larger than the radius."""

from __future__ import annotations

import math
from collections.abc import Sequence


def bounding_circle(kind: str, data: Sequence) -> tuple[float, float, float]:
    """(cx, cy, r) of a circle around the shape: a point farther than r + clearance from its centre
    is clear of the shape, without computing the exact distance."""
    if kind == "circle":
        return tuple(data)  # type: ignore[return-value]
    corners = [(data[0], data[1]), (data[2], data[3])] if kind == "box" else list(data)
    xs, ys = [c[0] for c in corners], [c[1] for c in corners]
    cx, cy = (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2
    return cx, cy, max(math.hypot(px - cx, py - cy) for px, py in corners)


def distance(kind: str, data: Sequence, x: float, y: float) -> float:
    """Signed distance from (x, y) to the shape's boundary: negative inside, positive outside."""
    if kind == "circle":
        cx, cy, r = data
        return math.hypot(x - cx, y - cy) - r
    if kind == "box":
        x0, y0, x1, y1 = data
        dx, dy = max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)
        if dx == 0.0 and dy == 0.0:
            return -min(x - x0, x1 - x, y - y0, y1 - y)
        return math.hypot(dx, dy)
    return _polygon(data, x, y)


def _polygon(corners: Sequence[Sequence[float]], x: float, y: float) -> float:
    inside = False
    nearest = math.inf
    n = len(corners)
    for i in range(n):
        (ax, ay), (bx, by) = corners[i], corners[(i + 1) % n]
        if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
            inside = not inside
        ex, ey = bx - ax, by - ay
        length2 = ex * ex + ey * ey
        s = 0.0 if length2 == 0 else min(1.0, max(0.0, ((x - ax) * ex + (y - ay) * ey) / length2))
        nearest = min(nearest, math.hypot(x - ax - s * ex, y - ay - s * ey))
    return -nearest if inside else nearest


def outline(kind: str, data: Sequence, clearance: float = 0.0, samples: int = 96) -> list[tuple[float, float]]:
    """Points around the shape grown by `clearance` (for drawing): a closed outline."""
    if kind == "circle":
        cx, cy, r = data
        r += clearance
        return [(cx + r * math.cos(a), cy + r * math.sin(a)) for a in _angles(samples)]
    corners = (
        [(data[0], data[1]), (data[2], data[1]), (data[2], data[3]), (data[0], data[3])] if kind == "box" else data
    )
    if clearance == 0:
        return [tuple(c) for c in corners]
    points = []
    n = len(corners)
    clockwise = (
        sum((corners[i][0] * corners[(i + 1) % n][1] - corners[(i + 1) % n][0] * corners[i][1]) for i in range(n)) < 0
    )
    for i in range(n):  # each corner rounded by an arc between its two edges' normals
        (px, py), (cx, cy), (nx, ny) = corners[i - 1], corners[i], corners[(i + 1) % n]
        a0 = math.atan2(cy - py, cx - px) - math.pi / 2
        a1 = math.atan2(ny - cy, nx - cx) - math.pi / 2
        if clockwise:
            a0, a1 = a0 + math.pi, a1 + math.pi
        sweep = math.remainder(a1 - a0, 2 * math.pi)
        steps = max(1, int(abs(sweep) / (2 * math.pi) * samples))
        points += [
            (cx + clearance * math.cos(a0 + sweep * k / steps), cy + clearance * math.sin(a0 + sweep * k / steps))
            for k in range(steps + 1)
        ]
    return points


def _angles(samples: int) -> list[float]:
    return [2 * math.pi * k / samples for k in range(samples + 1)]


# Shapes against shapes: a robot's body (a polygon, or a circle, placed in the plane) against an obstacle.
# The C checker (validity.c: plan_segment, plan_shapes, …) does the same operations in the same order.


def corners(kind: str, data: Sequence) -> list[tuple[float, float]]:
    """A box's or polygon's corners (a box's counter-clockwise from (x0, y0))."""
    if kind == "box":
        x0, y0, x1, y1 = data
        return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]
    return [(float(x), float(y)) for x, y in data]


def _segment(ax: float, ay: float, bx: float, by: float, x: float, y: float) -> float:
    """Distance from (x, y) to the segment a–b (as `_polygon`'s nearest)."""
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    s = 0.0 if length2 == 0 else min(1.0, max(0.0, ((x - ax) * ex + (y - ay) * ey) / length2))
    return math.hypot(x - ax - s * ex, y - ay - s * ey)


def _cross(ax: float, ay: float, bx: float, by: float, cx: float, cy: float) -> float:
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


def _segments(a: tuple, b: tuple, c: tuple, d: tuple) -> float:
    """Distance between the segments a–b and c–d: 0 when they cross."""
    d1, d2 = _cross(*a, *b, *c), _cross(*a, *b, *d)
    d3, d4 = _cross(*c, *d, *a), _cross(*c, *d, *b)
    if ((d1 > 0 and d2 < 0) or (d1 < 0 and d2 > 0)) and ((d3 > 0 and d4 < 0) or (d3 < 0 and d4 > 0)):
        return 0.0
    return min(_segment(*c, *d, *a), _segment(*c, *d, *b), _segment(*a, *b, *c), _segment(*a, *b, *d))


def _inside(points: Sequence[tuple[float, float]], x: float, y: float) -> bool:
    inside = False
    n = len(points)
    for i in range(n):
        (ax, ay), (bx, by) = points[i], points[(i + 1) % n]
        if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
            inside = not inside
    return inside


def polygons(a: Sequence[tuple[float, float]], b: Sequence[tuple[float, float]]) -> float:
    """Distance between two polygons (convex or not): the nearest two edges' distance, and 0 when
    edges cross or one polygon holds the other (its boundary meets none of the other's edges: one
    corner inside tells)."""
    nearest = math.inf
    n, m = len(a), len(b)
    for i in range(n):
        p, q = a[i], a[(i + 1) % n]
        for j in range(m):
            nearest = min(nearest, _segments(p, q, b[j], b[(j + 1) % m]))
            if nearest == 0.0:
                return 0.0
    if _inside(b, *a[0]) or _inside(a, *b[0]):
        return 0.0
    return nearest


def shapes(body_kind: str, body: Sequence, kind: str, data: Sequence) -> float:
    """Distance from a placed body (("polygon", corners) or ("circle", (cx, cy, r))) to an obstacle:
    ≤ 0 when they touch or overlap (negative for a circle by as much as it reaches in)."""
    if body_kind == "circle":
        cx, cy, r = body
        return distance(kind, data, cx, cy) - r
    if kind == "circle":
        cx, cy, r = data
        return _polygon(body, cx, cy) - r
    return polygons(body, corners(kind, data))


def place(kind: str, data: Sequence, x: float, y: float, heading: float) -> tuple[str, tuple]:
    """A body's shape (in its frame: a box, polygon or circle) turned by `heading` and moved to (x, y):
    ("polygon", corners) or ("circle", (cx, cy, r))."""
    c, s = math.cos(heading), math.sin(heading)
    if kind == "circle":
        qx, qy, r = data
        return "circle", (x + (c * qx - s * qy), y + (s * qx + c * qy), r)
    return "polygon", tuple((x + (c * qx - s * qy), y + (s * qx + c * qy)) for qx, qy in corners(kind, data))


def reach(kind: str, data: Sequence) -> float:
    """The largest distance of any point of a body (in its frame) from its frame's origin."""
    if kind == "circle":
        return math.hypot(data[0], data[1]) + data[2]
    return max(math.hypot(x, y) for x, y in corners(kind, data))


def inside_box(body_kind: str, body: Sequence, box: Sequence[float]) -> float:
    """How far a placed body keeps inside a box (x0, y0, x1, y1): the least distance from its points
    to the box's sides, negative when a point is outside."""
    x0, y0, x1, y1 = box
    if body_kind == "circle":
        cx, cy, r = body
        return min(cx - x0, x1 - cx, cy - y0, y1 - cy) - r
    return min(min(x - x0, x1 - x, y - y0, y1 - y) for x, y in body)
