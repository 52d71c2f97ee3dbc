"""Benchmarks of generated code (targets and figures in bench/README.md), each printed as a ratio
against its baseline measured in the same run (this machine is shared and noisy: absolute times
are for the record only).

    python bench/bench_codegen.py               # all rows
    python bench/bench_codegen.py --quick       # fewer repetitions
    python bench/bench_codegen.py --angle 0.3   # C rows with phi_front near 0.3 instead of near 0

Rows, all on the paper's BART model (9 configurations, 3 of them algebraic):
1. generated Python scalar `rhs(t, y)` (list in, list out) vs the same equations hand-written with
   `math`, chain rule for x, y, theta included;
2. generated NumPy `rhs_batch` at N = 10^5 vs hand-vectorized NumPy, and a Python loop of (1) over
   the same states vs the batch (timed alternately);
3. generated C vs CasADi-generated C of the same f and ∂f/∂y, compiled by gcc with the same flags
   into one driver, each side computing everything from (y, u, p) on every call: `Bart_rhs` vs
   CasADi's f; `Bart_jac_x` (all 81 entries, row-major) vs CasADi's densified Jacobian of the
   transpose (column-major storage of Jᵀ: the same 81 doubles in the same order);
   `Bart_jac_x_nz` (the 14 structural nonzeros, compressed rows) vs CasADi's sparse Jacobian of the
   transpose (compressed columns of Jᵀ: the same 14 doubles in the same order). The driver first
   checks that both sides give the same numbers in the same layout, and the same sparsity pattern.
   Needs `pip install casadi` (benchmark only, not a project dependency).
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import subprocess
import sys
import tempfile
import timeit
from math import cos, sin
from pathlib import Path

import dcml
import numpy as np
from dcml import codegen

ROOT = Path(__file__).resolve().parents[1]
BART = ROOT / "examples" / "listing4-bart.dcml"
P = (0.2, 0.05, 0.03)
U = (1.0, 2.0, 1.5, -0.5)
CFLAGS = ["-O2", "-std=c99"]


# -- hand-written baselines ------------------------------------------------------------------
def hand_rhs(y, u, p):
    """BART by hand, as an engineer would write it (x, y, theta by the chain rule)."""
    _, _, _, xf, yf, pf, xr, yr, pr = y
    lf, rf, lr, rr = u
    half_axis, radius, offset = p
    k = offset / half_axis
    c = radius / 2
    cf, sf, cr, sr = cos(pf), sin(pf), cos(pr), sin(pr)
    dxf = c * ((cf - k * sf) * rf + (cf + k * sf) * lf)
    dyf = c * ((sf + k * cf) * rf + (sf - k * cf) * lf)
    dpf = radius / (2 * half_axis) * (rf - lf)
    dxr = c * ((cr - k * sr) * rr + (cr + k * sr) * lr)
    dyr = c * ((sr + k * cr) * rr + (sr - k * cr) * lr)
    dpr = radius / (2 * half_axis) * (rr - lr)
    ex, ey = xf - xr, yf - yr
    dth = (ex * (dyf - dyr) - ey * (dxf - dxr)) / (ex * ex + ey * ey)
    return [(dxf + dxr) / 2, (dyf + dyr) / 2, dth, dxf, dyf, dpf, dxr, dyr, dpr]


def hand_batch(Y, u, p):
    xf, yf, pf, xr, yr, pr = (Y[:, i] for i in range(3, 9))
    lf, rf, lr, rr = u
    half_axis, radius, offset = p
    k = offset / half_axis
    c = radius / 2
    cf, sf, cr, sr = np.cos(pf), np.sin(pf), np.cos(pr), np.sin(pr)
    out = np.empty_like(Y)
    dxf = c * ((cf - k * sf) * rf + (cf + k * sf) * lf)
    dyf = c * ((sf + k * cf) * rf + (sf - k * cf) * lf)
    dxr = c * ((cr - k * sr) * rr + (cr + k * sr) * lr)
    dyr = c * ((sr + k * cr) * rr + (sr - k * cr) * lr)
    ex, ey = xf - xr, yf - yr
    out[:, 0] = (dxf + dxr) / 2
    out[:, 1] = (dyf + dyr) / 2
    out[:, 2] = (ex * (dyf - dyr) - ey * (dxf - dxr)) / (ex * ex + ey * ey)
    out[:, 3], out[:, 4], out[:, 6], out[:, 7] = dxf, dyf, dxr, dyr
    out[:, 5] = radius / (2 * half_axis) * (rf - lf)
    out[:, 8] = radius / (2 * half_axis) * (rr - lr)
    return out


# -- helpers ---------------------------------------------------------------------------------
def best_pair(a, b, number: int | tuple[int, int], repeat: int) -> tuple[float, float]:
    """Seconds per call of `a` and `b` (best of `repeat` runs of `number` calls, or of (calls of a,
    calls of b)), timed alternately so that both see the same machine load."""
    na, nb = number if isinstance(number, tuple) else (number, number)
    times_a, times_b = [], []
    for _ in range(repeat):
        times_a.append(timeit.timeit(a, number=na))
        times_b.append(timeit.timeit(b, number=nb))
    return min(times_a) / na, min(times_b) / nb


def load_generated(out: Path):
    files = codegen.generate(dcml.load(BART), "python", source=BART.name)
    codegen.write(files, out)
    spec = importlib.util.spec_from_file_location("bench_bart", out / "listing4_bart.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.Bart(parameters=P, action=U)


def start_state(n: int = 1) -> np.ndarray:
    rng = np.random.default_rng(0)
    Y = rng.uniform(-1, 1, (n, 9))
    Y[:, 3] += 1.0  # keep the blocks apart
    return Y


# -- rows ------------------------------------------------------------------------------------
def python_rows(model, repeat: int) -> list[tuple[str, float, float, str]]:
    y = start_state()[0].tolist()
    assert np.allclose(model.rhs(0.0, y), hand_rhs(y, U, P), rtol=1e-12, atol=1e-14)
    number = 20_000
    gen, hand = best_pair(lambda: model.rhs(0.0, y), lambda: hand_rhs(y, U, P), number, repeat)
    rows = [("Python scalar rhs (list in, list out): generated / hand-written math", gen, hand, "≤ 1.1")]

    N = 100_000
    Y = start_state(N)
    assert np.allclose(model.rhs_batch(Y), hand_batch(Y, U, P), rtol=1e-12, atol=1e-14)
    batch, hand_vec = best_pair(lambda: model.rhs_batch(Y), lambda: hand_batch(Y, U, P), 2, 4 * repeat)
    rows.append(
        (f"NumPy batch rhs, N = {N:,}, per state: generated / hand-vectorized", batch / N, hand_vec / N, "≤ 1.1")
    )
    # One loop over the N states, then two batch calls (the first one after the loop finds the caches
    # cold, as any first call does), alternately; the best of each.
    rows_list = Y.tolist()
    loop, batch = best_pair(lambda: [model.rhs(0.0, r) for r in rows_list], lambda: model.rhs_batch(Y), (1, 2), repeat)
    rows.append((f"NumPy batch rhs, N = {N:,}, per state: scalar loop / generated batch", loop / N, batch / N, "≥ 10"))
    return rows


C_DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <time.h>
#include "listing4_bart.h"
#include "casadi_bart.h"

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* Both sides must give the same numbers in the same layout. */
static int same(const char *what, const double *a, const double *b, int n) {
    for (int i = 0; i < n; ++i)
        if (fabs(a[i] - b[i]) > 1e-12 * (1.0 + fabs(b[i]))) {
            fprintf(stderr, "%s differs at %d: %.17g vs %.17g\n", what, i, a[i], b[i]);
            return 0;
        }
    return 1;
}

enum { KINDS = 6 };

int main(int argc, char **argv) {
    const long calls = argc > 1 ? atol(argv[1]) : 200000;
    const int rounds = argc > 2 ? atoi(argv[2]) : 31;
    const double angle = argc > 3 ? atof(argv[3]) : 0.0;
    double y[9] = {0.1, -0.2, 0.3, 1.25, 0.1, 0.3, -0.25, -0.1, -0.2};
    const double u[4] = {1.0, 2.0, 1.5, -0.5}, p[3] = {0.2, 0.05, 0.03};
    double ours[81], theirs[81], sink = 0.0, best[KINDS];
    const casadi_real *arg[3];
    casadi_real *res[1];
    casadi_int iw[64];
    casadi_real w[512];
    int ok = 1;
    arg[0] = y; arg[1] = u; arg[2] = p; res[0] = theirs;
    Bart_rhs(y, u, p, ours); casadi_f(arg, res, iw, w, 0);
    ok &= same("rhs", ours, theirs, Bart_NX);
    Bart_jac_x(y, u, p, ours); casadi_jac_dense(arg, res, iw, w, 0);
    ok &= same("dense Jacobian", ours, theirs, Bart_NX * Bart_NX);
    Bart_jac_x_nz(y, u, p, ours); casadi_jac_sparse(arg, res, iw, w, 0);
    ok &= same("sparse Jacobian", ours, theirs, Bart_JAC_X_NNZ);
    {   /* CasADi: nrow, ncol, colind[ncol + 1], row[nnz] of J^T; ours: rows and columns of J */
        const casadi_int *sp = casadi_jac_sparse_sparsity_out(0);
        ok &= sp[0] == Bart_NX && sp[1] == Bart_NX && sp[2 + Bart_NX] == Bart_JAC_X_NNZ;
        for (int i = 0; ok && i <= Bart_NX; ++i) ok &= sp[2 + i] == Bart_jac_x_row[i];
        for (int k = 0; ok && k < Bart_JAC_X_NNZ; ++k) ok &= sp[3 + Bart_NX + k] == Bart_jac_x_col[k];
        if (!ok) fprintf(stderr, "sparsity patterns differ\n");
    }
    if (!ok) return 1;
    for (int k = 0; k < KINDS; ++k) best[k] = 1e30;
    for (int r = 0; r < rounds; ++r) {
        for (int k = 0; k < KINDS; ++k) {
            const int which = r % 2 ? KINDS - 1 - k : k; /* alternate the order */
            double *out = which % 2 ? theirs : ours;
            double t0 = now();
            for (long i = 0; i < calls; ++i) {
                y[5] = angle + 1e-9 * (double)(i & 1023); /* vary the input so nothing is hoisted */
                switch (which) {
                case 0: Bart_rhs(y, u, p, out); break;
                case 1: casadi_f(arg, res, iw, w, 0); break;
                case 2: Bart_jac_x(y, u, p, out); break;
                case 3: casadi_jac_dense(arg, res, iw, w, 0); break;
                case 4: Bart_jac_x_nz(y, u, p, out); break;
                default: casadi_jac_sparse(arg, res, iw, w, 0); break;
                }
                sink += out[2];
            }
            double dt = (now() - t0) / calls * 1e9;
            if (dt < best[which]) best[which] = dt;
        }
    }
    printf("%.3f %.3f %.3f %.3f %.3f %.3f %g\n", best[0], best[1], best[2], best[3], best[4], best[5], sink);
    return 0;
}
"""


