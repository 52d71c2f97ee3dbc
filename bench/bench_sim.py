"""Benchmarks of the simulation layer (targets and figures in bench/README.md), each printed as a
ratio against its baseline measured in the same run (this machine is shared and noisy: absolute
times are for the record only; each figure is the best of several repetitions, timed in processor
time of the calling thread (`time.thread_time`), which leaves out the time other jobs hold the cores
and the time NumPy's BLAS threads spin after a call — `process_time` counted those, and inflated
both sides of the ratio by up to 1.6×).

    python bench/bench_sim.py            # every row
    python bench/bench_sim.py --dense    # row 2 alone
    python bench/bench_sim.py --peers    # row 0 alone
    python bench/bench_sim.py --methods  # row 0b alone
    python bench/bench_sim.py --quick    # fewer repetitions, a smaller batch

Rows, on the paper's BART model (9 configurations, 3 algebraic) with the values of examples/bart.dcml:
1. `simulate(..., engine="native")` for 10 s at rtol 1e-8 (outputs at the solver's steps) vs
   `scipy.integrate.solve_ivp(RK45)` on the generated Python `rhs` over the whole state, same
   tolerances: target ≥ 50×; the final states are compared too. The figure is the WARM call: the
   whole `simulate()` as a caller makes it again with the same model (every input checked, the
   start computed, the outputs projected; the compiled model, the checked actions and the loaded
   library come from the model's cache). Also printed: the C call alone (`Trajectory.wall_time`)
   and the COLD first call of a fresh process (model checked beforehand; generating the model's
   code and loading the library from the disk cache included), and with an empty library cache
   (compiling included).
2. Output times (`simulate(..., outputs=0.1)`: 101 outputs over 10 s, rtol 1e-8, atol 1e-10), on BART and
   the differential drive: the native engine with `dense=True` (the default: RK45's free interpolant) vs
   `dense=False` (a step landing on each output), their evaluations of f against `solve_ivp(RK45,
   t_eval=…)` over the same differential configurations (target ≤ 1.2×); and `engine="scipy"` vs that
   direct `solve_ivp` with the generated rhs (target ≤ 1.1×). `--dense` runs this row alone.
3. `propagate` of 10^4 states × 1000 RK4 steps: the NumPy path vs a hand-written NumPy RK4 of the
   same equations with the same projection (target ≤ 1.2×), and the native path vs the NumPy path
   (target ≥ 3× faster): on one thread (processor time), and as `propagate` runs it by default,
   its rows split over the processors the process may use (wall time on both sides: the other
   threads' time is not the calling thread's). One thread of C is bound by glibc's scalar sin and
   cos, NumPy's by its SIMD ones (AVX-512 here): about 3× apart. The floor: 4 rhs calls per step
   and state × one generated C rhs call (timed in C).
0. (`--peers` alone) the native engine, RK45 and DOP853, beside its peers, each with its evaluations of f
   and the floor (bench/sim_peers.py): SciPy RK45 and DOP853, numbalsoda's DOP853 on a numba cfunc,
   CasADi's cvodes and `rk` over the generated CasADi functions; a missing peer is skipped with a line.
0b. (`--methods` alone) the native RK45 vs DOP853 at rtol 1e-6, 1e-8 (the default) and 1e-10 on both models:
   CPU per warm call, the C call, steps and evaluations.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "server"))

import dcml  # noqa: E402
import dcml.numeric  # noqa: E402
from dcml.simulation import propagate, simulate  # noqa: E402

PARAMS = {"tt_wheel_half_axis": 0.2, "tt_wheel_radius": 0.1, "tt_steer_offset": 0.05}
X0 = {"x_front": 0.5, "y_front": 0.0, "phi_front": 0.0, "x_rear": -0.5, "y_rear": 0.0, "phi_rear": 0.0}
U = {"left_f_s": 2.0, "right_f_s": 9.0, "left_r_s": 9.0, "right_r_s": 1.0}  # the units turning, apart


def best(fn, repeat: int, number: int = 1) -> tuple[float, object]:
    """The least processor time of `repeat` runs of `number` calls, per call (and the last result)."""
    times, result = [], None
    for _ in range(repeat):
        start = time.thread_time()
        for _ in range(number):
            result = fn()
        times.append((time.thread_time() - start) / number)
    return min(times), result


COLD = """
import sys, time
sys.path.insert(0, {server!r})
import dcml
from dcml.simulation import simulate
bart = dcml.load({path!r}).model("Bart")
start = time.perf_counter()
simulate(bart, {x0!r}, {u!r}, 10.0, params={params!r}, engine="native")
print(time.perf_counter() - start)
"""


def cold(empty_cache: bool) -> float:
    """Seconds of the first `simulate` in a fresh process (wall time), the library cache kept or empty."""
    import os
    import subprocess
    import tempfile

    code = COLD.format(
        server=str(ROOT / "server"), path=str(ROOT / "examples" / "bart.dcml"), x0=X0, u=U, params=PARAMS
    )
    with tempfile.TemporaryDirectory() as folder:
        env = {**os.environ, **({"XDG_CACHE_HOME": folder} if empty_cache else {})}
        done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return float(done.stdout.split()[-1])


def row_simulate(bart, repeat: int) -> None:
    import dcml.numeric
    from scipy.integrate import solve_ivp

    sys_ = dcml.numeric.compile(bart, PARAMS)
    tr0 = simulate(bart, X0, U, 10.0, params=PARAMS, engine="native")  # builds (or loads) the library
    y0 = tr0.y[0]
    fun, _ = sys_.ode([U[a.name] for a in bart.actions])

    def warm():
        return simulate(bart, X0, U, 10.0, params=PARAMS, engine="native", rtol=1e-8)

    for _ in range(200):  # warm: the processor's caches and branch predictors too, not only the model's
        warm()
    t_native, tr = best(warm, repeat, 100)
    t_scipy, sol = best(lambda: solve_ivp(fun, (0, 10.0), y0, method="RK45", rtol=1e-8, atol=1e-10), repeat)
    # positions only: the trajectory reports angles wrapped into [-pi, pi), solve_ivp does not
    positions = [bart.state_index(n) for n in ("x_front", "y_front", "x_rear", "y_rear")]
    gap = np.abs(tr.y[-1, positions] - sol.y[positions, -1]).max()
    engine_only = min(warm().wall_time for _ in range(repeat * 20))
    first, first_empty = cold(False), cold(True)
    print(
        f"simulate BART 10 s rtol 1e-8 ({tr.steps} steps, {tr.nfev} f; solve_ivp {sol.nfev} f; final positions"
        f" differ by {gap:.1e}):\n"
        f"  warm simulate() end to end: {t_native * 1e6:.0f} us vs solve_ivp RK45 {t_scipy * 1e3:.2f} ms:"
        f" {t_scipy / t_native:.0f}x  [target >= 50x]\n"
        f"  the C call alone (Trajectory.wall_time, wall): {engine_only * 1e6:.0f} us: {t_scipy / engine_only:.0f}x\n"
        f"  cold first call in a fresh process (wall): {first * 1e3:.0f} ms with the library on disk,"
        f" {first_empty * 1e3:.0f} ms compiling it"
    )


DRIVE_X0, DRIVE_U = {"x": 0.0, "y": 0.0, "theta": 0.0}, {"u_l": 2.0, "u_r": 3.0}


def direct_rhs(m, params, actions, start):
    """(rhs over the differential configurations of m, their start): the generated Python rhs with
    the actions held, the algebraic configurations as in `start` (they do not enter f)."""
    import dcml.numeric

    fun, _ = dcml.numeric.compile(m, params).ode([actions[a.name] for a in m.actions])
    diff = [i for i, c in enumerate(m.configs) if not m.is_algebraic(c.name)]
    if len(diff) == len(m.configs):
        return fun, np.array(start, dtype=float)
    base = np.array(start, dtype=float)

    def rhs(t, z):
        y = base.copy()
        y[diff] = z
        return np.asarray(fun(t, y))[diff]

    return rhs, base[diff]


def scipy_problem(m, x0, u, params):
    """The checked problem with its start as `simulate(engine="scipy", outputs=0.1)` runs it."""
    from dcml.simulation.engine import _setup

    setup = _setup(m, u, 10.0, params, "auto", 1e-8, 1e-10, 0.1, "scipy", "stop")
    return setup.problem.at(x0).start()


def scipy_run(problem):
    """SciPy's engine alone (`scipy_engine.run`): no checks, no trajectory."""
    from dcml.simulation.scipy_engine import run

    return run(problem)


