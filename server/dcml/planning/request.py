"""What a plan is asked, as plain data: the planner's options, the robot's discs (points and radius),
the goal region, the bounds of the configurations and actions, the obstacles and the extra
constraints, all by the model's names. The scenario layer's reader of a `[plan]` table builds one
(`dcml.scenario.plan_table`); binding resolves its names against a model (`PlanningProblem`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TypedDict


class Defaults(TypedDict):
    planner: str
    time_limit: float  # seconds
    step: float  # seconds
    control_duration: tuple[int, int]  # in propagation steps
    robot_radius: float
    tolerance: float
    heading_tolerance: float  # radians


#: The defaults of what a plan is asked.
DEFAULTS: Defaults = {
    "planner": "kpiece",
    "time_limit": 5.0,
    "step": 0.1,
    "control_duration": (1, 10),
    "robot_radius": 0.0,
    "tolerance": 0.1,
    "heading_tolerance": 0.3,
}


@dataclass(frozen=True)
class Obstacle:
    """A shape in the plane: ("circle", (cx, cy, r)), ("box", (x0, y0, x1, y1)) or ("polygon", ((x, y), …))."""

    kind: str
    data: tuple
    key: str  # where it was written, e.g. plan.obstacles[1]


@dataclass(frozen=True)
class Constraint:
    text: str  # a DCML expression of the configurations and the parameters
    low: float  # -inf when no min
    high: float  # +inf when no max
    key: str


@dataclass(frozen=True)
class PlanRequest:
    """What a plan is asked, by the names of a model (defaults filled in), not yet checked against one:
    the planner's options, the robot's discs, the goal region, the bounds, obstacles and constraints."""

    planner: str = DEFAULTS["planner"]
    time_limit: float = DEFAULTS["time_limit"]
    step: float = DEFAULTS["step"]
    control_duration: tuple[int, int] = DEFAULTS["control_duration"]  # in propagation steps
    goal_bias: float | None = None
    seed: int | None = None
    robot_radius: float = DEFAULTS["robot_radius"]
    robot_points: tuple[tuple[str, str], ...] | None = None  # None: the plot's x and y
    goal: dict[str, float] = field(default_factory=dict)  # configuration → value
    tolerance: float = DEFAULTS["tolerance"]
    heading_tolerance: float = DEFAULTS["heading_tolerance"]
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    actions: dict[str, tuple[float, float]] = field(default_factory=dict)
    obstacles: tuple[Obstacle, ...] = ()
    constraints: tuple[Constraint, ...] = ()
