"""Trajectory optimization of a plan: direct multiple shooting over the model's generated CasADi
step (`dcml generate --target casadi`, built in memory once per model), solved by IPOPT.

The NLP: the differential configurations at N + 1 nodes and one action per interval (piecewise
constant, each interval T/N long; T free when the objective weighs time), the defects
z_{k+1} = Φ(z_k, u_k) of S unwrapped RK4 substeps (`M(wrap=False)`: a periodic angle crossing ±π
is no jump), the action limits and rates, the planning bounds shrunk by 1e-6, the plan's
constraints and the algebraic configurations' bounds with the planner's margin to spare, and
obstacle avoidance as smooth constraints at every substep: a disc against a circle by their
centres' distance, any other pair (a box, an obstacle polygon's convex pieces, a body polygon's
convex hull, a body's corners) by one separating line per interval, with a small clearance. The goal
region holds at the last node.

Each start (the plan given, then a straight line) is solved within the time left; its actions are
propagated again by the planner's `StatePropagator` and judged by `verify` (the independent
check), and only the cheapest verified plan is returned. Without CasADi the phase is skipped with a
note, never an error."""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..extras import missing_extra
from . import timing
from .shortcut import Candidate, inside_goal, propagate

if TYPE_CHECKING:
    from .independent_check import Check
    from .planning_problem import PlanningProblem
    from .propagator import StatePropagator

#: How far the NLP keeps inside the planning bounds (the check meets them exactly: a state limit
#: met only to IPOPT's tolerance failed one).
BOUND_SHRINK = 1e-6
#: Room kept inside constraints and algebraic bounds: the planner's margin (`solve.MARGIN`, which
#: its propagator judges by) twice over, and a hundredth of the allowed range when it has one (the
#: propagator judges at finer substeps than the NLP's, between which a value may dip: BART's chassis
#: length dipped 2e-4 below the NLP's points while its wheels spun at their limits).
ROOM = 2e-4 + 1e-6
ROOM_SHARE = 1e-2
#: The clearance between the robot and an obstacle the NLP asks for, judged at every substep (a
#: corner between two substeps may cut closer; the check at its own points decides).
CLEARANCE = 2e-3
#: The obstacles nearest a shape's path in the guess it keeps clear of in the NLP (its size and
#: memory grow with them; the check judges every one).
MAX_OBSTACLES = 24
#: Too little time left for the NLP to be built and solved: the phase is skipped.
MIN_TIME = 1.0
MIN_LATER_ITER = 100
MIN_LATER_TIME = 2.0
MISSING_CASADI = "skipped: " + missing_extra("trajectory optimization (CasADi)", "plan")


@dataclass(frozen=True)
class Settings:
    intervals: int | None = None  # N; None: from the plan's duration
    max_iter: int = 1500
    starts: tuple[str, ...] = ("plan", "straight")
    #: A later start gets at most this many times the work of the first start that solved: its IPOPT
    #: iterations (never fewer than MIN_LATER_ITER) and its processor time (never less than
    #: MIN_LATER_TIME). In the benchmark every straight-line start that solved did so within 1.6× the
    #: plan start's time, while one through a bug trap's wall spent 2.5–7× proving its NLP infeasible
    #: (10–45 s of processor against 4 s), and one in a parking slot 308 s against 5.4 s, within its
    #: iterations (slow ones, in IPOPT's restoration).
    later_factor: float = 3.0


def casadi_class(model: Any) -> type:
    """The model's class of the generated CasADi module, loaded without files (once per model text)."""
    from ..language import facts

    return facts.get(model, CASADI_CLASS)


def _generated(model: Any) -> type:
    from .. import generated_store  # its source kept on disk: a later process generates nothing

    return generated_store.generated_class(model, "casadi", "dcml.planning.casadi")


def _register() -> str:
    from ..language import facts

    return facts.register("casadi-class", _generated)


CASADI_CLASS = _register()


