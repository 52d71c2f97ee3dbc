"""Shared machinery for the code generation tests (no tests here).

- `reference`: an independent NumPy evaluation of a model straight from its syntax tree, with
  forward-mode dual numbers for the chain rule of algebraic configurations (no SymPy, no codegen);
- `Built*`: every example and corpus model generated for each target and compiled once per
  session with the real toolchain, with a uniform way to evaluate f, ∂f/∂x, ∂f/∂u, the
  projection, and to integrate with the target's own solver.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.util
import math
import os
import shutil
import subprocess
import textwrap
from dataclasses import dataclass
from pathlib import Path

import dcml
import numpy as np
import pytest
from dcml import codegen
from dcml.codegen.emitter import DEFAULT_PACKAGE
from dcml.language.syntax import Binary, Call, Derivative, Name, Number, Unary

ROOT = Path(__file__).resolve().parents[1]
CORPUS = Path(__file__).resolve().parent / "codegen_corpus"
COMMONS_MATH = Path("/usr/share/java/commons-math3.jar")
BOOST_ODEINT = Path("/usr/include/boost/numeric/odeint.hpp")
STRICT_C = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
STRICT_CPP = ["-std=c++17", "-Wall", "-Wextra", "-Werror", "-pedantic"]


def require(available: bool, what: str) -> None:
    """Skip when a toolchain is missing, or fail when DCML_REQUIRE_TOOLCHAINS=1 (CI)."""
    if available:
        return
    message = f"{what} is not installed"
    if os.environ.get("DCML_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(f"{message} (DCML_REQUIRE_TOOLCHAINS=1)")
    pytest.skip(message)


@functools.cache
def documents() -> list[tuple[Path, dcml.Document]]:
    paths = sorted((ROOT / "examples").glob("*.dcml")) + sorted(CORPUS.glob("*.dcml"))
    return [(p, dcml.load(p)) for p in paths]


@dataclass(frozen=True)
class Case:
    """One model of one document, with its place in every target."""

    path: Path
    document: dcml.Document
    model: dcml.Model

    @property
    def id(self) -> str:
        return f"{self.path.stem}:{self.model.name}"

    @property
    def n(self) -> int:
        return len(self.model.configs)

    @property
    def m(self) -> int:
        return len(self.model.actions)

    @property
    def k(self) -> int:
        return len(self.model.params)


def cases() -> list[Case]:
    return [Case(p, d, m) for p, d in documents() for m in d.models]


def random_point(case: Case, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Parameters in [0.5, 1.5] (positive, as physical constants are) or, for one with limits that
    leave no room there, inside its limits (the generated classes refuse others); states and actions
    in [-1, 1]."""
    low, high = np.full(case.k, 0.5), np.full(case.k, 1.5)
    for i, p in enumerate(case.model.params):
        if p.range is not None:
            a, b = max(p.range[0], 0.5), min(p.range[1], 1.5)
            low[i], high[i] = (a, b) if a <= b else p.range
    return rng.uniform(low, high), rng.uniform(-1, 1, case.m), rng.uniform(-1, 1, case.n)


# -- the independent reference ---------------------------------------------------------------
class Dual:
    """value + derivative·ε, ε² = 0: d/dt along the flow."""

    __slots__ = ("d", "v")

    def __init__(self, v: float, d: float = 0.0) -> None:
        self.v, self.d = float(v), float(d)


def _dual_call(name: str, args: list[Dual]) -> Dual:
    x = args[0]
    v, d = x.v, x.d
    simple = {
        "sin": (np.sin, lambda: np.cos(v)),
        "cos": (np.cos, lambda: -np.sin(v)),
        "tan": (np.tan, lambda: 1 / np.cos(v) ** 2),
        "asin": (np.arcsin, lambda: 1 / np.sqrt(1 - v * v)),
        "acos": (np.arccos, lambda: -1 / np.sqrt(1 - v * v)),
        "atan": (np.arctan, lambda: 1 / (1 + v * v)),
        "sinh": (np.sinh, lambda: np.cosh(v)),
        "cosh": (np.cosh, lambda: np.sinh(v)),
        "tanh": (np.tanh, lambda: 1 - np.tanh(v) ** 2),
        "exp": (np.exp, lambda: np.exp(v)),
        "log": (np.log, lambda: 1 / v),
        "sqrt": (np.sqrt, lambda: 0.5 / np.sqrt(v)),
        "abs": (np.abs, lambda: np.sign(v)),
        "sign": (np.sign, lambda: 0.0),
    }
    if name in simple:
        f, df = simple[name]
        return Dual(f(v), df() * d if d else 0.0)
    y = args[1]
    if name == "atan2":  # atan2(v, y.v): angle of (y.v, v)
        r2 = v * v + y.v * y.v
        return Dual(np.arctan2(v, y.v), (y.v * d - v * y.d) / r2)
    if name == "pow":
        return _pow(x, y)
    if name == "hypot":
        h = np.hypot(v, y.v)
        return Dual(h, (v * d + y.v * y.d) / h)
    if name in ("min", "max"):
        pick_first = (v <= y.v) if name == "min" else (v >= y.v)
        return x if pick_first else y
    raise AssertionError(name)


