"""The standard kinodynamic problems of the planning benchmark (issue 22), one table: three robots
(a first-order unicycle, a second-order unicycle, a car with one trailer), each a 0.5 × 0.25 m box
(the trailer its own box), in three workspaces (a bug trap, a kink corridor 0.6 m wide, a
parallel-parking slot), plus BART's corridor (examples/bart-plan.toml, as shipped).

`write(folder, mode)` writes every model and scenario and returns {problem: scenario path}:

- mode "full": the scenario keys of issue 22 (`[[plan.bodies]]`, `workspace`, per-configuration goal
  tolerances): the boxes exactly, the trailer placed by expressions of the car's configurations.
- mode "discs": what today's planner reads: each box covered by two discs (centres a quarter of
  its length from each end, radius the half-diagonal of a half box, 0.177 m: reach 0.302 m for a
  0.25 m half-length), the disc centres algebraic configurations of a copy of the model (robot_points
  name configurations); the workspace's edges as four wall boxes; goal tolerances of their own
  folded into the one ball (`tolerance`: v and w are then held within it, not within 0.05).

Nothing else is a source of these problems: the files are generated.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BART = ROOT / "examples" / "bart-plan.toml"
MODES = ("full", "discs")

#: the robot's box: 0.5 m long, 0.25 m wide
LENGTH, WIDTH = 0.5, 0.25
#: two discs cover a box: centred a quarter length from each end, reaching every corner of its half
DISC_RADIUS = math.ceil(math.hypot(LENGTH / 4, WIDTH / 2) * 1e4) / 1e4
#: the goal: position within TOLERANCE, headings within HEADING_TOLERANCE, speeds within SPEED_TOLERANCE
TOLERANCE, HEADING_TOLERANCE, SPEED_TOLERANCE = 0.15, 0.3, 0.05
TIME_LIMIT, STEP, CONTROL_DURATION = 30, 0.1, (1, 10)
#: the car: wheelbase, hitch to trailer axle, the jackknife limit on the hitch angle [rad]
WHEELBASE, HITCH, JACKKNIFE = 0.3, 0.4, 1.0


@dataclass(frozen=True)
class Box:
    """A rigid part in its own frame (x forward) placed at x, y turned by heading (DCML expressions)."""

    box: tuple[float, float, float, float]
    x: str = "x"
    y: str = "y"
    heading: str = "theta"

    def corners(self, pose: dict[str, float]) -> list[tuple[float, float]]:
        """The box's corners in the plane at `pose` (configurations and parameters by name)."""
        scope = {"cos": math.cos, "sin": math.sin, **pose}
        px, py, heading = (eval(e, {"__builtins__": {}}, scope) for e in (self.x, self.y, self.heading))
        x0, y0, x1, y1 = self.box
        c, s = math.cos(heading), math.sin(heading)
        return [(px + c * u - s * v, py + s * u + c * v) for u, v in ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]

    def discs(self) -> list[tuple[str, str]]:
        """The two disc centres covering the box, as expressions."""
        x0, y0, x1, y1 = self.box
        assert abs(y0 + y1) < 1e-12, "boxes are centred across"
        found = []
        for along in (x0 + (x1 - x0) / 4, x1 - (x1 - x0) / 4):
            sign, size = ("-" if along < 0 else "+"), f"{abs(along):g}"
            found.append(
                (f"{self.x} {sign} {size} * cos({self.heading})", f"{self.y} {sign} {size} * sin({self.heading})")
            )
        return found


@dataclass(frozen=True)
class Robot:
    name: str  # the model's file stem
    model: str  # the DCML model's name
    header: str  # ACTION, PARAM and CONFIG sections and the equations, without BEGIN/END
    bodies: tuple[Box, ...]
    speed: float  # top speed [m/s]
    front: float  # how far the robot reaches ahead of / behind its reference point, straight [m]
    back: float
    rest: tuple[str, ...] = ()  # configurations that start and end at 0 (rest to rest)
    trailer: bool = False
    description: str = ""

    def model_text(self, mode: str) -> str:
        """The model; in mode "discs", with the disc centres as algebraic configurations."""
        lines = self.header.strip().splitlines()
        if mode == "discs":
            names, equations = [], []
            for i, body in enumerate(self.bodies):
                for j, (ex, ey) in enumerate(body.discs()):
                    names += [f"disc{i}{j}_x", f"disc{i}{j}_y"]
                    equations += [f"disc{i}{j}_x = {ex};", f"disc{i}{j}_y = {ey};"]
            at = next(k for k, line in enumerate(lines) if line.startswith("CONFIG"))
            lines[at] = lines[at].rstrip(";") + ", " + ", ".join(names) + ";"
            lines += equations
        return f"BEGIN {self.model}\nPACKAGE : bench.models;\n" + "\n".join(lines) + "\nEND;\n"

    def discs(self) -> list[tuple[str, str]]:
        return [(f"disc{i}{j}_x", f"disc{i}{j}_y") for i, body in enumerate(self.bodies) for j in range(2)]


