"""Point-to-point parking with multiple shooting, from a DCML model to an optimal control.

    .venv/bin/python examples/mpc/park.py --model differential-drive --plot park.png
    .venv/bin/python examples/mpc/park.py --model bart --intervals 30 --plot bart.png

The model file is compiled to CasADi functions (`dcml generate --target casadi`, done here in
memory); the NLP has a state per node and an action per interval, the defect constraints
x_{k+1} = step_rk4(x_k, u_k; p, h) of the generated RK4 step, the action limits of the model
(and its configuration ranges, which keep a heading off its wrap's seam), the start and the goal
as equalities, and minimizes the control effort and its variation. IPOPT (inside CasADi's wheel)
solves it. The optimal piecewise-constant actions are then re-simulated with `dcml.simulation`
(an adaptive solver, independent of the optimizer's RK4) and compared with the optimizer's states.

Needs the `mpc` extra (casadi) and `sim` (NumPy, SciPy, matplotlib). Exit status 0 when the goal
is reached, 1 when IPOPT fails, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Task:
    """A parking task: the model, where it starts and where it must stop (by configuration name)."""

    file: str
    model: str
    start: dict[str, float]
    goal: dict[str, float]
    horizon: float
    intervals: int


#: Starts and goals: the differential drive moves sideways (a parallel-parking manoeuvre, since it
#: cannot translate sideways); BART's body moves 1.5 m forward and 0.8 m to the left, keeping its heading.
TASKS: dict[str, Task] = {
    "differential-drive": Task(
        "differential-drive.dcml",
        "DifferentialDrive",
        {"x": 0.0, "y": 0.0, "theta": 0.0},
        {"x": 0.6, "y": 0.3, "theta": 0.0},
        horizon=4.0,  # short enough that the wheels' speed limits bind
        intervals=40,
    ),
    "bart": Task(
        "bart.dcml",
        "Bart",
        {"x_front": 0.5, "y_front": 0.0, "phi_front": 0.0, "x_rear": -0.5, "y_rear": 0.0, "phi_rear": 0.0},
        {"x": 1.5, "y": 0.8, "theta": math.pi / 4},
        horizon=6.0,
        intervals=30,
    ),
}


@dataclass
class Result:
    task: Task
    status: str
    success: bool
    solve_time: float
    t: list[float]  # node times
    states: list[list[float]]  # optimizer's states at the nodes (N + 1 rows of n)
    actions: list[list[float]]  # one row of m per interval
    simulated: list[list[float]]  # dcml.simulation's states at the node times
    config_names: tuple[str, ...]
    action_names: tuple[str, ...]
    action_bounds: tuple[tuple[float, float], ...]

    def goal_error(self, states: list[list[float]] | None = None) -> float:
        """The largest distance of a goal configuration from its target at the end (angles wrapped)."""
        final = (states or self.states)[-1]
        errors = []
        for name, target in self.task.goal.items():
            i = self.config_names.index(name)
            diff = final[i] - target
            errors.append(abs(math.remainder(diff, 2 * math.pi)) if _angle(name) else abs(diff))
        return max(errors)

    def resimulation_error(self) -> float:
        return max(
            abs(math.remainder(a - b, 2 * math.pi)) if _angle(name) else abs(a - b)
            for row, sim in zip(self.states, self.simulated, strict=True)
            for name, a, b in zip(self.config_names, row, sim, strict=True)
        )

    def limit_use(self) -> float:
        """max |u| / limit over every interval and action (at most 1 when the limits hold)."""
        return max(
            max(v / hi if v > 0 else v / lo for v, (lo, hi) in zip(row, self.action_bounds, strict=True))
            for row in self.actions
        )


def _angle(name: str) -> bool:
    return name.startswith(("theta", "phi"))


def casadi_model(task: Task):
    """The task's model as the generated CasADi module's class, instantiated."""
    import dcml
    from dcml import codegen

    files = codegen.generate(dcml.load(EXAMPLES / task.file), "casadi", source=task.file)
    folder = Path(tempfile.mkdtemp(prefix="dcml-mpc-"))
    codegen.write(files, folder)
    (path,) = folder.glob("*.py")
    spec = importlib.util.spec_from_file_location(f"dcml_mpc_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, task.model)()


def solve(task: Task, intervals: int | None = None, horizon: float | None = None) -> Result:
    """Build and solve the multiple-shooting NLP, then re-simulate its actions."""
    import casadi as ca

    model = casadi_model(task)
    n, m = len(model.CONFIGS), len(model.ACTIONS)
    steps = intervals or task.intervals
    h = (horizon or task.horizon) / steps
    p = model.parameters()
    names = model.CONFIGS
    start = _start(model, task, p)

    opti = ca.Opti()
    X = opti.variable(n, steps + 1)
    U = opti.variable(m, steps)
    step = model.step_rk4.map(steps)  # the step at every interval, one graph node
    opti.subject_to(X[:, 1:] == step(X[:, :-1], U, ca.repmat(p, 1, steps), h)[0])
    opti.subject_to(X[:, 0] == start)
    for name, target in task.goal.items():
        opti.subject_to(X[names.index(name), steps] == target)
    for i, (lo, hi) in enumerate(model.ACTION_BOUNDS):
        opti.subject_to(opti.bounded(lo, U[i, :], hi))
    for i, (lo, hi) in enumerate(model.CONFIG_BOUNDS):
        if math.isfinite(lo) and math.isfinite(hi):
            opti.subject_to(opti.bounded(lo, X[i, :], hi))
    scale = [max(abs(lo), abs(hi)) for lo, hi in model.ACTION_BOUNDS]
    effort = sum(ca.sumsqr(U[i, :] / scale[i]) for i in range(m)) * h
    smooth = sum(ca.sumsqr(ca.diff(U[i, :] / scale[i], 1, 1)) for i in range(m))
    opti.minimize(effort + smooth)
    # a first guess: the straight line from start to goal for the goal's configurations
    goal = [task.goal.get(c, start[i]) for i, c in enumerate(names)]
    for k in range(steps + 1):
        opti.set_initial(X[:, k], [a + (b - a) * k / steps for a, b in zip(start, goal, strict=True)])
    # and a gentle forward action: at u = 0 a wheeled robot's motion does not depend on its
    # heading, so the first linearization would see no way to steer
    for i, (_, hi) in enumerate(model.ACTION_BOUNDS):
        opti.set_initial(U[i, :], 0.2 * hi if math.isfinite(hi) else 0.1)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-10, "max_iter": 500})
    started = time.perf_counter()
    try:
        sol = opti.solve()
        stats, success = sol.stats(), True
        states, actions = sol.value(X), sol.value(U)
    except RuntimeError:  # IPOPT gave up: report its status and the last iterate
        stats, success = opti.stats(), False
        states, actions = opti.debug.value(X), opti.debug.value(U)
    solve_time = time.perf_counter() - started
    states = _rows(states, n, steps + 1)
    # IPOPT meets the bounds only to its constraint tolerance (6.70000006 for a limit of 6.7), which
    # dcml.simulation refuses: the actions are saturated at their limits, as the robot's actuators would
    # be, and the re-simulation below checks that the saturated ones still reach the goal
    actions = [
        [min(max(v, lo), hi) for v, (lo, hi) in zip(row, model.ACTION_BOUNDS, strict=True)]
        for row in _rows(actions, m, steps)
    ]
    times = [k * h for k in range(steps + 1)]
    return Result(
        task,
        stats["return_status"],
        success,
        solve_time,
        times,
        states,
        actions,
        resimulate(task, model, start, actions, times),
        names,
        model.ACTIONS,
        model.ACTION_BOUNDS,
    )


def _start(model, task: Task, p: list[float]) -> list[float]:
    """The start with its algebraic configurations computed (the projection)."""
    y = [task.start.get(c, 0.0) for c in model.CONFIGS]
    return [float(v) for v in model.project(y, [0.0] * len(model.ACTIONS), p).full().ravel()]


def _rows(value, rows: int, cols: int) -> list[list[float]]:
    import numpy as np

    return np.asarray(value, dtype=float).reshape(rows, cols).T.tolist()


def resimulate(task: Task, model, start: list[float], actions: list[list[float]], times: list[float]):
    """The optimal actions as a piecewise-constant schedule, simulated by dcml.simulation (SciPy's
    RK45, tight tolerances) with outputs at the node times."""
    import dcml
    from dcml.simulation import simulate

    dcml_model = dcml.load(EXAMPLES / task.file).model(task.model)
    differential = {d.name for d in dcml_model.differential_configs}
    x0 = {c: v for c, v in zip(model.CONFIGS, start, strict=True) if c in differential}
    schedule = [(t, dict(zip(model.ACTIONS, row, strict=True))) for t, row in zip(times[1:], actions, strict=True)]
    # SciPy's engine: the reference, a solver and code path that share nothing with the NLP's
    run = simulate(dcml_model, x0, schedule, times[-1], outputs=times, rtol=1e-10, atol=1e-12, engine="scipy")
    return run.y.tolist()


def plot(result: Result, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = result.config_names
    xs, ys = ("x", "y")
    fig, (ax, au) = plt.subplots(1, 2, figsize=(11, 4.5))
    for label, rows, style in (("optimizer (RK4 nodes)", result.states, "o"), ("re-simulated", result.simulated, "-")):
        ax.plot([r[names.index(xs)] for r in rows], [r[names.index(ys)] for r in rows], style, label=label, ms=3)
    ax.plot([result.task.goal[xs]], [result.task.goal[ys]], "k*", ms=12, label="goal")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{result.task.model}: parking ({result.status})")
    ax.legend()
    edges = result.t
    for j, name in enumerate(result.action_names):
        values = [row[j] for row in result.actions]
        au.step(edges, [*values, values[-1]], where="post", label=name)
    lo, hi = result.action_bounds[0]
    au.axhline(lo, color="grey", ls="--", lw=0.8)
    au.axhline(hi, color="grey", ls="--", lw=0.8, label="limits")
    au.set_xlabel("t [s]")
    au.set_title("optimal actions (piecewise constant)")
    au.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--model", choices=sorted(TASKS), default="differential-drive")
    parser.add_argument("--intervals", type=int, help="shooting intervals (default: the task's)")
    parser.add_argument("--horizon", type=float, help="time to park [s] (default: the task's)")
    parser.add_argument("--plot", help="write a PNG of the path and the actions")
    args = parser.parse_args(argv)
    if (args.intervals is not None and args.intervals < 1) or (args.horizon is not None and args.horizon <= 0):
        parser.error("--intervals must be at least 1 and --horizon positive")
    try:
        import casadi  # noqa: F401
    except ImportError:
        print("park.py needs CasADi: pip install 'dcml[mpc]'", file=sys.stderr)
        return 2
    result = solve(TASKS[args.model], args.intervals, args.horizon)
    print(f"IPOPT: {result.status} in {result.solve_time:.3f} s ({len(result.actions)} intervals)")
    print(f"goal error: optimizer {result.goal_error():.2e}, re-simulated {result.goal_error(result.simulated):.2e}")
    print(f"re-simulation vs optimizer: max deviation {result.resimulation_error():.2e}")
    print(f"action limits: max |u|/limit = {result.limit_use():.3f}")
    if args.plot:
        plot(result, args.plot)
        print(f"plot: {args.plot}")
    return 0 if result.success else 1


if __name__ == "__main__":
    sys.exit(main())