def optimize(
    problem: PlanningProblem,
    stepper: StatePropagator,
    plan: Candidate,
    price: Callable[[list, list], float],
    verify: Callable[[Candidate], Check],
    *,
    deadline: float,
    should_stop: Callable[[], bool] | None = None,
    settings: Settings | None = None,
) -> tuple[tuple[Candidate, Check] | None, str | None]:
    """The cheapest verified optimized plan (with its check), or None and why not. `deadline` is on
    `time.process_time()`'s clock: a safety that a loaded machine does not reach sooner."""
    try:
        import casadi  # noqa: F401
    except ImportError:
        return None, MISSING_CASADI
    settings = settings or Settings()
    if deadline - time.process_time() < MIN_TIME:
        return None, f"skipped: less than {MIN_TIME:g} s of the time limit left"
    if not plan.controls:
        return None, "skipped: the plan has no controls"
    try:
        builder = _Builder(problem, plan, settings)
    except _Unsupported as e:
        return None, f"skipped: {e}"
    best: tuple[Candidate, Check] | None = None
    notes = []
    iterations: int | None = None  # the first solved start's, which cap the later starts'
    spent: float | None = None
    for name in settings.starts:
        left = deadline - time.process_time()
        if spent is not None:
            left = min(left, max(MIN_LATER_TIME, settings.later_factor * spent))
        if left < 0.2 or (should_stop is not None and should_stop()):
            notes.append(f"{name} start: no time left")
            break
        start_ends = time.process_time() + left  # this start's, its aligned solve included
        guess = builder.guess(name, plan)
        if guess is None:
            continue
        began = time.process_time()
        cap = None if iterations is None else max(MIN_LATER_ITER, round(settings.later_factor * iterations))
        controls, status, warm = builder.solve(guess, left, should_stop, max_iter=cap)
        status = f"{status}, {time.process_time() - began:.1f} s of processor"
        if controls is not None and iterations is None:
            iterations, spent = builder.iterations, time.process_time() - began
        if controls is None:
            notes.append(f"{name} start: IPOPT failed ({status})")
            continue
        found, why = _judge(problem, stepper, controls, price, verify)
        left = start_ends - time.process_time()
        if found is None and left > 0.2 and not (should_stop is not None and should_stop()):
            # again from there on the propagator's own substeps (a value dipped between the NLP's)
            began = time.process_time()
            controls, again, _ = builder.solve(warm, left, should_stop, aligned=True, max_iter=cap)
            status = f"{status}; {why}; aligned: {again}, {time.process_time() - began:.1f} s of processor"
            if controls is not None:
                found, why = _judge(problem, stepper, controls, price, verify)
        if found is None:
            notes.append(f"{name} start ({status}): {why}")
            continue
        notes.append(f"{name} start: {found[0].cost:.6g} ({status})")
        if best is None or found[0].cost < best[0].cost:
            best = found
    return best, "; ".join(notes) or None


def _judge(problem, stepper, controls, price, verify) -> tuple[tuple[Candidate, Check] | None, str | None]:
    """The optimized controls propagated by the planner's propagator and checked; None and why not."""
    z0 = [problem.start[i] for i in problem.differential]
    found = propagate(problem, stepper, z0, controls, stop_at_goal=True)
    if found is None:
        return None, "the planner's rules refuse its motion"
    kept, states, full = found
    if not inside_goal(problem, full[-1]):
        return None, "its motion ends outside the goal region"
    candidate = Candidate(kept, states, full, price(kept, full))
    judged = verify(candidate)
    if not judged.passed:
        return None, f"failed the check ({judged.first_problem})"
    return (candidate, judged), None


class _Unsupported(Exception):
    """What this problem has that the optimizer cannot express (the phase is skipped)."""