HALF = (-LENGTH / 2, -WIDTH / 2, LENGTH / 2, WIDTH / 2)
UNICYCLE = """
ACTION : v in [-0.5, 0.5], omega in [-0.5, 0.5];
CONFIG : x, y, theta periodic;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = omega;
"""
SECOND_ORDER = """
ACTION : a in [-0.25, 0.25], alpha in [-0.25, 0.25];
CONFIG : x, y, theta periodic, v in [-0.5, 0.5], w in [-0.5, 0.5];
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = w;
d(v) = a;
d(w) = alpha;
"""
CAR_TRAILER = f"""
ACTION : v in [-0.5, 0.5], delta in [-0.6, 0.6];
PARAM : L = {WHEELBASE:g} in [0.1, 5], L1 = {HITCH:g} in [0.1, 5];
CONFIG : x, y, theta periodic, theta1 periodic;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v / L * tan(delta);
d(theta1) = v / L1 * sin(theta - theta1);
"""
#: the car's box from 0.1 m behind its rear axle (the reference point, the hitch) to 0.4 m ahead; the
#: trailer's from 0.2 m behind its axle (L1 behind the hitch) to 0.3 m ahead, touching the car's
CAR = Box((-0.1, -WIDTH / 2, 0.4, WIDTH / 2))
TRAILER = Box((-0.2, -WIDTH / 2, 0.3, WIDTH / 2), x="x - L1 * cos(theta1)", y="y - L1 * sin(theta1)", heading="theta1")

ROBOTS = {
    "unicycle": Robot(
        "unicycle1", "BenchUnicycle", UNICYCLE, (Box(HALF),), 0.5, 0.25, 0.25, description="first-order unicycle"
    ),
    "unicycle2": Robot(
        "unicycle2",
        "BenchUnicycle2",
        SECOND_ORDER,
        (Box(HALF),),
        0.5,
        0.25,
        0.25,
        rest=("v", "w"),
        description="second-order unicycle, rest to rest",
    ),
    "trailer": Robot(
        "car_trailer",
        "BenchCarTrailer",
        CAR_TRAILER,
        (CAR, TRAILER),
        0.5,
        0.4,
        HITCH + 0.2,
        trailer=True,
        description="car with one trailer, jackknife limit",
    ),
}


@dataclass(frozen=True)
class Workspace:
    """A region with box or polygon obstacles; start and goal given for the robot's middle, heading 0."""

    name: str
    area: tuple[float, float, float, float]
    obstacles: tuple[tuple[str, tuple], ...]
    start: tuple[float, float]
    goal: tuple[float, float]
    description: str = ""
    notes: tuple[str, ...] = field(default=())


def bug_trap(robot: Robot) -> Workspace:
    """A cup open to the left with lips (an opening 0.8 m wide); the robot starts inside facing its back
    wall, the goal is behind that wall: it must turn round, leave and go round the cup."""
    walls = (
        ("box", (2.0, 0.9, 4.6, 1.1)),
        ("box", (2.0, 3.9, 4.6, 4.1)),
        ("box", (4.4, 1.1, 4.6, 3.9)),
        ("box", (2.0, 1.1, 2.2, 2.1)),
        ("box", (2.0, 2.9, 2.2, 3.9)),
    )
    return Workspace("bug_trap", (0.0, 0.0, 7.0, 5.0), walls, (3.5, 2.5), (5.8, 2.5), "bug trap")


def kink(robot: Robot) -> Workspace:
    """A corridor 0.6 m wide along y = 0.8, up at 45° by 1.4 m, then along y = 2.2."""
    half = 0.3
    turn = half * math.tan(math.pi / 8)  # the mitre's reach along a straight part at a 45° bend
    low, high = 0.8, 2.2
    x0, x1 = 2.5, 2.5 + (high - low)  # the centre line's bends
    lower = ((0, 0), (7, 0), (7, high - half), (x1 + turn, high - half), (x0 + turn, low - half), (0, low - half))
    upper = ((0, low + half), (x0 - turn, low + half), (x1 - turn, high + half), (7, high + half), (7, 3), (0, 3))
    obstacles = (("polygon", _rounded(lower)), ("polygon", _rounded(upper)))
    return Workspace("kink", (0.0, 0.0, 7.0, 3.0), obstacles, (0.9, low), (6.2, high), "kink corridor 0.6 m wide")