def _pow(x: Dual, y: Dual) -> Dual:
    value = np.power(x.v, y.v)
    d = y.v * np.power(x.v, y.v - 1) * x.d if x.d else 0.0
    if y.d:
        d += value * np.log(x.v) * y.d
    return Dual(value, d)


class Reference:
    """f over the whole configuration vector, evaluated from the syntax tree."""

    def __init__(self, model: dcml.Model, p, u, x) -> None:
        self.model = model
        self.inputs = {d.name: float(v) for d, v in zip(model.params, p, strict=True)}
        self.inputs.update({d.name: float(v) for d, v in zip(model.actions, u, strict=True)})
        self.inputs.update({d.name: float(d.value) for d in model.constants})
        self.x = {d.name: float(v) for d, v in zip(model.configs, x, strict=True)}
        self._primal: dict[str, float] = {}
        self._rate: dict[str, float] = {}
        self._dual: dict[str, Dual] = {}

    def primal(self, name: str) -> float:
        if name in self.inputs:
            return self.inputs[name]
        eq = self.model.equation_for.get(name)
        if eq is None or eq.derivative:  # a differential configuration
            return self.x[name]
        if name not in self._primal:
            self._primal[name] = self.eval(eq.expr)
        return self._primal[name]

    def rate(self, name: str) -> float:
        if name not in self._rate:
            eq = self.model.equation_for[name]
            self._rate[name] = self.eval(eq.expr) if eq.derivative else self.dual(name).d
        return self._rate[name]

    def dual(self, name: str) -> Dual:
        if name in self.inputs:  # actions are held constant
            return Dual(self.inputs[name])
        eq = self.model.equation_for[name]
        if eq.derivative:
            return Dual(self.x[name], self.rate(name))
        if name not in self._dual:
            self._dual[name] = self.eval_dual(eq.expr)
        return self._dual[name]

    def eval(self, e) -> float:
        if isinstance(e, Number):
            return e.value
        if isinstance(e, Name):
            return {"pi": np.pi, "e": np.e}.get(e.name) or self.primal(e.name)
        if isinstance(e, Derivative):
            return self.rate(e.name)
        if isinstance(e, Unary):
            v = self.eval(e.operand)
            return -v if e.op == "-" else v
        if isinstance(e, Binary):
            a, b = self.eval(e.left), self.eval(e.right)
            return (
                {"+": a + b, "-": a - b, "*": a * b}.get(e.op)
                if e.op in "+-*"
                else (np.divide(a, b) if e.op == "/" else np.power(a, b))
            )
        if isinstance(e, Call):
            return _dual_call(e.function, [Dual(self.eval(a)) for a in e.args]).v
        raise AssertionError(e)

    def eval_dual(self, e) -> Dual:
        if isinstance(e, Number):
            return Dual(e.value)
        if isinstance(e, Name):
            if e.name in ("pi", "e"):
                return Dual({"pi": np.pi, "e": np.e}[e.name])
            return self.dual(e.name)
        if isinstance(e, Derivative):
            raise NotImplementedError("d() inside an algebraic configuration needs second derivatives")
        if isinstance(e, Unary):
            x = self.eval_dual(e.operand)
            return Dual(-x.v, -x.d) if e.op == "-" else x
        if isinstance(e, Binary):
            a, b = self.eval_dual(e.left), self.eval_dual(e.right)
            if e.op == "+":
                return Dual(a.v + b.v, a.d + b.d)
            if e.op == "-":
                return Dual(a.v - b.v, a.d - b.d)
            if e.op == "*":
                return Dual(a.v * b.v, a.d * b.v + a.v * b.d)
            if e.op == "/":
                return Dual(a.v / b.v, (a.d * b.v - a.v * b.d) / (b.v * b.v))
            return _pow(a, b)
        if isinstance(e, Call):
            return _dual_call(e.function, [self.eval_dual(a) for a in e.args])
        raise AssertionError(e)


def reference_f(model: dcml.Model, p, u, x) -> np.ndarray:
    ref = Reference(model, p, u, x)
    return np.array([ref.rate(d.name) for d in model.configs])


def wrapped(value: float, lo: float, hi: float) -> float:
    """`value` in [lo, hi), the way every target's projection wraps a periodic configuration."""
    period = hi - lo
    return lo + np.fmod(np.fmod(value - lo, period) + period, period)


def reference_projection(model: dcml.Model, p, u, x) -> np.ndarray:
    """The algebraic configurations recomputed from the differential ones, read wrapped where
    periodic; then every periodic configuration wrapped into its range."""
    ranges = model.config_bounds
    x = [
        wrapped(v, *ranges[i]) if d.periodic and not model.is_algebraic(d.name) else v
        for i, (d, v) in enumerate(zip(model.configs, x, strict=True))
    ]
    ref = Reference(model, p, u, x)
    out = [ref.primal(d.name) if model.is_algebraic(d.name) else x[i] for i, d in enumerate(model.configs)]
    return np.array(
        [wrapped(v, *ranges[i]) if d.periodic else v for i, (d, v) in enumerate(zip(model.configs, out, strict=True))]
    )