# -- building the NLP ----------------------------------------------------------------------------
class _Builder:
    def __init__(self, problem: PlanningProblem, plan: Candidate, settings: Settings) -> None:
        import casadi as ca

        self.ca, self.problem, self.settings = ca, problem, settings
        model_class = casadi_class(problem.model)
        self.model = model_class(wrap=False)
        self.p = [float(problem.params.get(name, 0.0)) for name in model_class.PARAMS]
        self.n, self.m = len(problem.config_names), len(problem.action_names)
        self.nd = len(problem.differential)
        step = problem.table.step
        self.T0 = timing_total = sum(d for _, d in plan.controls)
        self.N = settings.intervals or max(20, min(40, math.ceil(timing_total / (8 * step))))
        self.free_time = problem.table.objective.get("time", 0.0) > 0
        self.shapes = _robot_shapes(ca, problem, self._symbols())
        self.iterations = 0  # IPOPT's count in the last solve

    def _symbols(self):
        ca = self.ca
        self.y = ca.SX.sym("y", self.n)
        return self.y

    # a full configuration from the differential ones: the algebraic recomputed, angles unwrapped
    def full_of(self, z):
        ca = self.ca
        y = ca.SX.zeros(self.n) if isinstance(z, ca.SX) else ca.MX.zeros(self.n)
        for k, i in enumerate(self.problem.differential):
            y[i] = z[k]
        return self.model.project(y, ca.DM.zeros(self.m), self.p)

    def guess(self, name: str, plan: Candidate):
        """Node states (unwrapped), actions and T of a start; None when it cannot be made."""
        problem, N = self.problem, self.N
        times = timing.step_times(plan.controls, problem.table.step)
        states = _unwrapped(problem, plan.states)
        T = self.T0
        if name == "plan":
            nodes = [_interpolate(times, states, k * T / N) for k in range(N + 1)]
            ends = timing.ends(plan.controls, problem.table.step)
            actions = []
            for k in range(N):
                t = (k + 0.5) * T / N
                index = next((i for i, e in enumerate(ends) if t < e), len(ends) - 1)
                actions.append(list(plan.controls[index][0]))
            return nodes, actions, T, None
        target = _straight_target(problem, states[0], states[-1])
        nodes = [[a + (b - a) * k / N for a, b in zip(states[0], target, strict=True)] for k in range(N + 1)]
        actions = [[0.2 * hi if math.isfinite(hi) else 0.1 for _, hi in problem.control_bounds] for _ in range(N)]
        return nodes, actions, T, None

    def solve(
        self,
        guess,
        time_left: float,
        should_stop: Callable[[], bool] | None = None,
        aligned: bool = False,
        max_iter: int | None = None,
    ) -> tuple[list | None, str, tuple]:
        """IPOPT from `guess` (node states, actions, T, and separating lines or None): the
        piecewise-constant controls [(actions, T/N)] (None when IPOPT failed), its status, and the
        solution as a guess (`self.iterations`: IPOPT's count). `max_iter`: fewer iterations than the
        settings' (a later start's cap). `aligned`: the NLP's substeps are the propagator's (T kept where each
        interval takes the guess's number of propagation steps), so the check sees what it saw."""
        began = time.process_time()
        ca, problem = self.ca, self.problem
        N, nd, m = self.N, self.nd, self.m
        nodes, actions, T_guess, line_guess = guess
        step = problem.table.step
        K = timing.pieces(T_guess / N, step) if aligned else 1
        opti = ca.Opti()
        Z = opti.variable(nd, N + 1)
        U = opti.variable(m, N)
        T = opti.variable() if self.free_time else T_guess
        h = T / N
        pairs = line_guess[0] if line_guess is not None else _pairs(problem, self.shapes, self, nodes)
        L = opti.variable(2, max(1, len(pairs.lines)) * N) if pairs.lines else None
        interval = self._interval(pairs, 4 * K)
        z0 = [problem.start[i] for i in problem.differential]
        opti.subject_to(Z[:, 0] == z0)
        lines = L if L is not None else ca.DM.zeros(2, N)
        mapped = interval.map(N)
        line_block = ca.reshape(lines, 2 * max(1, len(pairs.lines)), N) if L is not None else ca.DM.zeros(2, N)
        z_next, g, length = mapped(Z[:, :-1], U, ca.repmat(h, 1, N), line_block)
        opti.subject_to(Z[:, 1:] == z_next)
        if g.shape[0]:
            opti.subject_to(ca.vec(g) >= 0)
        self._bounds(opti, Z, U, h)
        self._goal(opti, Z[:, N])
        objective = problem.table.objective
        cost = 0
        if objective.get("time"):
            cost += objective["time"] * T
        if objective.get("effort"):
            cost += objective["effort"] * ca.sumsqr(U) * h
        if objective.get("length"):
            cost += objective["length"] * ca.sum2(length)
            if not objective.get("effort"):  # any speed along the same path is as short: prefer gentle ones
                scale_u = [max(hi - lo, 1e-9) ** 2 for lo, hi in problem.control_bounds]
                cost += 1e-3 * objective["length"] * sum(ca.sumsqr(U[j, :]) / scale_u[j] for j in range(m)) * h
        scale = [max(hi - lo, 1e-9) for lo, hi in problem.control_bounds]
        smooth = sum(ca.sumsqr(ca.diff(U[j, :] / scale[j], 1, 1)) for j in range(m)) if N > 1 else 0
        opti.minimize(cost + 1e-3 * self.T0 / N * smooth)
        if self.free_time:
            low, high = 0.02 * self.T0, self.T0
            if aligned:  # every interval K propagation steps of 4 substeps: the NLP's own
                low, high = max(low, N * (K - 1) * step * (1 + 1e-6)), min(high, N * K * step)
            opti.subject_to(opti.bounded(low, T, high))
            opti.set_initial(T, min(max(T_guess, low), high))
        opti.set_initial(Z, ca.DM(nodes).T)
        opti.set_initial(U, ca.DM(actions).T)
        if L is not None:
            opti.set_initial(L, line_guess[1] if line_guess is not None else _line_guess(pairs, nodes, self, N))
        iterations = self.settings.max_iter if max_iter is None else min(max_iter, self.settings.max_iter)
        options = {"print_level": 0, "sb": "yes", "max_iter": iterations, "tol": 1e-8}
        # The safety is processor time (IPOPT's `max_cpu_time` is the process's too), so that a loaded
        # machine, where 5 s of work takes 30 s, does not stop a seeded plan's NLP early. IPOPT's clock
        # starts after CasADi expands the graph built so far, which takes about as long again.
        options["max_cpu_time"] = max(0.1, time_left - 2 * (time.process_time() - began))
        options["mu_strategy"] = "adaptive"
        plugin = {"print_time": False, "expand": True}
        stopper = None
        if should_stop is not None:  # IPOPT asks after every iteration (kept alive until solved)
            stopper = _stopper(ca, should_stop, opti.nx, opti.ng, opti.np)
            plugin["iteration_callback"] = stopper
        opti.solver("ipopt", plugin, options)
        try:
            solution = opti.solve()
            stats, values = solution.stats(), solution.value
        except RuntimeError:
            stats, values = opti.stats(), opti.debug.value
        status = stats.get("return_status", "unknown")
        self.iterations = int(stats.get("iter_count", 0))
        if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            return None, status, guess
        u = ca.DM(values(U)).full().reshape(m, N)
        total = float(values(T)) if self.free_time else T_guess
        duration = total / N
        controls = []
        for k in range(N):
            row = [min(max(float(u[j, k]), lo), hi) for j, (lo, hi) in enumerate(problem.control_bounds)]
            controls.append((row, duration))
        z = ca.DM(values(Z)).full().reshape(nd, N + 1)
        warm = (
            z.T.tolist(),
            u.T.tolist(),
            total,
            (pairs, ca.DM(values(L)) if L is not None else None),
        )
        return controls, status, warm

    def _interval(self, pairs, S: int):
        """One interval of S substeps as a Function: (z, u, h, lines) -> (z_next, constraints ≥ 0, length)."""
        ca, problem = self.ca, self.problem
        z = ca.SX.sym("z", self.nd)
        u = ca.SX.sym("u", self.m)
        h = ca.SX.sym("h")
        lines = ca.SX.sym("lines", 2 * max(1, len(pairs.lines)))
        y = self.full_of(z)
        ys = [y]
        for _ in range(S):
            y = self.model.step_rk4(y, u, self.p, h / S)[0]
            ys.append(y)
        g = []
        for s, ys_s in enumerate(ys):
            g += self._state_constraints(ys_s, first=s == 0)
        g += pairs.constraints(ca, ys, lines)
        length = 0
        if problem.plane is not None:
            ix, iy = problem.plane
            for a, b in itertools.pairwise(ys):
                length += ca.sqrt((b[ix] - a[ix]) ** 2 + (b[iy] - a[iy]) ** 2 + 1e-8)  # smooth at rest
        z_next = ca.vertcat(*[y[i] for i in problem.differential])
        return ca.Function("interval", [z, u, h, lines], [z_next, ca.vertcat(*g) if g else ca.SX(0, 1), length])

    def _state_constraints(self, y, first: bool) -> list:
        """Bounds of the algebraic and differential configurations, the plan's constraints, the workspace."""
        problem = self.problem
        g = []
        for i, low, high in problem.checked_bounds:
            room = _room(low, high)
            if math.isfinite(low):
                g.append(y[i] - (low + room))
            if math.isfinite(high):
                g.append(high - room - y[i])
        for k, i in enumerate(problem.differential):
            low, high = problem.state_bounds[k]
            if not _periodic_range(problem, i, low, high):
                g += [y[i] - (low + BOUND_SHRINK), high - BOUND_SHRINK - y[i]]
        for constraint, _ in problem.constraints:
            value = _expression(self.ca, constraint.text, problem, y)
            room = _room(constraint.low, constraint.high)
            if math.isfinite(constraint.low):
                g.append(value - (constraint.low + room))
            if math.isfinite(constraint.high):
                g.append(constraint.high - room - value)
        workspace = problem.table.workspace
        if workspace is not None:
            x0, y0, x1, y1 = workspace
            for vertices, radius in self.shapes:
                for px, py in vertices(y):
                    room = radius + CLEARANCE
                    g += [px - (x0 + room), x1 - room - px, py - (y0 + room), y1 - room - py]
        return g

    def _bounds(self, opti, Z, U, h) -> None:
        problem = self.problem
        for j, (lo, hi) in enumerate(problem.control_bounds):
            opti.subject_to(opti.bounded(lo, U[j, :], hi))
        for name, rate in problem.table.action_rates.items():
            j = problem.action_names.index(name)
            if self.N > 1:
                change = U[j, 1:] - U[j, :-1]
                opti.subject_to(opti.bounded(-rate * h, change, rate * h))
        for k, i in enumerate(problem.differential):
            low, high = problem.state_bounds[k]
            if not _periodic_range(problem, i, low, high):
                opti.subject_to(opti.bounded(low + BOUND_SHRINK, Z[k, :], high - BOUND_SHRINK))

    def _goal(self, opti, z_end) -> None:
        """The goal region at the last node, a little inside."""
        ca, problem = self.ca, self.problem
        y = self.full_of(z_end)
        table = problem.table
        own = getattr(table, "goal_tolerances", {}) or {}
        plain = 0
        for i, value in problem.goal:
            name = problem.config_names[i]
            if name in own:
                tolerance = own[name] * (1 - 1e-3)
                if problem.periodic[i]:
                    opti.subject_to(1 - ca.cos(y[i] - value) <= 1 - math.cos(min(math.pi, tolerance)))
                else:
                    opti.subject_to((y[i] - value) ** 2 <= tolerance**2)
            elif problem.periodic[i]:
                angle = min(math.pi, table.heading_tolerance * (1 - 1e-3))
                opti.subject_to(1 - ca.cos(y[i] - value) <= 1 - math.cos(angle))
            else:
                plain += (y[i] - value) ** 2
        if not isinstance(plain, int):
            opti.subject_to(plain <= (table.tolerance * (1 - 1e-3)) ** 2)