def _two_models() -> dict:
    """BART and the differential drive: (model, x0, actions, params) by name."""
    return {
        "BART": (dcml.load(ROOT / "examples" / "bart.dcml").model("Bart"), X0, U, PARAMS),
        "differential drive": (
            dcml.load(ROOT / "examples" / "differential-drive.dcml").model("DifferentialDrive"), DRIVE_X0, DRIVE_U,
            None,
        ),
    }  # fmt: skip


def row_dense(repeat: int) -> None:
    from scipy.integrate import solve_ivp

    cases = _two_models()
    t_eval = np.linspace(0.0, 10.0, 101)
    for name, (m, x0, u, params) in cases.items():

        def sim(engine: str, dense: bool = True, m=m, x0=x0, u=u, params=params):
            return simulate(m, x0, u, 10.0, params=params, engine=engine, outputs=0.1, dense=dense)

        start = sim("native").y[0]
        rhs, z0 = direct_rhs(m, params, u, start)

        def direct(rhs=rhs, z0=z0):
            return solve_ivp(rhs, (0.0, 10.0), z0, method="RK45", rtol=1e-8, atol=1e-10, t_eval=t_eval)

        for _ in range(200):
            sim("native")
            sim("native", False)
        t_dense, dense = best(lambda sim=sim: sim("native"), repeat, 100)
        t_land, land = best(lambda sim=sim: sim("native", False), repeat, 100)
        t_direct, ref = best(direct, repeat, 5)
        t_scipy, via = best(lambda sim=sim: sim("scipy"), repeat, 5)
        gap = np.abs(dense.y - land.y).max()
        # the engines' runs alone (`Trajectory.wall_time`, wall clock): the C call; SciPy's solver loop
        c_dense = min(sim("native").wall_time for _ in range(repeat * 20))
        c_land = min(sim("native", False).wall_time for _ in range(repeat * 20))
        problem = scipy_problem(m, x0, u, params)
        run_scipy, _ = best(lambda problem=problem: scipy_run(problem), repeat, 5)
        print(
            f"simulate {name} 10 s, 101 outputs, rtol 1e-8: warm native dense {t_dense * 1e6:.0f} us"
            f" ({dense.nfev} f), landing {t_land * 1e6:.0f} us ({land.nfev} f): {t_land / t_dense:.2f}x;"
            f" solve_ivp RK45 t_eval {ref.nfev} f: dense {dense.nfev / ref.nfev:.2f}x, landing"
            f" {land.nfev / ref.nfev:.2f}x its evaluations [target <= 1.2x]; outputs differ by {gap:.1e}\n"
            f"  the C call alone (wall): dense {c_dense * 1e6:.0f} us, landing {c_land * 1e6:.0f} us:"
            f" {c_land / c_dense:.2f}x\n"
            f"  engine='scipy' {t_scipy * 1e3:.2f} ms ({via.nfev} f) vs direct solve_ivp {t_direct * 1e3:.2f} ms:"
            f" {t_scipy / t_direct:.2f}x  [target <= 1.1x]; its solver loop alone {run_scipy * 1e3:.2f} ms:"
            f" {run_scipy / t_direct:.2f}x"
        )