def central_differences(f, x: np.ndarray, h: float = 1e-6) -> np.ndarray:
    columns = []
    for j in range(len(x)):
        step = h * max(1.0, abs(x[j]))
        e = np.zeros_like(x)
        e[j] = step
        columns.append((f(x + e) - f(x - e)) / (2 * step))
    return np.array(columns).T


def assert_close(actual, expected, tol: float = 1e-12, what: str = "") -> None:
    actual, expected = np.asarray(actual, dtype=float), np.asarray(expected, dtype=float)
    scale = max(1.0, float(np.max(np.abs(expected))) if expected.size else 1.0)
    np.testing.assert_allclose(actual, expected, rtol=tol, atol=tol * scale, err_msg=what)


def angle_aware_residual(model: dcml.Model, y: np.ndarray, projected: np.ndarray) -> np.ndarray:
    """|y - project(y)|, with differences of angles (an atan2 in the equation) taken modulo 2π,
    and of periodic configurations modulo their period (the projection wraps them)."""
    r = y - projected
    for i, d in enumerate(model.configs):
        eq = model.equation_for[d.name]
        if model.is_algebraic(d.name) and any(isinstance(n, Call) and n.function == "atan2" for n in _walk(eq.expr)):
            r[i] = (r[i] + np.pi) % (2 * np.pi) - np.pi
        if d.periodic:
            lo, hi = model.config_bounds[i]
            r[i] = (r[i] + (hi - lo) / 2) % (hi - lo) - (hi - lo) / 2
    return np.abs(r)


def _walk(expr):
    from dcml.language.syntax import walk

    return walk(expr)


# -- building every target once ----------------------------------------------------------------
def generate_all(target: str, out: Path) -> dict[str, Path]:
    """Generate every document for `target` under out/<document stem>; {document stem: folder}."""
    folders = {}
    for path, document in documents():
        folder = out / path.stem
        codegen.write(codegen.generate(document, target, source=path.name), folder)
        folders[path.stem] = folder
    return folders


def python_module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    result = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if result.returncode != 0:
        raise AssertionError(f"{' '.join(map(str, cmd))} failed:\n{result.stdout}\n{result.stderr}")
    return result


def identifier_of(case: Case, target: str) -> str:
    """The class / prefix name the target gives the model."""
    from dcml.codegen.emitter import build_units

    units = build_units(list(case.document.models), codegen.backend(target))
    return next(u.ident for u in units if u.model is case.model)


C_DRIVER = textwrap.dedent(
    """
    /* Test driver: classical RK4 over a generated right-hand side, compiled with the same flags. */
    typedef void (*dcml_rhs)(const double *y, const double *u, const double *p, double *dydt);

    int dcml_test_rk4(dcml_rhs f, int n, const double *u, const double *p, double *y, double t_end, int steps)
    {
        double k1[64], k2[64], k3[64], k4[64], tmp[64];
        const double h = t_end / steps;
        int i, s;
        if (n > 64)
            return -1;
        for (s = 0; s < steps; ++s) {
            f(y, u, p, k1);
            for (i = 0; i < n; ++i) tmp[i] = y[i] + 0.5 * h * k1[i];
            f(tmp, u, p, k2);
            for (i = 0; i < n; ++i) tmp[i] = y[i] + 0.5 * h * k2[i];
            f(tmp, u, p, k3);
            for (i = 0; i < n; ++i) tmp[i] = y[i] + h * k3[i];
            f(tmp, u, p, k4);
            for (i = 0; i < n; ++i) y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        return 0;
    }
    """
)

_D = ctypes.POINTER(ctypes.c_double)
RHS = ctypes.CFUNCTYPE(None, _D, _D, _D, _D)


def _arr(values) -> ctypes.Array:
    values = list(values)
    return (ctypes.c_double * max(1, len(values)))(*values)


