"""The peers of `simulate` for bench_sim.py's `--peers` row (issue 24 item 5), each run in the same
process on the same problem (10 s, 101 outputs, rtol 1e-8, atol 1e-10, constant actions), each with
its evaluations of f: the warm native `simulate` with RK45 and with DOP853, SciPy's RK45 and DOP853
(`solve_ivp` on the generated Python rhs), numbalsoda's DOP853 on a numba cfunc of the same equations,
CasADi's cvodes and `rk` over the generated CasADi functions; and the floor, each native run's
evaluations × one generated C rhs call (timed in C).

A peer whose package is missing (numbalsoda, numba, casadi) is skipped with a line saying so. The
peers are bench extras (`pip install -e '.[bench]'`), not dependencies of dcml.
"""

from __future__ import annotations

import importlib.util
import math
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

T_END, RTOL, ATOL = 10.0, 1e-8, 1e-10
T_EVAL = np.linspace(0.0, T_END, 101)


@dataclass
class Case:
    """A model, its start (by name) and constant actions, its parameters (None: the defaults)."""

    name: str
    path: Path
    model: object
    x0: dict
    u: dict
    params: dict | None


def best(fn: Callable[[], object], repeat: int, number: int) -> tuple[float, object]:
    """The least thread processor time per call of `repeat` rounds of `number` calls (and the last result)."""
    times, result = [], None
    for _ in range(repeat):
        start = time.thread_time()
        for _ in range(number):
            result = fn()
        times.append((time.thread_time() - start) / number)
    return min(times), result


