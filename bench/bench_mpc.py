"""Benchmarks of the CasADi target and the MPC example (figures in bench/README.md, "MPC"), each a
ratio against a baseline measured in the same run (the machine is shared and noisy: absolute
times are for the record only).

    python bench/bench_mpc.py            # all rows
    python bench/bench_mpc.py --quick    # fewer repetitions

Rows, on the differential drive and BART of `examples/`:
1. the generated `rhs` and `step_rk4` (y⁺ with both sensitivities) evaluated numerically over
   N = 10^4 states at once (`Function.map`), vs the same equations written by hand in CasADi (SX,
   BART's chain rule for the body pose included, RK4 over it, the projection and wrap after it,
   sensitivities by `ca.jacobian`); both are checked equal first;
2. the parking NLP of `examples/mpc/park.py` (IPOPT): solve time (median of the runs), and the
   time from the model file to the functions (generate the module, import it, build them; the
   model's symbolic lowering is kept per process, so this is the warm figure).
Needs casadi (the `mpc` extra).
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
N = 10_000


def _park():
    spec = importlib.util.spec_from_file_location("dcml_bench_park", ROOT / "examples" / "mpc" / "park.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def _wrap(ca, v, lo: float = -math.pi, hi: float = math.pi):
    period = hi - lo
    return lo + ca.fmod(ca.fmod(v - lo, period) + period, period)


def hand_differential_drive(ca):
    """f, the RK4 step with its wrap, by hand."""
    x, y, th = (ca.SX.sym(s) for s in ("x", "y", "theta"))
    ul, ur = ca.SX.sym("u_l"), ca.SX.sym("u_r")
    L, r = ca.SX.sym("L"), ca.SX.sym("r")
    Y, U, P = ca.vertcat(x, y, th), ca.vertcat(ul, ur), ca.vertcat(L, r)
    f = ca.vertcat(r / 2 * (ul + ur) * ca.cos(th), r / 2 * (ul + ur) * ca.sin(th), r / L * (ur - ul))
    return Y, U, P, ca.Function("f", [Y, U, P], [f]), lambda z: ca.vertcat(z[0], z[1], _wrap(ca, z[2]))


def hand_bart(ca):
    names = ("x", "y", "theta", "x_front", "y_front", "phi_front", "x_rear", "y_rear", "phi_rear")
    Y = ca.vertcat(*(ca.SX.sym(s) for s in names))
    U = ca.vertcat(*(ca.SX.sym(s) for s in ("left_f_s", "right_f_s", "left_r_s", "right_r_s")))
    P = ca.vertcat(*(ca.SX.sym(s) for s in ("tt_wheel_half_axis", "tt_wheel_radius", "tt_steer_offset")))
    a, rad, off = P[0], P[1], P[2]
    k = off / a

    def unit(phi, left, right):
        c, s = ca.cos(phi), ca.sin(phi)
        return (
            rad / 2 * ((c - k * s) * right + (c + k * s) * left),
            rad / 2 * ((s + k * c) * right + (s - k * c) * left),
            rad / (2 * a) * (right - left),
        )

    xf, yf, pf = unit(Y[5], U[0], U[1])
    xr, yr, pr = unit(Y[8], U[2], U[3])
    dx, dy = Y[4] - Y[7], Y[3] - Y[6]
    dtheta = ((xf - xr) * -dx + (yf - yr) * dy) / (dx * dx + dy * dy)  # d/dt atan2(dy_, dx_) by hand
    f = ca.vertcat((xf + xr) / 2, (yf + yr) / 2, dtheta, xf, yf, pf, xr, yr, pr)

    def project(z):
        phi_f, phi_r = _wrap(ca, z[5]), _wrap(ca, z[8])
        theta = _wrap(ca, ca.atan2(z[4] - z[7], z[3] - z[6]) + math.pi / 4)
        return ca.vertcat((z[3] + z[6]) / 2, (z[4] + z[7]) / 2, theta, z[3], z[4], phi_f, z[6], z[7], phi_r)

    return Y, U, P, ca.Function("f", [Y, U, P], [f]), project


def hand_step(ca, Y, U, P, f, project):
    h = ca.SX.sym("h")
    k1 = f(Y, U, P)
    k2 = f(Y + h / 2 * k1, U, P)
    k3 = f(Y + h / 2 * k2, U, P)
    k4 = f(Y + h * k3, U, P)
    nxt = project(Y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
    return ca.Function("step", [Y, U, P, h], [nxt, ca.jacobian(nxt, Y), ca.jacobian(nxt, U)])


def _best(fn, repeat: int) -> float:
    fn()
    times = []
    for _ in range(repeat):
        started = time.perf_counter()
        fn()
        times.append(time.perf_counter() - started)
    return min(times)


def evaluation_rows(park, repeat: int) -> list[str]:
    import casadi as ca

    rows = []
    for key, hand in (("differential-drive", hand_differential_drive), ("bart", hand_bart)):
        task = park.TASKS[key]
        model = park.casadi_model(task)
        Y, U, P, f, project = hand(ca)
        step = hand_step(ca, Y, U, P, f, project)
        rng = np.random.default_rng(1)
        n, m = len(model.CONFIGS), len(model.ACTIONS)
        states = rng.uniform(-1, 1, (n, N))
        states = np.array(model.project.map(N)(states, np.zeros((m, N)), np.tile(model.parameters(), (N, 1)).T))
        actions = rng.uniform(-3, 3, (m, N))
        params = np.tile(model.parameters(), (N, 1)).T
        pairs = (("rhs", model.rhs, f, (states, actions, params)), ("step_rk4", model.step_rk4, step, None))
        for name, ours, theirs, args in pairs:
            args = args or (states, actions, params, 0.05)
            mapped_ours, mapped_theirs = ours.map(N), theirs.map(N)
            a = [np.array(v) for v in ca_list(mapped_ours(*args))]
            b = [np.array(v) for v in ca_list(mapped_theirs(*args))]
            error = max(float(np.max(np.abs(x - y))) for x, y in zip(a, b, strict=True))
            t_ours = _best(lambda f=mapped_ours, a=args: f(*a), repeat)
            t_theirs = _best(lambda f=mapped_theirs, a=args: f(*a), repeat)
            rows.append(
                f"| {task.model} `{name}` at N = 10^4 | {t_ours / t_theirs:.2f}× "
                f"({t_ours * 1e3:.2f} ms vs {t_theirs * 1e3:.2f} ms; equal to {error:.0e}) |"
            )
    return rows


def ca_list(value) -> list:
    return list(value) if isinstance(value, tuple | list) else [value]


def solve_rows(park, runs: int) -> list[str]:
    rows = []
    for key in ("differential-drive", "bart"):
        task = park.TASKS[key]
        builds, solves = [], []
        for _ in range(runs):
            started = time.perf_counter()
            park.casadi_model(task)
            builds.append(time.perf_counter() - started)
            result = park.solve(task)
            assert result.success, result.status
            solves.append(result.solve_time)
        rows.append(
            f"| parking {task.model}, {task.intervals} intervals ({len(park.casadi_model(task).CONFIGS)} states) | "
            f"solve {statistics.median(solves) * 1e3:.0f} ms; model file → functions "
            f"{statistics.median(builds) * 1e3:.0f} ms | goal error {result.goal_error():.0e}, "
            f"re-simulation {result.resimulation_error():.0e} |"
        )
    return rows


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args()
    try:
        import casadi  # noqa: F401
    except ImportError:
        print("bench_mpc needs casadi: pip install 'dcml[mpc]'", file=sys.stderr)
        return 2
    park = _park()
    print("| row | generated / by hand |\n|---|---|")
    for row in evaluation_rows(park, 3 if args.quick else 15):
        print(row)
    print("\n| NLP | time (median) | check |\n|---|---|---|")
    for row in solve_rows(park, 3 if args.quick else 5):
        print(row)
    return 0


if __name__ == "__main__":
    sys.exit(main())