def _stopper(ca, should_stop: Callable[[], bool], nx: int, ng: int, np: int):
    """IPOPT's iteration callback: nonzero (stop: "User_Requested_Stop") once `should_stop` is true."""

    class Stop(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("dcml_stop", {})

        def get_n_in(self) -> int:
            return ca.nlpsol_n_out()

        def get_n_out(self) -> int:
            return 1

        def get_name_in(self, i: int) -> str:
            return ca.nlpsol_out(i)

        def get_name_out(self, i: int) -> str:
            return "ret"

        def get_sparsity_in(self, i: int):
            size = {"f": 1, "x": nx, "lam_x": nx, "g": ng, "lam_g": ng, "p": np, "lam_p": np}
            return ca.Sparsity.dense(size.get(ca.nlpsol_out(i), 0), 1)

        def eval(self, arg):
            return [1 if should_stop() else 0]

    return Stop()


def _room(low: float, high: float) -> float:
    span = high - low
    return ROOM + (ROOM_SHARE * span if math.isfinite(span) else 0.0)


def _periodic_range(problem: PlanningProblem, i: int, low: float, high: float) -> bool:
    """A periodic configuration bounded only by its own range (unwrapped in the NLP: no bound)."""
    if not problem.periodic[i]:
        return False
    model_low, model_high = problem.model.config_bounds[i]
    return low <= model_low + 1e-9 and high >= model_high - 1e-9


# -- the robot, the obstacles and their separation ----------------------------------------------
def _robot_shapes(ca, problem: PlanningProblem, y) -> list:
    """The robot as shapes: (vertices(y) -> [(px, py)], radius) — a disc is one vertex with its
    radius, a box or polygon its corners (the convex hull) with radius 0."""
    table = problem.table
    shapes = []
    bodies = getattr(table, "bodies", ()) or ()
    if not bodies or table.robot_points is not None:
        for ix, iy in problem.points:
            shapes.append((lambda y, ix=ix, iy=iy: [(y[ix], y[iy])], table.robot_radius))
    for body in bodies:
        shapes.append(_body_shape(ca, problem, body))
    return shapes


def _body_shape(ca, problem: PlanningProblem, body) -> tuple:
    names = problem.config_names
    plane = problem.plane
    x_text = body.x or (names[plane[0]] if plane else None)
    y_text = body.y or (names[plane[1]] if plane else None)
    heading_text = body.heading or (names[problem.heading] if problem.heading is not None else None)
    if x_text is None or y_text is None:
        raise _Unsupported(f"{body.key} has no place in the plane")
    if body.kind == "circle":
        cx, cy, radius = body.data
        local, r = [(cx, cy)], radius
    elif body.kind == "box":
        x0, y0, x1, y1 = body.data
        local, r = [(x0, y0), (x1, y0), (x1, y1), (x0, y1)], 0.0
    else:
        local, r = _hull(list(body.data)), 0.0

    def vertices(y):
        bx = _expression(ca, x_text, problem, y)
        by = _expression(ca, y_text, problem, y)
        angle = _expression(ca, heading_text, problem, y) if heading_text else 0
        c, s = ca.cos(angle), ca.sin(angle)
        return [(bx + c * px - s * py, by + s * px + c * py) for px, py in local]

    return vertices, r


def _obstacle_shapes(obstacle) -> list[tuple[list[tuple[float, float]], float]]:
    """The obstacle as convex shapes (corners, radius) a separating line can keep the robot from: a
    polygon as its convex pieces (its hull would cover a notch the plan may pass through)."""
    if obstacle.kind == "circle":
        cx, cy, r = obstacle.data
        return [([(cx, cy)], r)]
    if obstacle.kind == "box":
        x0, y0, x1, y1 = obstacle.data
        return [([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], 0.0)]
    return [(piece, 0.0) for piece in _convex_pieces([tuple(p) for p in obstacle.data])]


def _turn(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _convex(piece: list) -> bool:
    n = len(piece)
    return all(_turn(piece[i - 1], piece[i], piece[(i + 1) % n]) > 1e-12 for i in range(n))


def _convex_pieces(points: list[tuple[float, float]]) -> list[list[tuple[float, float]]]:
    """A simple polygon as convex polygons (counter-clockwise) that cover exactly it: triangles by
    ear clipping, merged across their shared edges while the union stays convex (Hertel-Mehlhorn).
    A degenerate polygon (no ear found) stands for its convex hull."""
    ring = [p for i, p in enumerate(points) if p != points[i - 1]]
    if sum(_turn((0.0, 0.0), ring[i - 1], ring[i]) for i in range(len(ring))) < 0:
        ring.reverse()
    ring = [p for i, p in enumerate(ring) if abs(_turn(ring[i - 1], p, ring[(i + 1) % len(ring)])) > 1e-12]
    if len(ring) < 3:
        return [_hull(list(points))]
    if _convex(ring):
        return [ring]
    pieces, left = [], list(ring)
    while len(left) > 3:
        for i in range(len(left)):
            a, b, c = left[i - 1], left[i], left[(i + 1) % len(left)]
            if _turn(a, b, c) <= 1e-12:
                continue
            others = (p for p in left if p not in (a, b, c))
            if any(_turn(a, b, p) >= 0 and _turn(b, c, p) >= 0 and _turn(c, a, p) >= 0 for p in others):
                continue
            pieces.append([a, b, c])
            del left[i]
            break
        else:
            return [_hull(list(points))]
    pieces.append(left)
    merged = True
    while merged:
        merged = False
        for i, j in itertools.combinations(range(len(pieces)), 2):
            union = _joined(pieces[i], pieces[j])
            if union is not None and _convex(union):
                pieces[i] = union
                del pieces[j]
                merged = True
                break
    return pieces


def _joined(first: list, second: list) -> list | None:
    """Two counter-clockwise polygons sharing an edge (a, b in `first`, b, a in `second`) as one."""
    n, m = len(first), len(second)
    for i in range(n):
        a, b = first[i], first[(i + 1) % n]
        for j in range(m):
            if second[j] == b and second[(j + 1) % m] == a:
                return first[: i + 1] + [second[(j + k) % m] for k in range(2, m)] + first[i + 1 :]
    return None


def _hull(points: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """The convex hull, counter-clockwise (Andrew's monotone chain): a polygon stands for it."""
    points = sorted(set(points))
    if len(points) <= 2:
        return points

    def cross(o, a, b) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in points:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in reversed(points):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


@dataclass
class _Pairs:
    """The robot's shapes against the obstacles near the plan: discs against circles by distance
    (`circles`: (shape, centre, radius sum)), the others by a separating line (`lines`: (shape,
    obstacle vertices, obstacle radius))."""

    shapes: list
    circles: list
    lines: list

    def constraints(self, ca, ys, lines) -> list:
        g = []
        for shape, (cx, cy), reach in self.circles:
            vertices, _ = self.shapes[shape]
            for y in ys:
                ((px, py),) = vertices(y)
                g.append((px - cx) ** 2 + (py - cy) ** 2 - (reach + CLEARANCE) ** 2)
        for p, (shape, corners, radius) in enumerate(self.lines):
            angle, offset = lines[2 * p], lines[2 * p + 1]
            nx, ny = ca.cos(angle), ca.sin(angle)
            g += [offset - (nx * vx + ny * vy) - radius for vx, vy in corners]  # the obstacle below the line
            vertices, r = self.shapes[shape]
            for y in ys:  # the robot above it, at every substep of the interval
                g += [nx * px + ny * py - offset - r - CLEARANCE for px, py in vertices(y)]
        return g


def _pairs(problem: PlanningProblem, shapes: list, builder: _Builder, nodes: list) -> _Pairs:
    """Which obstacles each shape must keep clear of: those whose bounding circle comes within a
    quarter of the plan's extent of the shape's path in the guess (a far one cannot be reached
    without crossing a nearer constraint's region first, and the check judges every one)."""
    import casadi as ca

    centres = _shape_centres(ca, shapes, builder, nodes)
    xs = [c[0] for track in centres for c in track]
    ys = [c[1] for track in centres for c in track]
    extent = math.hypot(max(xs) - min(xs), max(ys) - min(ys)) if xs else 0.0
    circles, lines = [], []
    for s, (vertices, r) in enumerate(shapes):
        single = len(vertices(ca.SX.sym("y", builder.n))) == 1
        track = centres[s][:: max(1, len(centres[s]) // 25)] + centres[s][-1:]
        near = []
        for k, (cx, cy, reach) in enumerate(problem.reaches_of):
            gap = min(math.hypot(px - cx, py - cy) for px, py in track) - reach
            if gap <= 0.25 * extent + 4 * max(r, 0.1) + 1.0:
                near.append((gap, k))
        for _, k in sorted(near)[:MAX_OBSTACLES]:
            obstacle = problem.table.obstacles[k]
            for corners, radius in _obstacle_shapes(obstacle):
                if single and obstacle.kind == "circle":
                    circles.append((s, problem.reaches_of[k][:2], r + radius))
                else:
                    lines.append((s, corners, radius))
    return _Pairs(shapes, circles, lines)


def _shape_centres(ca, shapes, builder: _Builder, nodes) -> list[list[tuple[float, float]]]:
    """Each shape's centre (its vertices' mean) at each node of a guess, as numbers."""
    z = ca.SX.sym("z", builder.nd)
    y = builder.full_of(z)
    found = []
    for vertices, _ in shapes:
        points = vertices(y)
        count = len(points)
        mean = ca.Function("centre", [z], [sum(px for px, _ in points) / count, sum(py for _, py in points) / count])
        found.append([tuple(float(v) for v in mean(node)) for node in nodes])
    return found


def _line_guess(pairs: _Pairs, nodes, builder: _Builder, N: int):
    """Each separating line's first guess: its normal from the obstacle's centre towards the shape
    over the interval, its offset halfway between the two."""
    import casadi as ca

    centres = _shape_centres(ca, pairs.shapes, builder, nodes)
    values = ca.DM.zeros(2, len(pairs.lines) * N)
    for k in range(N):
        for p, (shape, corners, radius) in enumerate(pairs.lines):
            ox = sum(c[0] for c in corners) / len(corners)
            oy = sum(c[1] for c in corners) / len(corners)
            (ax, ay), (bx, by) = centres[shape][k], centres[shape][k + 1]
            sx, sy = (ax + bx) / 2, (ay + by) / 2
            angle = math.atan2(sy - oy, sx - ox)
            nx, ny = math.cos(angle), math.sin(angle)
            top = max(nx * vx + ny * vy for vx, vy in corners) + radius
            low = min(nx * ax + ny * ay, nx * bx + ny * by)
            values[0, k * len(pairs.lines) + p] = angle
            values[1, k * len(pairs.lines) + p] = (top + low) / 2
    return values


# -- expressions and guesses ---------------------------------------------------------------------
_FUNCTIONS = {"abs": "fabs", "min": "fmin", "max": "fmax", "pow": "power"}


def _expression(ca, text: str, problem: PlanningProblem, y):
    """A DCML expression of the configurations and parameters as a CasADi expression of `y`."""
    from ..language.builtins import CONSTANTS
    from ..language.syntax import Binary, Call, Name, Number, Unary
    from ..simulation import exprs

    names = problem.config_names
    binary = {
        "+": lambda a, b: a + b,
        "-": lambda a, b: a - b,
        "*": lambda a, b: a * b,
        "/": lambda a, b: a / b,
        "^": lambda a, b: ca.power(a, b),
    }

    def leaf(node):
        if isinstance(node, Number):
            return node.value
        if isinstance(node, Name):
            if node.name in names:
                return y[names.index(node.name)]
            if node.name in problem.params:
                return problem.params[node.name]
            if node.name in CONSTANTS:
                return CONSTANTS[node.name].value
            raise _Unsupported(f"`{text}` reads `{node.name}`")
        raise _Unsupported(f"`{text}` cannot be optimized over")

    def children(node) -> list:
        if isinstance(node, Unary):
            return [node.operand]
        if isinstance(node, Binary):
            return [node.left, node.right]
        if isinstance(node, Call):
            return list(node.args)
        return []

    def combine(node, args: list):
        if isinstance(node, Unary):
            return -args[0] if node.op == "-" else args[0]
        if isinstance(node, Binary):
            return binary[node.op](*args)
        if isinstance(node, Call):
            if node.function == "hypot":
                return ca.sqrt(args[0] ** 2 + args[1] ** 2)
            function = getattr(ca, _FUNCTIONS.get(node.function, node.function), None)
            if function is None:
                raise _Unsupported(f"`{text}` calls `{node.function}`, which the optimizer cannot differentiate")
            return function(*args)
        return leaf(node)

    # in post-order with a stack of its own: a sum of thousands of terms is a tree that deep (recursion
    # here raised RecursionError for a constraint of 1,200 terms)
    values: list = []
    stack: list = [(exprs.parse(text), False)]
    while stack:
        node, ready = stack.pop()
        below = children(node)
        if ready or not below:
            args = [values.pop() for _ in below][::-1]
            values.append(combine(node, args))
        else:
            stack.append((node, True))
            stack.extend((child, False) for child in reversed(below))
    return values[0]


def _unwrapped(problem: PlanningProblem, states: list[list[float]]) -> list[list[float]]:
    """The plan's differential states with each periodic one made continuous (no jumps at its seam)."""
    found = [list(states[0])]
    for state in states[1:]:
        row = []
        for k, i in enumerate(problem.differential):
            previous = found[-1][k]
            row.append(previous + problem.difference(i, previous, state[k]) if problem.periodic[i] else state[k])
        found.append(row)
    return found


def _interpolate(times: list[float], states: list[list[float]], t: float) -> list[float]:
    import bisect

    j = min(max(1, bisect.bisect_right(times, t)), len(times) - 1)
    a, b = times[j - 1], times[j]
    w = 0.0 if b <= a else min(1.0, max(0.0, (t - a) / (b - a)))
    return [p + (q - p) * w for p, q in zip(states[j - 1], states[j], strict=True)]


def _straight_target(problem: PlanningProblem, start: list[float], end: list[float]) -> list[float]:
    """Where a straight-line guess goes: the plan's end (inside the goal region), moved onto the
    goal's values of the plain differential configurations the goal names."""
    position = {i: k for k, i in enumerate(problem.differential)}
    target = list(end)
    for i, value in problem.goal:
        if i in position and not problem.periodic[i]:
            target[position[i]] = value
    return target