def row_peers(repeat: int) -> None:
    """The native engine beside its peers on one problem each, in this run (bench/sim_peers.py)."""
    import sim_peers as peers
    from scipy.integrate import solve_ivp

    cases = [
        peers.Case("BART", ROOT / "examples" / "bart.dcml", None, X0, U, PARAMS),
        peers.Case("differential drive", ROOT / "examples" / "differential-drive.dcml", None, DRIVE_X0, DRIVE_U, None),
    ]
    for case in cases:
        case.model = dcml.load(case.path).models[0]
        m = case.model
        natives = peers.native_runs(case, repeat)  # {"RK45": (seconds, trajectory), "DOP853": ...}
        t_native, tr = natives["RK45"]
        start = tr.y[0]
        diff = [i for i, c in enumerate(m.configs) if not m.is_algebraic(c.name)]
        params = list(dcml.numeric.compile(m, case.params).params)
        u = [case.u[a.name] for a in m.actions]
        rhs, z0 = direct_rhs(m, case.params, case.u, start)
        reference = tr.y[-1, diff]
        rows = [(f"native simulate (warm, dense), {method}", *natives[method], None) for method in natives]
        rows = [(name, seconds, run.nfev, run.y[-1, diff]) for name, seconds, run, _ in rows]
        for method in ("RK45", "DOP853"):
            t, sol = best(
                lambda method=method, rhs=rhs, z0=z0: solve_ivp(
                    rhs, (0.0, 10.0), z0, method=method, rtol=1e-8, atol=1e-10, t_eval=peers.T_EVAL
                ),
                max(2, repeat // 2),
                3,
            )
            rows.append((f"solve_ivp {method} (generated Python rhs)", t, sol.nfev, sol.y[:, -1]))
        skipped = []
        found = peers.numbalsoda_row(case, params, u, z0, repeat)
        if isinstance(found, str):
            skipped.append(f"numbalsoda DOP853: skipped ({found})")
        else:
            rows.append(("numbalsoda DOP853 (numba cfunc)", *found))
        for plugin, got in peers.casadi_rows(case, params, u, start, diff, max(2, repeat // 2)).items():
            if isinstance(got, str):
                skipped.append(f"CasADi {plugin}: skipped ({got})")
            else:
                rows.append((f"CasADi {plugin} (generated casadi functions)", *got))
        ns = peers.c_rhs_ns(case, params, u)
        ns_run = peers.c_rhs_ns(case, params, u, peers.run_states(case, natives["DOP853"][1]))
        print(f"{case.name}, 10 s, 101 outputs, rtol 1e-8, atol 1e-10 (CPU per call, best of {repeat}):")
        print("  | peer | µs | native RK45 / peer | native DOP853 / peer | evaluations of f | final vs native RK45 |")
        wrapped = np.asarray(dcml.numeric.compile(m, case.params).periodic)[diff]
        t_dop853 = natives["DOP853"][0]
        for name, seconds, evaluations, final in rows:
            difference = np.asarray(final, dtype=float) - reference
            difference[wrapped] = np.remainder(difference[wrapped] + math.pi, 2 * math.pi) - math.pi  # angles wrap
            gap = float(np.abs(difference).max())
            count = "—" if evaluations is None else f"{evaluations}"
            print(
                f"  | {name} | {seconds * 1e6:.1f} | {t_native / seconds:.2f}× | {t_dop853 / seconds:.2f}× | {count}"
                f" | {gap:.1e} |"
            )
        for line in skipped:
            print(f"  {line}")
        nb = next((r for r in rows if r[0].startswith("numbalsoda")), None)
        for method, (seconds, run) in natives.items():
            scipy_row = next(r for r in rows if r[0].startswith(f"solve_ivp {method}"))
            line = f"  native {method}: evaluations {run.nfev} / solve_ivp {method}'s {scipy_row[2]} = "
            line += f"{run.nfev / scipy_row[2]:.2f}×" + (" [target <= 1.2x]" if method == "RK45" else "")
            if ns is None:
                line += "; the floor: skipped (no working gcc)"
            else:
                floor = run.nfev * ns * 1e-9
                line += f"; the floor {run.nfev} × {ns:.1f} ns = {floor * 1e6:.1f} µs: {seconds / floor:.1f}×"
                line += " [target <= 3x]"
            if ns_run is not None:
                own = run.nfev * ns_run * 1e-9
                line += f" (at the run's own states, {ns_run:.1f} ns a call: {seconds / own:.1f}×)"
            if nb is not None:
                line += f"; / numbalsoda DOP853 {seconds / nb[1]:.2f}× [target <= 1.0x]"
            print(line)


def row_methods(repeat: int) -> None:
    """The native engine's two adaptive methods side by side (RK45, the default, and DOP853) on BART and the
    differential drive, 101 outputs, at three tolerances (rtol 1e-8 with atol 1e-10 is `simulate`'s default):
    CPU per warm call, the C call alone (`Trajectory.wall_time`), steps and evaluations of f."""
    cases = _two_models()
    print("native RK45 vs DOP853, 10 s, 101 outputs (CPU per warm call; C call; steps; evaluations of f):")
    print("  | model | rtol, atol | RK45 | DOP853 | RK45 / DOP853 |")
    for name, (m, x0, u, params) in cases.items():
        for rtol in (1e-6, 1e-8, 1e-10):
            found = {}
            for method in ("RK45", "DOP853"):

                def run(method=method, rtol=rtol, m=m, x0=x0, u=u, params=params):
                    return simulate(
                        m, x0, u, 10.0, params=params, engine="native", outputs=0.1, method=method, rtol=rtol,
                        atol=rtol / 100,
                    )  # fmt: skip

                for _ in range(200):
                    run()
                seconds, tr = best(run, repeat, 100)
                found[method] = seconds, min(run().wall_time for _ in range(repeat * 50)), tr
            cells = [f"{s * 1e6:.1f} µs (C {c * 1e6:.1f}; {r.steps} steps, {r.nfev} f)" for s, c, r in found.values()]
            ratio = found["RK45"][0] / found["DOP853"][0]
            print(f"  | {name} | {rtol:g}, {rtol / 100:g} | {cells[0]} | {cells[1]} | {ratio:.2f}× |")


def hand_rk4(X, U, dt: float, steps: int, p) -> np.ndarray:
    """BART's equations and projection written by hand in NumPy, RK4 over the whole state."""
    a, r, s = p
    k = s / a

    def f(X):
        pf, pr = X[:, 5], X[:, 8]
        lf, rf, lr, rr = U[:, 0], U[:, 1], U[:, 2], U[:, 3]
        cf, sf, cr, sr = np.cos(pf), np.sin(pf), np.cos(pr), np.sin(pr)
        dxf = r / 2 * ((cf - k * sf) * rf + (cf + k * sf) * lf)
        dyf = r / 2 * ((sf + k * cf) * rf + (sf - k * cf) * lf)
        dxr = r / 2 * ((cr - k * sr) * rr + (cr + k * sr) * lr)
        dyr = r / 2 * ((sr + k * cr) * rr + (sr - k * cr) * lr)
        ddx, ddy = X[:, 3] - X[:, 6], X[:, 4] - X[:, 7]
        dtheta = (ddx * (dyf - dyr) - ddy * (dxf - dxr)) / (ddx * ddx + ddy * ddy)
        out = np.empty_like(X)
        out[:, 0] = (dxf + dxr) / 2
        out[:, 1] = (dyf + dyr) / 2
        out[:, 2] = dtheta
        out[:, 3], out[:, 4], out[:, 5] = dxf, dyf, r / (2 * a) * (rf - lf)
        out[:, 6], out[:, 7], out[:, 8] = dxr, dyr, r / (2 * a) * (rr - lr)
        return out

    def wrap(v):
        return np.fmod(2 * math.pi + np.fmod(math.pi + v, 2 * math.pi), 2 * math.pi) - math.pi

    def project(X):
        X = X.copy()
        X[:, 0] = (X[:, 3] + X[:, 6]) / 2
        X[:, 1] = (X[:, 4] + X[:, 7]) / 2
        X[:, 2] = wrap(np.arctan2(X[:, 4] - X[:, 7], X[:, 3] - X[:, 6]) + math.pi / 4)
        X[:, 5], X[:, 8] = wrap(X[:, 5]), wrap(X[:, 8])
        return X

    X = project(X)
    for _ in range(steps):
        k1 = f(X)
        k2 = f(X + 0.5 * dt * k1)
        k3 = f(X + 0.5 * dt * k2)
        k4 = f(X + dt * k3)
        X = project(X + dt / 6 * (k1 + 2 * (k2 + k3) + k4))
    return X


def best_wall(fn, repeat: int) -> tuple[float, object]:
    """The least wall time of `repeat` calls (for work spread over threads, which the calling
    thread's processor time leaves out), and the last result."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return min(times), result


def row_propagate(bart, n: int, steps: int, repeat: int) -> None:
    from dcml.simulation import native

    rng = np.random.default_rng(0)
    X = np.zeros((n, 9))
    X[:, 3:9] = rng.normal(size=(n, 6))
    X[:, 3] += 1.0
    Uarr = rng.uniform(-10, 10, size=(n, 4))
    p = tuple(PARAMS.values())
    propagate(bart, X[:2], Uarr[:2], 0.01, 1, params=PARAMS, engine="native")  # build outside the clock

    def run(engine: str, threads: int | None = 1):
        return propagate(bart, X, Uarr, 0.01, steps, params=PARAMS, engine=engine, threads=threads)

    t_hand, ref = best(lambda: hand_rk4(X, Uarr, 0.01, steps, p), repeat)
    t_numpy, got = best(lambda: run("numpy"), repeat)
    t_native, nat = best(lambda: run("native"), repeat)
    # the default: the rows split over the processors the process may use (wall time, both sides)
    threads = native.batch_threads(n, steps)
    w_numpy, _ = best_wall(lambda: run("numpy"), repeat)
    w_default, spread = best_wall(lambda: run("native", None), repeat)
    print(
        f"propagate {n} x {steps} RK4: hand-written NumPy {t_hand:.2f} s, NumPy path {t_numpy:.2f} s "
        f"({t_numpy / t_hand:.2f}x the hand-written; target <= 1.2x), native on one thread {t_native:.2f} s "
        f"({t_numpy / t_native:.1f}x faster than NumPy)\n"
        f"  native by default ({threads} thread{'s' if threads > 1 else ''}, wall) {w_default:.2f} s vs NumPy (wall)"
        f" {w_numpy:.2f} s: {w_numpy / w_default:.1f}x faster  [target >= 3x]\n"
        f"  [max differences: NumPy vs hand {np.abs(got - ref).max():.1e}, native vs NumPy"
        f" {np.abs(nat - got).max():.1e}, threads vs one {np.abs(spread - nat).max():.1e}]"
    )
    import sim_peers as peers

    case = peers.Case("BART", ROOT / "examples" / "bart.dcml", bart, {}, {}, PARAMS)
    ns = peers.c_rhs_ns(case, list(p), [1.0, 2.0, 1.5, -0.5])
    if ns is not None:  # RK4: four rhs calls per step and state, the rows split over the threads
        floor = n * steps * 4 * ns * 1e-9
        print(
            f"  the floor: {n} x {steps} x 4 rhs calls x {ns:.1f} ns = {floor:.2f} s on one thread: native one thread"
            f" {t_native / floor:.2f}x, by default {w_default / (floor / threads):.2f}x the floor over {threads}"
            " threads [target <= 2.5x]"
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--dense", action="store_true", help="the output-times row alone")
    parser.add_argument("--peers", action="store_true", help="the peers row alone")
    parser.add_argument("--methods", action="store_true", help="the native RK45 vs DOP853 row alone")
    args = parser.parse_args()
    bart = dcml.load(ROOT / "examples" / "bart.dcml").model("Bart")  # with values and periodic angles
    repeat = 2 if args.quick else 5
    if args.methods:
        row_methods(repeat * 2)
        return
    row_peers(repeat * 2)
    if args.peers:
        return
    row_methods(repeat * 2)
    row_dense(repeat * 2)
    if args.dense:
        return
    row_simulate(bart, repeat * 2)
    if args.quick:
        row_propagate(bart, 2000, 200, 2)
    else:
        row_propagate(bart, 10_000, 1000, 3)


if __name__ == "__main__":
    main()