def have(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


NATIVE_METHODS = ("RK45", "DOP853")


def native_runs(case: Case, repeat: int) -> dict:
    """{method: (seconds per warm call, the trajectory)} of `simulate(engine="native", outputs=0.1)` with
    each of the native engine's adaptive methods (RK45, the default, and DOP853), after 200 warm-up calls."""
    from dcml.simulation import simulate

    found = {}
    for method in NATIVE_METHODS:

        def run(method=method):
            return simulate(
                case.model, case.x0, case.u, T_END, params=case.params, engine="native", outputs=0.1, method=method
            )

        for _ in range(200):
            run()
        found[method] = best(run, repeat, 100)
    return found


# -- the floor: one generated C rhs call ----------------------------------------------------------
C_LOOP = r"""
#include <stdio.h>
#include <time.h>
#include "%(header)s"
#define ROWS %(rows)d
%(table)s
int main(void) {
    double y[%(n)d], u[%(m)d] = {%(u)s}, p[%(np)d] = {%(p)s}, dy[%(n)d], sink = 0.0, best = 1e30;
    for (int i = 0; i < %(n)d; ++i) y[i] = 0.1 * (i + 1);
    y[%(n)d > 3 ? 3 : 0] += 1.0;
    const long calls = 2000000;
    for (int round = 0; round < 9; ++round) {
        struct timespec a, b;
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &a);
        for (long k = 0, r = 0; k < calls; ++k) {
#if ROWS
            %(name)s_rhs(S[r], u, p, dy);  /* the run's own states in turn */
            if (++r == ROWS) r = 0;
#else
            y[%(last)d] += 1e-12;  /* a new state each call: nothing hoisted out of the loop */
            %(name)s_rhs(y, u, p, dy);
#endif
            sink += dy[0];
        }
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &b);
        double ns = ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / calls;
        if (ns < best) best = ns;
    }
    printf("%%.3f %%g\n", best, sink);
    return 0;
}
"""


def _c_table(states: np.ndarray) -> str:
    rows = ",\n".join("    {" + ", ".join(repr(float(v)) for v in row) + "}" for row in states)
    return f"static const double S[{len(states)}][{states.shape[1]}] = {{\n{rows}\n}};"


def run_states(case: Case, trajectory) -> np.ndarray:
    """The states a run's integrator saw at its outputs: the trajectory's rows with the periodic
    configurations unwrapped (the integrator carries them unwrapped; the outputs report them wrapped)."""
    import dcml.numeric

    compiled = dcml.numeric.compile(case.model, case.params)
    states = np.array(trajectory.y, dtype=float)
    for j in np.flatnonzero(compiled.periodic):
        lo, hi = compiled.config_bounds[j]
        states[:, j] = np.unwrap(states[:, j], period=hi - lo)
    return states


def c_rhs_ns(case: Case, params: list[float], u: list[float], states: np.ndarray | None = None) -> float | None:
    """ns per call of the model's generated C rhs (`dcml generate --target c`, gcc -O2, a new state
    each call: a fixed one nudged, or each row of `states` in turn, e.g. a run's own), or None without a
    working gcc."""
    import dcml
    from dcml import codegen

    model = case.model
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        codegen.write(codegen.generate(dcml.load(case.path), "c", source=case.path.name), out)
        header = next(p.name for p in out.glob("*.h"))
        source = C_LOOP % {
            "header": header,
            "name": model.name,
            "n": len(model.configs),
            "m": len(model.actions),
            "np": max(1, len(params)),
            "u": ", ".join(map(repr, u)) or "0",
            "p": ", ".join(map(repr, params)) or "0",
            "last": len(model.configs) - 1,
            "rows": 0 if states is None else len(states),
            "table": "" if states is None else _c_table(states),
        }
        (out / "loop.c").write_text(source)
        sources = [str(p) for p in out.glob("*.c")]
        try:
            subprocess.run(["gcc", "-O2", "-std=c99", "-D_POSIX_C_SOURCE=199309L", *sources, "-o", str(out / "loop"),
                            "-lm"], check=True, capture_output=True)  # fmt: skip
        except (OSError, subprocess.CalledProcessError):
            return None
        done = subprocess.run([str(out / "loop")], capture_output=True, text=True, check=True)
    return float(done.stdout.split()[0])


# -- numbalsoda: a numba cfunc of the same equations ------------------------------------------------
def numba_rhs(name: str):
    """The equations of BART (its six differential configurations) or the differential drive as a
    numba cfunc for numbalsoda (`rhs(t, y, dy, p)`; p: parameters then actions, then an evaluation
    counter the function increments)."""
    import numba as nb

    double, pointer = nb.types.double, nb.types.CPointer(nb.types.double)
    lsoda_sig = nb.types.void(double, pointer, pointer, pointer)  # numbalsoda's (t, y, dy, data)

    if name == "BART":

        @nb.cfunc(lsoda_sig)
        def rhs(t, y, dy, p):
            a, r, s = p[0], p[1], p[2]
            lf, rf, lr, rr = p[3], p[4], p[5], p[6]
            k = s / a
            cf, sf, cr, sr = math.cos(y[2]), math.sin(y[2]), math.cos(y[5]), math.sin(y[5])
            dy[0] = r / 2 * ((cf - k * sf) * rf + (cf + k * sf) * lf)
            dy[1] = r / 2 * ((sf + k * cf) * rf + (sf - k * cf) * lf)
            dy[2] = r / (2 * a) * (rf - lf)
            dy[3] = r / 2 * ((cr - k * sr) * rr + (cr + k * sr) * lr)
            dy[4] = r / 2 * ((sr + k * cr) * rr + (sr - k * cr) * lr)
            dy[5] = r / (2 * a) * (rr - lr)
            p[7] += 1.0

    else:

        @nb.cfunc(lsoda_sig)
        def rhs(t, y, dy, p):
            big_l, r, ul, ur = p[0], p[1], p[2], p[3]
            v = r / 2 * (ul + ur)
            dy[0] = v * math.cos(y[2])
            dy[1] = v * math.sin(y[2])
            dy[2] = r / big_l * (ur - ul)
            p[4] += 1.0

    return rhs


def numbalsoda_row(case: Case, params: list[float], u: list[float], z0: np.ndarray, repeat: int):
    """(seconds per call, evaluations, final differential state) of numbalsoda's dop853, or why not."""
    if not (have("numbalsoda") and have("numba")):
        return "numbalsoda (and numba) not installed: pip install -e '.[bench]' (its build needs gfortran)"
    from numbalsoda import dop853

    rhs = numba_rhs(case.name)
    data = np.array([*params, *u, 0.0])
    address = rhs.address

    def run():
        data[-1] = 0.0
        return dop853(address, z0.copy(), T_EVAL, data=data, rtol=RTOL, atol=ATOL)

    for _ in range(200):
        run()
    seconds, (values, ok) = best(run, repeat, 100)
    if not ok:
        return "numbalsoda's dop853 reported a failure"
    return seconds, int(data[-1]), values[-1]


# -- CasADi over the generated CasADi functions ------------------------------------------------------
def casadi_rows(case: Case, params: list[float], u: list[float], start: np.ndarray, diff: list[int], repeat: int):
    """{"cvodes": ..., "rk": ...}: (seconds per call, evaluations, final differential state) each, or why not."""
    if not have("casadi"):
        return {"cvodes": "casadi not installed", "rk": "casadi not installed"}
    import casadi as ca
    from dcml.planning.shooting import casadi_class

    functions = casadi_class(case.model)(wrap=False)
    n = len(case.model.configs)
    z = ca.SX.sym("z", len(diff))
    full = [0.0] * n
    for i in range(n):
        full[i] = float(start[i])
    y = ca.vertcat(*[z[diff.index(i)] if i in diff else full[i] for i in range(n)])
    rates = functions.rhs(y, ca.DM(u), ca.DM(params))
    ode = {"x": z, "ode": ca.vertcat(*[rates[i] for i in diff])}
    found = {}
    grid = T_EVAL[1:].tolist()
    for plugin, options in (("cvodes", {"abstol": ATOL, "reltol": RTOL}), ("rk", {"number_of_finite_elements": 20})):
        integrator = ca.integrator(f"peer_{plugin}", plugin, ode, 0.0, grid, options)
        z0 = ca.DM(start[diff].tolist())

        def run(integrator=integrator, z0=z0):
            return integrator(x0=z0)

        for _ in range(20):
            run()
        seconds, result = best(run, repeat, 10)
        stats = integrator.stats()
        evaluations = stats.get("nfevals")
        if plugin == "rk":
            evaluations = 4 * 20 * len(grid)  # RK4: four stages per step, 20 steps per output interval
        found[plugin] = seconds, evaluations, np.asarray(result["xf"])[:, -1]
    return found