def parking(robot: Robot) -> Workspace:
    """A street: parked cars (boxes 0.45 m deep) along the curb, a slot between them 1.6 robot lengths
    long; the robot starts in the lane beside the car ahead of the slot."""
    length = robot.front + robot.back
    slot = round(1.6 * length, 3)
    depth, lane = 0.45, 1.35
    x0 = 2.5
    end = x0 + slot + 2.5
    parked = (("box", (0.0, 0.0, x0, depth)), ("box", (x0 + slot, 0.0, end, depth)))
    start = (x0 + slot + 1.0, depth + lane / 2)
    return Workspace(
        "parking", (0.0, 0.0, end, depth + lane), parked, start, (x0 + slot / 2, depth / 2), "parallel-parking slot"
    )


def _rounded(points) -> tuple[tuple[float, float], ...]:
    return tuple((round(x, 6), round(y, 6)) for x, y in points)


WORKSPACES = {"bug_trap": bug_trap, "kink": kink, "parking": parking}


@dataclass(frozen=True)
class Problem:
    name: str
    robot: Robot | None  # None: BART's corridor, the shipped example
    workspace: Workspace | None
    distance: float  # start to goal in a straight line [m]
    speed: float  # top speed [m/s]: distance / speed bounds the duration from below

    @property
    def lower_bound(self) -> float:
        return self.distance / self.speed


def problems() -> dict[str, Problem]:
    """Every problem by name: robot-workspace, and `bart`."""
    found = {}
    for robot_key, robot in ROBOTS.items():
        for space_key, make in WORKSPACES.items():
            space = make(robot)
            distance = math.dist(space.start, space.goal)
            found[f"{robot_key}-{space_key}"] = Problem(f"{robot_key}-{space_key}", robot, space, distance, robot.speed)
    # BART: from x = 0 to 5.6 m; top speed 1 m/s (wheel speed 10 rad/s × wheel radius 0.1 m)
    found["bart"] = Problem("bart", None, None, 5.6, 1.0)
    return found


def poses(problem: Problem) -> dict[str, dict[str, float]]:
    """The start's and the goal's configurations and the parameters, by name (heading 0)."""
    robot, space = problem.robot, problem.workspace
    assert robot is not None and space is not None
    middle = (robot.front - robot.back) / 2  # the reference point behind the robot's middle, heading 0
    found = {}
    for where, (x, y) in (("start", space.start), ("goal", space.goal)):
        found[where] = {"x": x - middle, "y": y, "theta": 0.0, "theta1": 0.0, "L": WHEELBASE, "L1": HITCH}
    return found


def clashes(problem: Problem) -> list[str]:
    """What is wrong with the start and the goal of a robot's problem, body by body: a box outside
    the workspace, or overlapping an obstacle (edges crossing, or a corner inside the other)."""
    robot, space = problem.robot, problem.workspace
    assert robot is not None and space is not None
    x0, y0, x1, y1 = space.area
    found = []
    for where, pose in poses(problem).items():
        for k, body in enumerate(robot.bodies):
            corners = body.corners(pose)
            if not all(x0 <= x <= x1 and y0 <= y <= y1 for x, y in corners):
                found.append(f"{problem.name}: the {where}'s body {k} leaves the workspace")
            for kind, data in space.obstacles:
                shape = (
                    data
                    if kind == "polygon"
                    else [(data[0], data[1]), (data[2], data[1]), (data[2], data[3]), (data[0], data[3])]
                )
                if _overlap(corners, list(shape)):
                    found.append(f"{problem.name}: the {where}'s body {k} overlaps the {kind} {data}")
    return found


def _overlap(a: list[tuple[float, float]], b: list[tuple[float, float]]) -> bool:
    edges = lambda p: [(p[i], p[(i + 1) % len(p)]) for i in range(len(p))]  # noqa: E731
    if any(_cross(e, f) for e in edges(a) for f in edges(b)):
        return True
    return _inside(a[0], b) or _inside(b[0], a)


def _cross(e: tuple, f: tuple) -> bool:
    (p, q), (r, s) = e, f
    side = lambda a, b, c: (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])  # noqa: E731
    return side(p, q, r) * side(p, q, s) < 0 and side(r, s, p) * side(r, s, q) < 0


def _inside(point: tuple[float, float], polygon: list[tuple[float, float]]) -> bool:
    x, y = point
    inside = False
    for (ax, ay), (bx, by) in zip(polygon, polygon[1:] + polygon[:1], strict=True):
        if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
            inside = not inside
    return inside