class BuiltC:
    def __init__(self, out: Path) -> None:
        self.libs = {}
        driver = out / "driver.c"
        driver.write_text(C_DRIVER)
        for stem, folder in generate_all("c", out / "src").items():
            lib = out / f"lib{stem}.so"
            run(
                [
                    "gcc",
                    *STRICT_C,
                    "-O2",
                    "-shared",
                    "-fPIC",
                    *sorted(map(str, folder.glob("*.c"))),
                    str(driver),
                    "-o",
                    str(lib),
                    "-lm",
                ]
            )
            self.libs[stem] = ctypes.CDLL(str(lib))

    def evaluate(self, case: Case, p, u, x):
        lib, name = self.libs[case.path.stem], identifier_of(case, "c")
        n, m = case.n, case.m
        out = {}
        for kernel, size in (("rhs", n), ("jac_x", n * n), ("jac_u", n * m)):
            buf = _arr([0.0] * size)
            getattr(lib, f"{name}_{kernel}")(_arr(x), _arr(u), _arr(p), buf)
            out[kernel] = np.array(buf[:size])
        y = _arr(x)
        getattr(lib, f"{name}_project")(y, _arr(u), _arr(p))
        out["project"] = np.array(y[:n])
        out["jac_x"] = out["jac_x"].reshape(n, n)
        out["jac_u"] = out["jac_u"].reshape(n, m)
        return out

    def integrate(self, case: Case, p, u, y0, t_end: float) -> np.ndarray:
        lib, name = self.libs[case.path.stem], identifier_of(case, "c")
        rhs = ctypes.cast(getattr(lib, f"{name}_rhs"), RHS)
        y = _arr(y0)
        assert lib.dcml_test_rk4(rhs, case.n, _arr(u), _arr(p), y, ctypes.c_double(t_end), 20_000) == 0
        return np.array(y[: case.n])


class BuiltPython:
    def __init__(self, out: Path) -> None:
        self.modules = {}
        for stem, folder in generate_all("python", out).items():
            (path,) = folder.glob("*.py")
            self.modules[stem] = python_module(path, f"dcml_generated_{stem.replace('-', '_')}")

    def instance(self, case: Case, p, u):
        cls = getattr(self.modules[case.path.stem], identifier_of(case, "python"))
        return cls(parameters=list(p), action=list(u))

    def evaluate(self, case: Case, p, u, x):
        model = self.instance(case, p, u)
        return {
            "rhs": np.array(model.rhs(0.0, list(x))),
            "jac_x": np.array(model.jac(0.0, np.asarray(x))),
            "jac_u": np.array(model.jac_u(0.0, list(x))),
            "project": np.array(model.project(list(x))),
        }

    def integrate(self, case: Case, p, u, y0, t_end: float) -> np.ndarray:
        from scipy.integrate import solve_ivp

        model = self.instance(case, p, u)
        sol = solve_ivp(model.rhs, (0.0, t_end), y0, method="DOP853", rtol=1e-12, atol=1e-12)
        assert sol.success, sol.message
        return sol.y[:, -1]


CPP_EVAL = """
template <class M>
static void dcml_eval(const double *p, const double *u, const double *x, double *f, double *jx, double *ju,
                      double *proj) {
    M model;
    model.set_parameters(std::vector<double>(p, p + M::parameter_dimension));
    model.set_action(std::vector<double>(u, u + M::action_dimension));
    typename M::state_type y;
    for (std::size_t i = 0; i < M::dimension; ++i) y[i] = x[i];
    std::vector<double> dydt(M::dimension);
    model(y, dydt, 0.0);
    for (std::size_t i = 0; i < M::dimension; ++i) f[i] = dydt[i];
    model.jacobian_x(y, jx);
    model.jacobian_u(y, ju);
    model.project(y);
    for (std::size_t i = 0; i < M::dimension; ++i) proj[i] = y[i];
}

template <class M>
static void dcml_integrate(const double *p, const double *u, double *x, double t_end) {
    namespace odeint = boost::numeric::odeint;
    M model;
    model.set_parameters(std::vector<double>(p, p + M::parameter_dimension));
    model.set_action(std::vector<double>(u, u + M::action_dimension));
    std::vector<double> y(x, x + M::dimension);
    odeint::integrate_adaptive(odeint::make_controlled(1e-13, 1e-13, odeint::runge_kutta_dopri5<std::vector<double>>()),
                               model, y, 0.0, t_end, 1e-3);
    for (std::size_t i = 0; i < M::dimension; ++i) x[i] = y[i];
}
"""