def casadi_sources(out: Path) -> None:
    """The same model in CasADi (SX, so its code generator sees scalar expressions): f over all
    nine configurations with the chain rule done by CasADi (`jtimes`), and its Jacobian. CasADi
    stores matrices by columns, so it is asked for the Jacobian's transpose: its dense output is
    then our row-major array, and its nonzeros (compressed columns of Jᵀ) are our compressed rows.
    (CasADi's `cse` option gives the same timings; its defaults are kept.)"""
    import casadi as ca

    y, u, p = ca.SX.sym("y", 9), ca.SX.sym("u", 4), ca.SX.sym("p", 3)
    half_axis, radius, offset = p[0], p[1], p[2]
    lf, rf, lr, rr = u[0], u[1], u[2], u[3]
    xf, yf, pf, xr, yr, pr = (y[i] for i in range(3, 9))
    k = offset / half_axis
    block = [
        radius / 2 * ((ca.cos(pf) - k * ca.sin(pf)) * rf + (ca.cos(pf) + k * ca.sin(pf)) * lf),
        radius / 2 * ((ca.sin(pf) + k * ca.cos(pf)) * rf + (ca.sin(pf) - k * ca.cos(pf)) * lf),
        radius / (2 * half_axis) * (rf - lf),
        radius / 2 * ((ca.cos(pr) - k * ca.sin(pr)) * rr + (ca.cos(pr) + k * ca.sin(pr)) * lr),
        radius / 2 * ((ca.sin(pr) + k * ca.cos(pr)) * rr + (ca.sin(pr) - k * ca.cos(pr)) * lr),
        radius / (2 * half_axis) * (rr - lr),
    ]
    states = ca.vertcat(*(y[i] for i in range(3, 9)))
    rates = ca.vertcat(*block)
    g = ca.vertcat((xf + xr) / 2, (yf + yr) / 2, ca.atan2(yf - yr, xf - xr) + math.pi / 4)
    f = ca.vertcat(ca.jtimes(g, states, rates), rates)
    jacobian_t = ca.jacobian(f, y).T
    functions = (
        ca.Function("casadi_f", [y, u, p], [f]),
        ca.Function("casadi_jac_dense", [y, u, p], [ca.densify(jacobian_t)]),  # all 81
        ca.Function("casadi_jac_sparse", [y, u, p], [jacobian_t]),  # the nonzeros only
    )
    gen = ca.CodeGenerator("casadi_bart.c", {"with_header": True})
    for function in functions:
        gen.add(function)
    gen.generate(str(out) + "/")
    for function in functions:
        sizes = function.sz_arg(), function.sz_res(), function.sz_iw(), function.sz_w()
        assert sizes[2] <= 64 and sizes[3] <= 512, sizes