def write(folder: str | Path, mode: str) -> dict[str, Path]:
    """Write every model and scenario of `mode` into `folder`; {problem: scenario path}."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, not {mode!r}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = {}
    for robot in ROBOTS.values():
        _replace(folder / f"{robot.name}.dcml", robot.model_text(mode))
    for name, problem in problems().items():
        if problem.robot is None:
            paths[name] = BART
            continue
        path = folder / f"{name}.toml"
        _replace(path, scenario(problem, mode))
        paths[name] = path
    return paths


def _replace(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def scenario(problem: Problem, mode: str) -> str:
    """The scenario (TOML) of a robot's problem."""
    robot, space = problem.robot, problem.workspace
    assert robot is not None and space is not None
    x0, y0, x1, y1 = space.area
    start, goal = poses(problem).values()
    out = [
        f"# {robot.description} in a {space.description} ({mode} mode).",
        "# Generated by bench/problems (the benchmark's one table of problems): do not edit.",
        "",
        "[model]",
        f'file = "{robot.name}.dcml"',
        "",
        "[initial]",
        f"x = {_num(start['x'])}",
        f"y = {_num(start['y'])}",
        "theta = 0",
    ]
    out += ["theta1 = 0"] if robot.trailer else []
    out += [f"{name} = 0" for name in robot.rest]
    out += [
        "",
        "[plan]",
        'planner = "rrt"',
        f"time_limit = {TIME_LIMIT}",
        f"step = {STEP:g}",
        f"control_duration = [{CONTROL_DURATION[0]}, {CONTROL_DURATION[1]}]",
        "seed = 1",
    ]
    if mode == "full":
        out.append(f"workspace = [{_num(x0)}, {_num(y0)}, {_num(x1)}, {_num(y1)}]")
    else:
        out.append(f"robot_radius = {DISC_RADIUS:g}  # two discs over each box")
        out.append("robot_points = [" + ", ".join(f'["{a}", "{b}"]' for a, b in robot.discs()) + "]")
    out += [
        "",
        "[plan.goal]",
        f"x = {_num(goal['x'])}",
        f"y = {_num(goal['y'])}",
        "theta = 0",
    ]
    out += ["theta1 = 0"] if robot.trailer else []
    out += [f"tolerance = {TOLERANCE:g}", f"heading_tolerance = {HEADING_TOLERANCE:g}"]
    for name in robot.rest:
        if mode == "full":
            out.append(f"{name} = {{ value = 0, tolerance = {SPEED_TOLERANCE:g} }}")
        else:
            out.append(f"{name} = 0  # within tolerance (its own {SPEED_TOLERANCE:g} folded into the ball)")
    out += ["", "[plan.bounds]", f"x = [{_num(x0)}, {_num(x1)}]", f"y = [{_num(y0)}, {_num(y1)}]"]
    if mode == "full":
        for body in robot.bodies:
            out += ["", "[[plan.bodies]]", "box = [" + ", ".join(_num(v) for v in body.box) + "]"]
            out += [f'x = "{body.x}"', f'y = "{body.y}"', f'heading = "{body.heading}"']
    if robot.trailer:
        out += [
            "",
            "[[plan.constraints]]  # the jackknife limit: the hitch angle, wrapped to (-pi, pi]",
            'expr = "atan2(sin(theta - theta1), cos(theta - theta1))"',
            f"min = {-JACKKNIFE:g}",
            f"max = {JACKKNIFE:g}",
        ]
    obstacles = list(space.obstacles)
    if mode == "discs":  # the workspace's edges as walls: bounds hold configurations, not discs
        wall = 1.0
        obstacles += [
            ("box", (x0 - wall, y0 - wall, x1 + wall, y0)),
            ("box", (x0 - wall, y1, x1 + wall, y1 + wall)),
            ("box", (x0 - wall, y0, x0, y1)),
            ("box", (x1, y0, x1 + wall, y1)),
        ]
    for kind, data in obstacles:
        out += ["", "[[plan.obstacles]]"]
        if kind == "polygon":
            out.append("polygon = [" + ", ".join(f"[{_num(x)}, {_num(y)}]" for x, y in data) + "]")
        else:
            out.append(f"{kind} = [" + ", ".join(_num(v) for v in data) + "]")
    out += ["", "[plot]", f'title = "{robot.description}: {space.description} ({mode})"', ""]
    return "\n".join(out)


def _num(value: float) -> str:
    return repr(round(float(value), 6))
