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