def c_rows(out: Path, quick: bool, angle: float = 0.0) -> list[tuple[str, float, float, str]]:
    codegen.write(codegen.generate(dcml.load(BART), "c", source=BART.name), out)
    casadi_sources(out)
    (out / "driver.c").write_text(C_DRIVER)
    exe = out / "bench_c"
    sources = [str(out / n) for n in ("driver.c", "listing4_bart.c", "casadi_bart.c")]
    subprocess.run(
        ["gcc", *CFLAGS, "-D_POSIX_C_SOURCE=199309L", "-include", "stdlib.h", *sources, "-o", str(exe), "-lm"],
        check=True,
    )
    calls, rounds = ("100000", "9") if quick else ("200000", "31")
    run = subprocess.run([str(exe), calls, rounds, repr(angle)], capture_output=True, text=True, check=True)
    ours_rhs, casadi_rhs, ours_jac, casadi_dense, ours_nz, casadi_sparse, _ = map(float, run.stdout.split())
    flags = " ".join(CFLAGS)
    return [
        (f"C rhs ({flags}): generated / CasADi", ours_rhs * 1e-9, casadi_rhs * 1e-9, "≤ 1.0"),
        (f"C df/dy dense 9x9 ({flags}): generated / CasADi", ours_jac * 1e-9, casadi_dense * 1e-9, "≤ 1.0"),
        (f"C df/dy 14 nonzeros ({flags}): generated _nz / CasADi", ours_nz * 1e-9, casadi_sparse * 1e-9, "≤ 1.0"),
    ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    parser.add_argument("--angle", type=float, default=0.0, help="phi_front in the C driver (default: near 0)")
    args = parser.parse_args()
    repeat = 3 if args.quick else 7
    with tempfile.TemporaryDirectory() as tmp:
        model = load_generated(Path(tmp) / "python")
        rows = python_rows(model, repeat)
        try:
            import casadi  # noqa: F401
        except ImportError:
            print("casadi is not installed (pip install casadi): skipping the C rows", file=sys.stderr)
        else:
            rows += c_rows(Path(tmp) / "c", args.quick, args.angle)
    width = max(len(r[0]) for r in rows)
    print(f"{'what':<{width}}  {'a (ns)':>10}  {'b (ns)':>10}  {'a / b':>7}  target")
    for what, a, b, target in rows:
        print(f"{what:<{width}}  {a * 1e9:>10.1f}  {b * 1e9:>10.1f}  {a / b:>7.2f}  {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