class BuiltCpp:
    def __init__(self, out: Path, all_cases: list[Case]) -> None:
        folders = generate_all("cpp", out / "src")
        lines = [
            "#include <array>",
            "#include <cmath>",
            "#include <cstddef>",
            "#include <initializer_list>",
            "#include <iterator>",
            "#include <limits>",
            "#include <stdexcept>",
            "#include <vector>",
            "#include <boost/numeric/odeint.hpp>",
        ]
        # Each document in its own namespace: models of different documents may share names.
        for i, stem in enumerate(folders):
            (header,) = folders[stem].glob("*.hpp")
            lines += [f"namespace doc{i} {{", f'#include "{header}"', "}"]
        lines.append(CPP_EVAL)
        lines.append('extern "C" {')
        self.symbols = {}
        stems = list(folders)
        for j, case in enumerate(all_cases):
            ns = (case.model.package or DEFAULT_PACKAGE).replace(".", "::")
            cls = f"doc{stems.index(case.path.stem)}::{ns}::{identifier_of(case, 'cpp')}"
            lines.append(
                f"void eval_{j}(const double *p, const double *u, const double *x, double *f, double *jx, double *ju, "
                f"double *pr) {{ dcml_eval<{cls}>(p, u, x, f, jx, ju, pr); }}"
            )
            lines.append(
                f"void integrate_{j}(const double *p, const double *u, double *x, double t) "
                f"{{ dcml_integrate<{cls}>(p, u, x, t); }}"
            )
            self.symbols[case.id] = j
        lines.append("}")
        source = out / "harness.cpp"
        source.write_text("\n".join(lines) + "\n")
        lib = out / "libharness.so"
        run(["g++", *STRICT_CPP, "-O1", "-shared", "-fPIC", str(source), "-o", str(lib)])
        self.lib = ctypes.CDLL(str(lib))

    def evaluate(self, case: Case, p, u, x):
        j, n, m = self.symbols[case.id], case.n, case.m
        f, jx, ju, pr = _arr([0.0] * n), _arr([0.0] * n * n), _arr([0.0] * n * m), _arr([0.0] * n)
        getattr(self.lib, f"eval_{j}")(_arr(p), _arr(u), _arr(x), f, jx, ju, pr)
        return {
            "rhs": np.array(f[:n]),
            "jac_x": np.array(jx[: n * n]).reshape(n, n),
            "jac_u": np.array(ju[: n * m]).reshape(n, m),
            "project": np.array(pr[:n]),
        }

    def integrate(self, case: Case, p, u, y0, t_end: float) -> np.ndarray:
        y = _arr(y0)
        getattr(self.lib, f"integrate_{self.symbols[case.id]}")(_arr(p), _arr(u), y, ctypes.c_double(t_end))
        return np.array(y[: case.n])


JAVA_HARNESS = """
import java.io.*;
import java.lang.reflect.Method;
import java.util.*;
import org.apache.commons.math3.ode.FirstOrderDifferentialEquations;
import org.apache.commons.math3.ode.nonstiff.DormandPrince853Integrator;

/** Reads requests (one per line) and answers each on one line; see test_codegen_harness.py. */
public class Harness {
    static double[] read(StringTokenizer in, int n) {
        double[] v = new double[n];
        for (int i = 0; i < n; i++) v[i] = Double.parseDouble(in.nextToken());
        return v;
    }
    static String show(double[] v) {
        StringBuilder b = new StringBuilder();
        for (double x : v) b.append(' ').append(x);
        return b.toString();
    }
    public static void main(String[] args) throws Exception {
        BufferedReader r = new BufferedReader(new InputStreamReader(System.in));
        PrintStream out = System.out;
        String line;
        while ((line = r.readLine()) != null) {
            StringTokenizer in = new StringTokenizer(line);
            String op = in.nextToken();
            Class<?> c = Class.forName(in.nextToken());
            Object model = c.getConstructor().newInstance();
            int k = Integer.parseInt(in.nextToken()), m = Integer.parseInt(in.nextToken()),
                n = Integer.parseInt(in.nextToken());
            c.getMethod("setParameters", double[].class).invoke(model, (Object) read(in, k));
            c.getMethod("setAction", double[].class).invoke(model, (Object) read(in, m));
            double[] y = read(in, n);
            if (op.equals("E")) {
                double[] f = new double[n];
                ((FirstOrderDifferentialEquations) model).computeDerivatives(0.0, y, f);
                double[][] jx = new double[n][n], ju = new double[n][m];
                c.getMethod("computeMainStateJacobian", double.class, double[].class, double[].class, double[][].class)
                    .invoke(model, 0.0, y, f, jx);
                c.getMethod("computeActionJacobian", double.class, double[].class, double[][].class)
                    .invoke(model, 0.0, y, ju);
                double[] pr = y.clone();
                c.getMethod("project", double[].class).invoke(model, (Object) pr);
                StringBuilder b = new StringBuilder(show(f));
                for (double[] row : jx) b.append(show(row));
                for (double[] row : ju) b.append(show(row));
                out.println(b.append(show(pr)).toString().trim());
            } else {
                double tEnd = Double.parseDouble(in.nextToken());
                double[] end = new double[n];
                new DormandPrince853Integrator(1e-12, 1.0, 1e-13, 1e-13)
                    .integrate((FirstOrderDifferentialEquations) model, 0.0, y, tEnd, end);
                out.println(show(end).trim());
            }
        }
    }
}
"""


