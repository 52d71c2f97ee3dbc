"""What a plan is asked, as plain data: the planner's options, the robot's discs (points and radius)
and bodies (shapes placed by expressions), the workspace, the goal region, the distance weights, the
bounds of the configurations and actions, the obstacles and the extra constraints, the objective
and the optimization's options, all by the model's names. The scenario layer's reader of a `[plan]` table builds one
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


#: What a plan's cost may weigh.
OBJECTIVES = ("time", "length", "effort")
#: Who plans: OMPL's C++ ("cpp", the system's libompl), or the Python wheel with a native (C) or a
#: Python propagator; "auto": cpp when its headers and a C++ compiler work, else native, else python.
PLAN_ENGINES = ("auto", "cpp", "native", "python")

#: The defaults of what a plan is asked.
DEFAULTS: Defaults = {
    # chosen on the planning benchmark (bench/README.md, "Syclop"); where it cannot plan, FALLBACK_PLANNER
    "planner": "syclop-rrt",
    "time_limit": 5.0,
    "step": 0.1,
    "control_duration": (1, 10),
    "robot_radius": 0.0,
    "tolerance": 0.1,
    "heading_tolerance": 0.3,
}
#: The default where DEFAULTS["planner"] cannot plan: on the Python wheel, for a goal OMPL cannot sample
#: or a robot without x and y among the state's configurations (Syclop), and with a goal bias (Syclop has none).
FALLBACK_PLANNER = "rrt"


@dataclass(frozen=True)
class Obstacle:
    """A shape in the plane: ("circle", (cx, cy, r)), ("box", (x0, y0, x1, y1)) or ("polygon", ((x, y), …))."""

    kind: str
    data: tuple
    key: str  # where it was written, e.g. plan.obstacles[1]


@dataclass(frozen=True)
class Body:
    """A rigid part of the robot: a shape in its own frame (x forward, y left; the same data as an
    `Obstacle`'s: ("box", (x0, y0, x1, y1)), ("polygon", ((x, y), …)) or ("circle", (cx, cy, r))),
    placed in the plane at (`x`, `y`) turned by `heading`, three DCML expressions of the
    configurations and parameters (None: the plot's x, y and heading; no heading: 0)."""

    kind: str
    data: tuple
    x: str | None
    y: str | None
    heading: str | None
    key: str  # where it was written, e.g. plan.bodies[0]


@dataclass(frozen=True)
class Constraint:
    text: str  # a DCML expression of the configurations and the parameters
    low: float  # -inf when no min
    high: float  # +inf when no max
    key: str


@dataclass(frozen=True)
class PlanRequest:
    """What a plan is asked, by the names of a model (defaults filled in), not yet checked against one:
    the planner's options, the robot's discs and bodies, the goal region, the bounds, obstacles and
    constraints, the objective.

    The robot is its bodies and its discs: without `bodies`, a disc of `robot_radius` at each of
    `robot_points` (None: the plot's x and y); with `bodies`, those and the discs of `robot_points`
    only when it is given. The goal region: the Euclidean ball of radius `tolerance` over the goal's
    configurations without a tolerance of their own (its periodic ones within `heading_tolerance`),
    and each configuration of `goal_tolerances` within its own."""

    planner: str | None = None  # None: the default (DEFAULTS["planner"] where it plans, else FALLBACK_PLANNER)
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
    bodies: tuple[Body, ...] = ()
    workspace: tuple[float, float, float, float] | None = None  # (x0, y0, x1, y1): every body stays inside
    goal_tolerances: dict[str, float] = field(default_factory=dict)  # configuration → its own tolerance
    weights: dict[str, float] = field(default_factory=dict)  # configuration → distance weight (default: 1/span)
    #: term → weight, terms of OBJECTIVES: the cost the pipeline lowers (time: duration [s], length:
    #: of the path in the plane, effort: the integral of the actions' squares)
    objective: dict[str, float] = field(default_factory=lambda: {"time": 1.0})
    optimize: bool = True  # shortcut and optimize the first solution (the anytime pipeline)
    action_rates: dict[str, float] = field(default_factory=dict)  # action → max |du/dt| (optimized plans)
    engine: str = "auto"  # one of PLAN_ENGINES
