"""A planning problem: a model with its `[plan]` table bound (`dcml.scenario.plan_binding.bind_plan` makes
one), every name resolved to an index, every bound finite.

`PlanningProblem.valid` and `PlanningProblem.goal_distance` judge a full configuration (algebraic ones included);
the OMPL validity checker and goal, and the independent check afterwards, all use these two.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, TypeAlias

from ..language.model import Model
from . import footprint, geometry, obstacles
from .request import Constraint, PlanRequest

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from ..simulation.exprs import Slot

#: A full configuration, every configuration's value in the model's order (a list from OMPL, a row
#: of an array from the check).
Configuration: TypeAlias = "Sequence[float] | NDArray[np.float64]"


#: States the model's top rates are sampled at (`PlanningProblem.top_rates`, the distance weights' scale).
RATE_SAMPLES = 4096


@dataclass(frozen=True)
class PlanningProblem:
    model: Model
    #: what the plan is asked, by names (the scenario layer reads it from a `[plan]` table)
    table: PlanRequest
    params: dict[str, float]
    config_names: tuple[str, ...]
    action_names: tuple[str, ...]
    differential: tuple[int, ...]  # indices (into every configuration) of the state space's dimensions
    periodic: tuple[bool, ...]  # per configuration
    start: tuple[float, ...]  # every configuration
    state_bounds: tuple[tuple[float, float], ...]  # per differential configuration
    checked_bounds: tuple[tuple[int, float, float], ...]  # (index, low, high) checked by validity: algebraic ones
    control_bounds: tuple[tuple[float, float], ...]  # per action
    goal: tuple[tuple[int, float], ...]  # (index, value)
    points: tuple[tuple[int, int], ...]  # (x, y) indices of the robot's discs
    plane: tuple[int, int] | None  # the plot's x and y
    heading: int | None  # the plot's heading
    constraints: tuple[tuple[Constraint, Callable[[Configuration], float]], ...]  # (constraint, its value at y)
    bodies: tuple[footprint.BoundBody, ...] = ()  # the robot's bodies, placed by their poses
    workspace: tuple[float, float, float, float] | None = None  # (x0, y0, x1, y1): every disc and body inside
    goal_tolerances: tuple[tuple[int, float], ...] = ()  # (index, its own tolerance) of goal configurations
    weights: tuple[tuple[int, float], ...] = ()  # (index, distance weight) given (see `distance_weights`)

    def valid(self, y: Configuration, margin: float = 0.0) -> str | None:
        """None when the full configuration `y` is allowed (with `margin` to spare), else why not."""
        return self.outside(y, margin) or self.collision(y, margin) or self.broken(y, margin)

    def outside(self, y: Configuration, margin: float = 0.0) -> str | None:
        """Which algebraic configuration is outside its bounds, or which part of the robot leaves the
        workspace (every point of it inside, `margin` to spare), if one does."""
        for i, low, high in self.checked_bounds:
            if not low + margin <= y[i] <= high - margin:
                return f"{self.config_names[i]} = {y[i]:.4g} is outside [{low:g}, {high:g}]"
        poses = footprint.poses(self, y)
        for pose, body in zip(poses, self.bodies, strict=True):
            if not all(map(math.isfinite, pose)):
                return f"{body.body.key} is placed at {pose}, not a finite pose"
        if self.workspace is None:
            return None
        where = f"outside the workspace {list(self.workspace)}"
        for ix, iy in self.points:
            if not geometry.inside_box("circle", (y[ix], y[iy], self.table.robot_radius), self.workspace) >= margin:
                return f"the disc at ({self.config_names[ix]}, {self.config_names[iy]}) reaches {where}"
        for pose, body in zip(poses, self.bodies, strict=True):
            kind, shape, _ = footprint.placed(body, pose)
            if not geometry.inside_box(kind, shape, self.workspace) >= margin:
                return f"{body.body.key} reaches {where}"
        return None

    def collision(self, y: Configuration, margin: float = 0.0) -> str | None:
        """Which obstacle a disc or a body of the robot touches (a disc's radius included; touching
        counts), if one does."""
        return self._disc_collision(y, margin) or self._body_collision(y, margin)

    def _body_collision(self, y: Configuration, margin: float) -> str | None:
        shapes, reaches = self.table.obstacles, self.reaches_of
        if not shapes:
            return None
        for body in self.bodies:
            kind, shape, (qx, qy, qr) = footprint.placed(body, body.pose(y))
            qr += margin
            for k in self.obstacle_index.near([(qx, qy)], qr):
                cx, cy, reach = reaches[k]
                dx, dy, far = qx - cx, qy - cy, reach + qr
                if not dx * dx + dy * dy <= far * far:
                    continue
                obstacle = shapes[k]
                if geometry.shapes(kind, shape, obstacle.kind, obstacle.data) <= margin:
                    return f"{body.body.key} touches {obstacle.key}"
        return None

    def _disc_collision(self, y: Configuration, margin: float) -> str | None:
        radius = self.table.robot_radius + margin
        shapes, reaches = self.table.obstacles, self.reaches_of
        for k in self.obstacle_index.near(((y[ix], y[iy]) for ix, iy in self.points), radius):  # the grid's
            obstacle, (cx, cy, reach) = shapes[k], reaches[k]
            for ix, iy in self.points:
                px, py = y[ix], y[iy]
                dx, dy, far = px - cx, py - cy, reach + radius  # products: inf, never OverflowError
                if dx * dx + dy * dy > far * far:
                    continue
                if geometry.distance(obstacle.kind, obstacle.data, px, py) <= radius:
                    return f"({self.config_names[ix]}, {self.config_names[iy]}) touches {obstacle.key}"
        return None

    def broken(self, y: Configuration, margin: float = 0.0) -> str | None:
        """Which extra constraint `y` breaks, if one."""
        for constraint, value in self.constraints:
            v = value(y)
            if not constraint.low + margin <= v <= constraint.high - margin:
                bounds = f"[{constraint.low:g}, {constraint.high:g}]"
                return f"{constraint.key} ({constraint.text} = {v:.4g}) is outside {bounds}"
        return None

    @functools.cached_property
    def reaches_of(self) -> tuple[tuple[float, float, float], ...]:
        """Each obstacle's bounding circle (the quick test before the exact distance)."""
        return tuple(geometry.bounding_circle(o.kind, o.data) for o in self.table.obstacles)

    @functools.cached_property
    def obstacle_index(self) -> obstacles.Obstacles:
        """The obstacles as arrays, with a grid over their bounding circles (the native checker's
        data, and where `collision` looks for the obstacles near a point)."""
        table = self.table
        kinds, data = [o.kind for o in table.obstacles], [o.data for o in table.obstacles]
        reach = max([table.robot_radius, *(b.circle[2] for b in self.bodies)])  # the largest query's
        return obstacles.index(kinds, data, self.reaches_of, reach)

    @functools.cached_property
    def periods(self) -> tuple[float | None, ...]:
        """Each configuration's period (its range's width) when periodic, else None."""
        bounds = self.model.config_bounds
        return tuple(bounds[i][1] - bounds[i][0] if p else None for i, p in enumerate(self.periodic))

    def difference(self, i: int, a: float, b: float) -> float:
        """b - a for configuration i; for a periodic one, the shortest way round (a step across its
        seam is a small move, not a jump by the period)."""
        period = self.periods[i]
        return b - a if period is None else math.remainder(b - a, period)

    @functools.cached_property
    def goal_terms(self) -> tuple[tuple[tuple[int, float], ...], tuple[tuple[int, float, float], ...]]:
        """The goal's (index, value) in the ball of `tolerance`, and (index, value, tolerance / its own
        bound) of the others: those with a tolerance of their own, and angles within `heading_tolerance`."""
        own = dict(self.goal_tolerances)
        tolerance, heading = self.table.tolerance, self.table.heading_tolerance
        ball, scaled = [], []
        for i, value in self.goal:
            if i in own:
                scaled.append((i, value, tolerance / own[i]))
            elif self.periodic[i]:
                scaled.append((i, value, tolerance / heading))
            else:
                ball.append((i, value))
        return tuple(ball), tuple(scaled)

    @functools.cached_property
    def circular(self) -> tuple[bool, ...]:
        """Per differential configuration, whether the planner's state space holds it as a circle (SO(2)):
        periodic, and its planning bounds no narrower than its period (narrower ones make it an interval)."""
        periods = self.periods
        return tuple(
            periods[i] is not None and high - low >= periods[i]  # type: ignore[operator]
            for i, (low, high) in zip(self.differential, self.state_bounds, strict=True)
        )

    @functools.cached_property
    def distance_weights(self) -> tuple[float, ...]:
        """Per differential configuration, its weight in the planner's distance: as given, else the time
        its change takes, in metres. A coordinate of the robot in the plane (its points', the plot's)
        weighs 1, so the plane's distances stay as they are; any other configuration V / r, r its top
        rate (`top_rates`) and V the plane's top speed (the fastest of those coordinates' rates): a
        change weighs as far as the robot can drive in the time the change takes at the least, so a
        heading weighs v_max / ω_max per radian and a speed v_max / a_max per m/s. Where a rate is
        unknown (no plane coordinate among the differential ones, a rate of 0) the span rule: L / its
        span, L the largest span of the plane's coordinates (1 without them), a circle's span its period.
        (The span rule weighed a second-order unicycle's speeds 7 per m/s in a 7 m workspace: RRT's
        nearest neighbours were chosen by speed, and no seed's tree got round a bug trap's wall in
        10 s; 1/span for every configuration, which distorts the plane, made RRT solve BART in none of
        3 to 5 seeds.)"""
        given = dict(self.weights)
        spans = [
            self.periods[i] if circle else high - low  # type: ignore[operator]
            for i, circle, (low, high) in zip(self.differential, self.circular, self.state_bounds, strict=True)
        ]
        position = {i for pair in (*self.points, self.plane) if pair is not None for i in pair}
        reach = max((s for i, s in zip(self.differential, spans, strict=True) if i in position), default=1.0)
        rates = self.top_rates
        speed = max((r for i, r in zip(self.differential, rates, strict=True) if i in position), default=0.0)

        def default(i: int, span: float, rate: float) -> float:
            if i in position:
                return 1.0
            return speed / rate if speed > 0 and rate > 0 else reach / span

        return tuple(
            given.get(i) or default(i, span, rate)
            for i, span, rate in zip(self.differential, spans, rates, strict=True)
        )

    @functools.cached_property
    def top_rates(self) -> tuple[float, ...]:
        """Per differential configuration, the largest |d/dt| the model gives it over RATE_SAMPLES states
        drawn (seeded) within the planning bounds — algebraic configurations computed — and actions at
        the corners of their limits or drawn within them; 0 where no finite rate is found."""
        import random

        import numpy as np

        from ..simulation import cache

        nd = len(self.differential)
        try:
            numeric = cache.of(self.model).numeric(self.model, self.params)
        except (ValueError, ArithmeticError):
            return (0.0,) * nd
        rng = random.Random(0)
        x = np.zeros((RATE_SAMPLES, numeric.n))
        for k, i in enumerate(self.differential):
            low, high = self.state_bounds[k]
            x[:, i] = [rng.uniform(low, high) for _ in range(RATE_SAMPLES)]
        limits = self.control_bounds
        u = np.zeros((RATE_SAMPLES, numeric.m))
        for j, (low, high) in enumerate(limits):
            u[:, j] = [rng.choice((low, high)) if rng.random() < 0.5 else rng.uniform(low, high) for _ in x]
        with np.errstate(all="ignore"):
            try:
                f = numeric.f(numeric.project(x, u[0] if numeric.m else None), u)
            except (ValueError, ArithmeticError):
                return (0.0,) * nd
            rates = np.abs(f[:, list(self.differential)])
            rates[~np.isfinite(rates)] = 0.0
        return tuple(float(r) for r in rates.max(axis=0)) if len(rates) else (0.0,) * nd

    def distance(self, a: Sequence[float], b: Sequence[float]) -> float:
        """The planners' distance between two differential states (both engines use this one rule:
        OMPL's compound distance over the wheel's layout, written out in the C++ engine): the weighted
        Euclidean distance over the intervals, sqrt(Σ (w_k Δ_k)²), plus Σ w_k |Δ_k| over the circles
        (each difference the short way round). The Python reference the engines are tested against."""
        plain, angles = 0.0, 0.0
        for k, (i, circle, w) in enumerate(zip(self.differential, self.circular, self.distance_weights, strict=True)):
            if circle:
                angles += w * abs(self.difference(i, a[k], b[k]))
            else:
                plain += (w * (b[k] - a[k])) ** 2
        return math.sqrt(plain) + angles

    def goal_distance(self, y: Configuration) -> float:
        """Distance to the goal region's centre, scaled so that the region is `distance ≤ tolerance`:
        the Euclidean distance over the goal's plain configurations without a tolerance of their own,
        or each other configuration's difference scaled by tolerance / its own tolerance (angles without
        one: tolerance / heading_tolerance), whichever is largest."""
        ball, scaled = self.goal_terms
        plain = 0.0
        for i, value in ball:
            d = y[i] - value
            plain += d * d  # inf for a state far away, never OverflowError
        worst = math.sqrt(plain)
        for i, value, scale in scaled:
            d = abs(self.difference(i, value, y[i])) * scale
            if d > worst or math.isnan(d):  # a NaN, once there, stays: no number reaches the goal
                worst = d
        return worst

    def reaches(self, y: Configuration) -> bool:
        return self.goal_distance(y) <= self.table.tolerance


def resolver(names: tuple[str, ...], params: dict[str, float]) -> Callable[[str], Slot]:
    """Where a constraint's names are: a configuration in `y`, a parameter's or a constant's value."""
    from ..language.builtins import CONSTANTS

    def resolve(name: str) -> Slot:
        if name in names:
            return ("y", names.index(name))
        if name in params:
            return ("value", params[name])
        return ("value", CONSTANTS[name].value)

    return resolve