class BuiltJava:
    """Every document's Java, compiled in as few javac runs as the class names allow: documents
    that define the same class (the paper's listings and their versions with values, say) go to
    different groups, each compiled into its own folder and asked by its own JVM."""

    def __init__(self, out: Path) -> None:
        src = out / "src"
        folders = generate_all("java", src)
        harness = out / "Harness.java"
        harness.write_text(JAVA_HARNESS)
        # Each document was generated into its own folder, so the interface of a package shared
        # by several documents appears once per folder: the first one of a group is compiled.
        groups: list[dict[str, str]] = []  # per group: class file key → source
        self.group: dict[str, int] = {}  # document stem → its group
        for stem, folder in folders.items():
            files = {p.relative_to(folder).as_posix(): str(p) for p in sorted(folder.rglob("*.java"))}
            own = {k for k in files if not k.endswith("/IFirstOrderModel.java")}
            g = next((i for i, group in enumerate(groups) if not own & set(group)), len(groups))
            if g == len(groups):
                groups.append({})
            for key, source in files.items():
                groups[g].setdefault(key, source)
            self.group[stem] = g
        self.classes = [out / f"classes{i}" for i in range(len(groups))]
        for classes, group in zip(self.classes, groups, strict=True):
            javac = ["javac", "-Xlint:all", "-Werror", "-encoding", "US-ASCII", "-cp", str(COMMONS_MATH)]
            run([*javac, "-d", str(classes), *group.values(), str(harness)])

    def _ask(self, cases: list[Case], lines: list[str]) -> list[list[float]]:
        """Each line asked of the JVM of its case's group; the answers in the order asked."""
        answers: list[list[float] | None] = [None] * len(lines)
        for g, classes in enumerate(self.classes):
            mine = [i for i, case in enumerate(cases) if self.group[case.path.stem] == g]
            if not mine:
                continue
            cp = f"{classes}{os.pathsep}{COMMONS_MATH}"
            result = run(["java", "-cp", cp, "Harness"], input="\n".join(lines[i] for i in mine) + "\n")
            rows = result.stdout.splitlines()
            assert len(rows) == len(mine), result.stdout
            for i, row in zip(mine, rows, strict=True):
                answers[i] = [float(v) for v in row.split()]
        return answers  # type: ignore[return-value]

    @staticmethod
    def request(op: str, case: Case, p, u, x, *extra) -> str:
        cls = f"{case.model.package or DEFAULT_PACKAGE}.{identifier_of(case, 'java')}"
        values = [*p, *u, *x, *extra]
        return " ".join([op, cls, str(case.k), str(case.m), str(case.n), *(repr(float(v)) for v in values)])

    def evaluate_many(self, requests: list[tuple[Case, tuple]]) -> list[dict]:
        rows = self._ask([c for c, _ in requests], [self.request("E", c, *point) for c, point in requests])
        out = []
        for (case, _), row in zip(requests, rows, strict=True):
            n, m = case.n, case.m
            v = np.array(row)
            out.append(
                {
                    "rhs": v[:n],
                    "jac_x": v[n : n + n * n].reshape(n, n),
                    "jac_u": v[n + n * n : n + n * n + n * m].reshape(n, m),
                    "project": v[n + n * n + n * m :],
                }
            )
        return out

    def integrate_many(self, requests: list[tuple[Case, tuple, float]]) -> list[np.ndarray]:
        rows = self._ask([c for c, _, _ in requests], [self.request("I", c, *point, t) for c, point, t in requests])
        return [np.array(r) for r in rows]


def have_java() -> bool:
    return bool(shutil.which("javac") and shutil.which("java") and COMMONS_MATH.exists())


def have_gcc() -> bool:
    return bool(shutil.which("gcc"))


def have_gpp() -> bool:
    return bool(shutil.which("g++") and BOOST_ODEINT.exists())


# -- values, limits and angles: what every target exposes, read back from the running code ----------
@dataclass(frozen=True)
class ValuesRequest:
    """What to ask one model of a document: its arrays of defaults, limits and periodic flags; the
    projection of `states` (with parameters `params`); and f at `state` with action `action` from
    a model as constructed, no parameter set ("fresh": C passes its M_P_DEFAULT)."""

    model: str
    params: tuple[float, ...]
    states: tuple[tuple[float, ...], ...]
    action: tuple[float, ...]
    state: tuple[float, ...]


#: What a probe answers per model: a list of floats per key (`project`: one list per state), and
#: `fresh`: f of a model as constructed, or the message of the error that refused it.
VALUE_KEYS = ("defaults", "u_lo", "u_hi", "y_lo", "y_hi", "periodic")


def idents(document: dcml.Document, target: str) -> dict[str, str]:
    """Model name → its identifier in `target`."""
    from dcml.codegen.emitter import build_units

    return {u.model.name: u.ident for u in build_units(list(document.models), codegen.backend(target))}


def _parse_probe(stdout: str) -> dict[str, dict]:
    """Lines `<model> <key> <values…>` (`<model> error <message>` for a refused fresh model)."""
    out: dict[str, dict] = {}
    for line in stdout.splitlines():
        model, key, *rest = line.split(" ")
        entry = out.setdefault(model, {"project": []})
        if key == "error":
            entry["fresh"] = " ".join(rest)
        elif key == "project":
            entry["project"].append([float(v) for v in rest])
        else:
            entry[key] = [float(v) for v in rest]
    return out


def _literals(values, at_least: int = 0) -> str:
    items = [repr(float(v)) for v in values] or ["0.0"] * at_least
    return ", ".join(items)


