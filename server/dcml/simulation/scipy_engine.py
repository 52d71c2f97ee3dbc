"""The reference engine: SciPy's solvers (RK45, DOP853, RK23, LSODA, Radau, BDF) on the generated
Python code, the generated Jacobian given to the implicit ones.

Only the differential configurations are integrated. Every switch of an action schedule starts a
fresh solver, with its own initial step; between switches one solver takes the steps its tolerances
allow, and each requested time is computed from its dense output (`solve_ivp`'s `t_eval`: RK45's
quartic interpolant, DOP853's seventh-order one, ...). With `dense=False` the solver is stepped
exactly onto each requested time instead (a solver is started there again, with the step size it had
reached). NaN or infinity in f stops the run.
"""

from __future__ import annotations

import bisect
import math

from . import methods
from .diagnose import bad_value
from .inputs import MAX_OUTPUTS, MAX_STEPS, RawRun, SimulationInputs
from .simulation_error import SimulationError, describe_state


class NonFinite(Exception):
    """A value that is not finite at (t, y, u): raised inside the right-hand side to stop the solver there."""

    def __init__(self, t: float, y, u) -> None:
        self.t, self.y, self.u = t, y, u


def functions(problem: SimulationInputs, segment: int):
    """(fun, jac) on the differential configurations for one segment of the actions (also for the
    limits' search of a crossing)."""
    import numpy as np

    scalar = problem.scalar()
    inst = scalar.generated
    diff = list(problem.differential)
    n = problem.numeric.n
    acts = problem.actions
    constant = acts.segments[segment].constant
    reads_state = acts.reads_state
    p = problem.numeric.params
    base = problem.y0.tolist()
    current = acts.values(segment, 0.0, base, p, scalar.project) if constant else [0.0] * len(acts.names)
    inst.set_action(current)
    isfinite = math.isfinite

    every = diff == list(range(n))  # no algebraic configuration: z is y, f is dz

    def full(z) -> list[float]:
        if every:
            return z.tolist()
        y = list(base)
        for i, v in zip(diff, z.tolist(), strict=True):
            y[i] = v
        return y

    rhs, array = inst.rhs, np.array

    def fun(t, z):
        y = full(z)
        if not constant:
            current[:] = acts.values(segment, t, y, p, scalar.project)
            inst.set_action(current)
        dy = rhs(t, y)
        # a finite sum has every term finite (an inf or a NaN makes it inf or NaN); an overflow: term by term
        if not isfinite(sum(dy)) and not all(map(isfinite, dy)):
            raise NonFinite(t, y, list(current))
        return array(dy if every else [dy[i] for i in diff])

    if every and constant:  # the common case, called once per evaluation of f: nothing but the rhs and its check

        def fun(t, z):
            y = z.tolist()
            dy = rhs(t, y)
            if not isfinite(sum(dy)) and not all(map(isfinite, dy)):
                raise NonFinite(t, y, list(current))
            return array(dy)

    def jac(t, z):
        y = full(z)
        if not constant:
            inst.set_action(acts.values(segment, t, y, p, scalar.project))
        return np.array(inst.jac(t, y), dtype=float).reshape(n, n)[np.ix_(diff, diff)]

    # A law that reads the state adds du/dy terms the generated Jacobian lacks: SciPy estimates it.
    return fun, (None if reads_state else jac)


def run(problem: SimulationInputs, watch=None) -> RawRun:
    """The run; `watch` (a `limits.Watch`) hears every accepted step, and stops the run when it says so."""
    from scipy import integrate

    solver_class = getattr(integrate, methods.BY_NAME[problem.method].scipy)
    diff = list(problem.differential)
    y = problem.y0.copy()
    rows = _Rows(len(y))
    rows.append(0.0, y)
    steps = nfev = 0
    requested = None if problem.times is None else problem.times.tolist()
    k = 0  # next requested output
    dense = problem.dense and requested is not None
    stopped = False
    for start, end, segment in problem.actions.switches(0.0, problem.t_end):
        if watch is not None and start > 0 and watch.step(start, y, start, y, segment):
            break  # the new segment's actions start outside their limits
        fun, jac = functions(problem, segment)
        options = {"rtol": problem.rtol, "atol": problem.atol}
        if methods.BY_NAME[problem.method].implicit and jac is not None:
            options["jac"] = jac
        t, h = start, None  # h: the step size reached, carried over output times (None: select anew)
        while t < end:
            if requested is not None and not dense:
                while k < len(requested) and requested[k] <= t:
                    k += 1
                bound = min(end, requested[k]) if k < len(requested) else end
            else:
                bound = end
            first = None if h is None else min(h, bound - t)
            solver = None
            try:
                solver = solver_class(fun, t, y[diff], bound, first_step=first, **options)
                while solver.status == "running":
                    before = None
                    if watch is not None:  # y holds the start of this solver's run: the step's start is solver.y
                        before = (float(solver.t), y.copy())
                        before[1][diff] = solver.y
                    message = solver.step()
                    if solver.status == "failed":
                        y[diff] = solver.y
                        raise bad_value(problem, "scipy", float(solver.t), y, str(message))
                    steps += 1
                    if steps >= MAX_STEPS or (requested is None and steps >= MAX_OUTPUTS):
                        raise _too_long(problem, steps, float(solver.t), requested is None)
                    if before is not None:
                        after = y.copy()
                        after[diff] = solver.y
                        stopped = watch.step(before[0], before[1], float(solver.t), after, segment)
                    if dense and k < len(requested) and requested[k] <= solver.t:
                        # also after a step that left a limit: `simulate` keeps those before the crossing
                        k = _interpolated(solver, requested, problem.times, k, y, diff, rows)
                    if stopped:
                        break
                    if requested is None:
                        y[diff] = solver.y
                        rows.append(float(solver.t), y)
            except NonFinite as stop:
                raise bad_value(problem, "scipy", stop.t, stop.y, "nonfinite", u=stop.u) from None
            except SimulationError:
                raise
            except (ValueError, ArithmeticError) as error:  # e.g. an implicit method's LU of a Jacobian with inf
                at = float(solver.t) if solver is not None else t
                if solver is not None:
                    y[diff] = solver.y
                entry = _nonfinite_entry(problem, jac, at, y[diff]) if jac is not None else None
                if entry is None:
                    raise bad_value(problem, "scipy", at, y, f"{problem.method} failed: {error}") from None
                equation, text = entry
                state = problem.state(y)
                raise SimulationError(
                    f"scipy: {problem.method} needs the Jacobian, and {text} at t={at:.9g} ({describe_state(state)});"
                    " the model is not differentiable there: use an explicit method (RK45, DOP853) or change it",
                    equation=equation,
                    time=at,
                    state=state,
                ) from None
            nfev += solver.nfev
            if stopped:
                break
            y[diff] = solver.y
            t = float(solver.t)
            h = getattr(solver, "h_abs", None) or solver.step_size
            if requested is not None and k < len(requested) and t >= requested[k]:
                rows.append(t, y)
                k += 1
        if stopped:
            break
    t_out, y_out = rows.arrays()
    return RawRun(t_out, y_out, steps, nfev)