def probe_python(document: dcml.Document, out: Path, requests: list[ValuesRequest]) -> dict[str, dict]:
    folder = out / "python"
    codegen.write(codegen.generate(document, "python", source="values.dcml"), folder)
    module = python_module(folder / "values.py", "dcml_values_probe")
    names = idents(document, "python")
    found = {}
    for r in requests:
        cls = getattr(module, names[r.model])
        entry = {
            "defaults": [cls.PARAM_DEFAULTS.get(p, math.nan) for p in cls.PARAMS],
            "u_lo": [lo for lo, _ in cls.ACTION_BOUNDS],
            "u_hi": [hi for _, hi in cls.ACTION_BOUNDS],
            "y_lo": [lo for lo, _ in cls.CONFIG_BOUNDS],
            "y_hi": [hi for _, hi in cls.CONFIG_BOUNDS],
            "periodic": [float(v) for v in cls.PERIODIC],
            "project": [list(cls(parameters=list(r.params)).project(list(y))) for y in r.states],
        }
        try:
            entry["fresh"] = cls(action=list(r.action)).rhs(0.0, list(r.state))
        except TypeError as e:
            entry["fresh"] = str(e)
        found[r.model] = entry
    return found


C_PROBE = """
#include <stdio.h>
#include "values.h"

static void show(const char *model, const char *key, const double *v, int n)
{
    int i;
    printf("%s %s", model, key);
    for (i = 0; i < n; ++i)
        printf(" %.17g", v[i]);
    printf("\\n");
}

static void show_int(const char *model, const char *key, const int *v, int n)
{
    int i;
    printf("%s %s", model, key);
    for (i = 0; i < n; ++i)
        printf(" %d", v[i]);
    printf("\\n");
}

int main(void)
{
"""


def probe_c(document: dcml.Document, out: Path, requests: list[ValuesRequest]) -> dict[str, dict]:
    """The generated C compiled strictly, read by a driver (C has no error to show: `fresh` is f
    with p = M_P_DEFAULT, NaN where a parameter has no default)."""
    folder = out / "c"
    codegen.write(codegen.generate(document, "c", source="values.dcml"), folder)
    names = idents(document, "c")
    body = [C_PROBE]
    for r in requests:
        m, n = names[r.model], len(r.state)
        body += [
            f'    show("{r.model}", "defaults", {m}_P_DEFAULT, {m}_NP);',
            f'    show("{r.model}", "u_lo", {m}_U_LO, {m}_NU);',
            f'    show("{r.model}", "u_hi", {m}_U_HI, {m}_NU);',
            f'    show("{r.model}", "y_lo", {m}_Y_LO, {m}_NX);',
            f'    show("{r.model}", "y_hi", {m}_Y_HI, {m}_NX);',
            f'    show_int("{r.model}", "periodic", {m}_Y_PERIODIC, {m}_NX);',
        ]
        for y in r.states:
            body += [
                "    {",
                f"        double y[] = {{{_literals(y)}}}, u[] = {{{_literals(r.action, 1)}}};",
                f"        const double p[] = {{{_literals(r.params, 1)}}};",
                f"        {m}_project(y, u, p);",
                f'        show("{r.model}", "project", y, {n});',
                "    }",
            ]
        body += [
            "    {",
            f"        double y[] = {{{_literals(r.state)}}}, u[] = {{{_literals(r.action, 1)}}}, f[{n}];",
            f"        {m}_rhs(y, u, {m}_P_DEFAULT, f);",
            f'        show("{r.model}", "fresh", f, {n});',
            "    }",
        ]
    (folder / "probe.c").write_text("\n".join(body) + "\n    return 0;\n}\n")
    objects = []
    for source in sorted(folder.glob("*.c")):
        obj = source.with_suffix(".o")
        flags = STRICT_C if source.name != "probe.c" else ["-std=c99", "-Wall"]
        run(["gcc", *flags, "-c", str(source), "-o", str(obj)])
        objects.append(str(obj))
    run(["gcc", *objects, "-o", str(folder / "probe"), "-lm"])
    return _parse_probe(run([str(folder / "probe")]).stdout)


CPP_PROBE = """
#include <cstdio>
#include <stdexcept>
#include <vector>
#include "values.hpp"

template <class A>
static void show(const char *model, const char *key, const A &values) {
    std::printf("%s %s", model, key);
    for (auto v : values) std::printf(" %.17g", static_cast<double>(v));
    std::printf("\\n");
}

int main() {
"""