def _interpolated(solver, requested: list[float], times, k: int, y, diff: list[int], rows: _Rows) -> int:
    """The requested times (a list, and the same as an array) from k on that the solver's last step
    reached, from its dense output (the step's end as the solver has it), appended to rows (y: every
    configuration, the differential ones overwritten); the next requested index."""
    t = float(solver.t)
    stop = bisect.bisect_right(requested, t, k)
    inside = stop - 1 if requested[stop - 1] == t else stop
    block = rows.claim(times[k:stop])  # written in place
    every = len(diff) == len(y)
    if not every:
        block[:] = y
    if inside > k:
        values = solver.dense_output()(times[k:inside]).T
        if every:
            block[: inside - k] = values
        else:
            block[: inside - k, diff] = values
    if inside < stop:
        block[-1, diff] = solver.y
    return stop


class _Rows:
    """The outputs in two NumPy arrays that double as they fill (a list of one array per step took
    about 180 bytes a row for three configurations, 900 MB at the bound on outputs)."""

    def __init__(self, n: int) -> None:
        import numpy as np

        self.t, self.y, self.count = np.empty(256), np.empty((256, n)), 0

    def append(self, t: float, y) -> None:
        import numpy as np

        if self.count == len(self.t):
            self.t = np.resize(self.t, 2 * len(self.t))
            self.y = np.resize(self.y, (2 * len(self.y), self.y.shape[1]))
        self.t[self.count] = t
        self.y[self.count] = y
        self.count += 1

    def claim(self, t):
        """Rows at the times t: their states, (len(t), n), for the caller to fill in place."""
        import numpy as np

        start = self.count
        need = start + len(t)
        if need > len(self.t):
            size = max(need, 2 * len(self.t))
            self.t = np.resize(self.t, size)
            self.y = np.resize(self.y, (size, self.y.shape[1]))
        self.t[start:need] = t
        self.count = need
        return self.y[start:need]

    def arrays(self):
        return self.t[: self.count].copy(), self.y[: self.count].copy()


def _too_long(problem: SimulationInputs, steps: int, t: float, every_step: bool) -> SimulationError:
    """The error for a run stopped by its bound on steps (and so on memory), as the native engine's."""
    if every_step:
        return SimulationError(
            f"scipy: more than {MAX_OUTPUTS:,} outputs by t={t:.6g} of t_end={problem.t_end:g} (every step of the"
            " solver is one without an output step): give an output step (--dt, outputs=…) or a shorter t_end"
        )
    return SimulationError(
        f"scipy: {steps:,} steps reached only t={t:.6g} of t_end={problem.t_end:g}: give a shorter t_end"
        " (or looser tolerances)"
    )


def _nonfinite_entry(problem: SimulationInputs, jac, t: float, z) -> tuple[str, str] | None:
    """The first entry of the Jacobian that is not finite at (t, z): (its equation, `its ∂d(y)/∂x
    is -inf`), or None."""
    import numpy as np

    names = [problem.config_names[i] for i in problem.differential]
    try:
        with np.errstate(all="ignore"):
            matrix = np.asarray(jac(t, z), dtype=float)
    except (ValueError, ArithmeticError):
        return None
    for (row, column), value in np.ndenumerate(matrix):
        if not np.isfinite(value):
            return f"d({names[row]})", f"its ∂d({names[row]})/∂{names[column]} is {value}"
    return None