def probe_cpp(document: dcml.Document, out: Path, requests: list[ValuesRequest]) -> dict[str, dict]:
    """The generated header compiled as strict C++17 with a driver: `fresh` is f of a default-
    constructed model, or the std::logic_error that refused it."""
    folder = out / "cpp"
    codegen.write(codegen.generate(document, "cpp", source="values.dcml"), folder)
    names = idents(document, "cpp")
    body = [CPP_PROBE]
    for r in requests:
        ns = (document.model(r.model).package or DEFAULT_PACKAGE).replace(".", "::")
        cls, q = f"{ns}::{names[r.model]}", f'"{r.model}"'
        body += [
            "    {",
            f"        using M = {cls};",
            f'        show({q}, "defaults", M::P_DEFAULT);',
            f'        show({q}, "u_lo", M::U_LO);',
            f'        show({q}, "u_hi", M::U_HI);',
            f'        show({q}, "y_lo", M::Y_LO);',
            f'        show({q}, "y_hi", M::Y_HI);',
            f'        show({q}, "periodic", M::Y_PERIODIC);',
        ]
        for y in r.states:
            body += [
                "        {",
                "            M model;",
                f"            model.set_parameters(std::vector<double>{{{_literals(r.params)}}});",
                f"            M::state_type y{{{{{_literals(y)}}}}};",
                "            model.project(y);",
                f'            show({q}, "project", y);',
                "        }",
            ]
        body += [
            "        M model;",
            f"        model.set_action(std::vector<double>{{{_literals(r.action)}}});",
            f"        M::state_type y{{{{{_literals(r.state)}}}}};",
            "        std::vector<double> f(M::dimension);",
            "        try {",
            "            model(y, f, 0.0);",
            f'            show({q}, "fresh", f);',
            "        } catch (const std::logic_error &e) {",
            f'            std::printf("%s error %s\\n", {q}, e.what());',
            "        }",
            "    }",
        ]
    (folder / "probe.cpp").write_text("\n".join(body) + "\n    return 0;\n}\n")
    run(["g++", *STRICT_CPP, str(folder / "probe.cpp"), "-o", str(folder / "probe")])
    return _parse_probe(run([str(folder / "probe")]).stdout)


def probe_java(document: dcml.Document, out: Path, requests: list[ValuesRequest]) -> dict[str, dict]:
    """The generated Java compiled with -Xlint:all -Werror against Commons Math, read through
    IFirstOrderModel: `fresh` is f of a model made by the no-argument constructor, or the
    IllegalStateException that refused it."""
    folder = out / "java"
    codegen.write(codegen.generate(document, "java", source="values.dcml"), folder / "src")
    names = idents(document, "java")
    body = []
    for r in requests:
        package = document.model(r.model).package or DEFAULT_PACKAGE
        q = f'"{r.model}"'
        body += [
            "        {",
            f"            {package}.IFirstOrderModel m = new {package}.{names[r.model]}();",
            f'            show({q}, "defaults", m.getParameterDefaults());',
            "            double[][] ub = m.getActionBounds(), yb = m.getConfigurationBounds();",
            "            double[] ulo = new double[ub.length], uhi = new double[ub.length];",
            "            double[] ylo = new double[yb.length], yhi = new double[yb.length];",
            "            double[] per = new double[yb.length];",
            "            for (int i = 0; i < ub.length; i++) { ulo[i] = ub[i][0]; uhi[i] = ub[i][1]; }",
            "            for (int i = 0; i < yb.length; i++) {",
            "                ylo[i] = yb[i][0]; yhi[i] = yb[i][1]; per[i] = m.isPeriodic(i) ? 1.0 : 0.0;",
            "            }",
            "            if (ub.length > 0) ub[0][0] = 42.0;  // a copy: the model's own limits stay",
            "            if (ub.length > 0 && m.getActionBounds()[0][0] == 42.0)",
            '                throw new AssertionError("not a copy");',
            f'            show({q}, "u_lo", ulo);',
            f'            show({q}, "u_hi", uhi);',
            f'            show({q}, "y_lo", ylo);',
            f'            show({q}, "y_hi", yhi);',
            f'            show({q}, "periodic", per);',
            f"            m.setParameters(new double[] {{{_literals(r.params)}}});",
        ]
        for j, y in enumerate(r.states):
            body += [
                f"            double[] y{j} = {{{_literals(y)}}};",
                f"            m.project(y{j});",
                f'            show({q}, "project", y{j});',
            ]
        body += [
            f"            {package}.IFirstOrderModel fresh = new {package}.{names[r.model]}();",
            f"            fresh.setAction(new double[] {{{_literals(r.action)}}});",
            f"            double[] f = new double[{len(r.state)}];",
            "            try {",
            f"                fresh.computeDerivatives(0.0, new double[] {{{_literals(r.state)}}}, f);",
            f'                show({q}, "fresh", f);',
            "            } catch (IllegalStateException e) {",
            f'                System.out.println({q} + " error " + e.getMessage());',
            "            }",
            "        }",
        ]
    probe = folder / "Probe.java"
    probe.write_text(_JAVA_MAIN.replace("BODY", "\n".join(body)))
    sources = sorted(map(str, (folder / "src").rglob("*.java")))
    classes = folder / "classes"
    javac = ["javac", "-Xlint:all", "-Werror", "-encoding", "US-ASCII", "-cp", str(COMMONS_MATH)]
    run([*javac, "-d", str(classes), *sources, str(probe)])
    result = run(["java", "-cp", f"{classes}{os.pathsep}{COMMONS_MATH}", "Probe"])
    return _parse_probe(result.stdout)


_JAVA_MAIN = """
public class Probe {
    static void show(String model, String key, double[] v) {
        StringBuilder b = new StringBuilder(model + " " + key);
        for (double x : v) b.append(' ').append(x);
        System.out.println(b);
    }

    public static void main(String[] args) {
BODY
    }
}
"""
