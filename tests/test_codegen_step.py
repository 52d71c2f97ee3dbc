"""The discrete-time steps (`step_euler`, `step_rk4`) of every target, compiled and run: y⁺ equals
a hand-written RK4 (or Euler) over the generated right-hand side, followed by the generated
projection; ∂y⁺/∂y and ∂y⁺/∂u match central differences of that reference; Java (against Commons
Math), C (gcc), C++ (g++) and Python (scalar and batched) agree with each other. Models: the
differential drive (periodic heading), BART (algebraic and periodic configurations), the paper's
differential drive (neither: no projection) and the unicycle."""

from __future__ import annotations

import ctypes
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import dcml
import numpy as np
import pytest
from dcml import codegen
from test_codegen_harness import (
    COMMONS_MATH,
    STRICT_C,
    STRICT_CPP,
    _arr,
    have_gcc,
    have_java,
    python_module,
    require,
    run,
)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
#: (file, model, identifier in every target)
MODELS = (
    ("differential-drive.dcml", "DifferentialDrive"),
    ("bart.dcml", "Bart"),
    ("listing1-differential-drive.dcml", "DifferentialDrive"),
    ("unicycle.dcml", "Unicycle"),
)
STEPS = ("step_euler", "step_rk4")
H = 0.05


def _document(file: str) -> dcml.Document:
    return dcml.load(EXAMPLES / file)


def _generate(target: str, file: str, out: Path) -> Path:
    folder = out / target / Path(file).stem
    codegen.write(codegen.generate(_document(file), target, source=file), folder)
    return folder


@pytest.fixture(scope="module")
def python_models(tmp_path_factory):
    out = tmp_path_factory.mktemp("py")
    models = {}
    for file, name in MODELS:
        (path,) = _generate("python", file, out).glob("*.py")
        module = python_module(path, f"dcml_step_{Path(file).stem.replace('-', '_')}")
        cls = getattr(module, name)
        params = [cls.PARAM_DEFAULTS.get(p, 0.3) for p in cls.PARAMS]
        models[file] = cls(parameters=params)
    return models


def _point(model, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A consistent state (projected) with headings away from their seam, and an action inside its limits."""
    rng = np.random.default_rng(seed)
    y = rng.uniform(-1.5, 1.5, len(model.CONFIGS))
    lo, hi = np.array(model.ACTION_BOUNDS).T
    u = rng.uniform(np.maximum(lo, -3.0), np.minimum(hi, 3.0))
    return np.array(model.project(list(y))), u


def reference(model, step: str, y, u, h: float, project: bool = True) -> np.ndarray:
    """The step written out here over the generated right-hand side (and projection)."""
    model.set_action(list(u))

    def f(x):
        return np.array(model.rhs(0.0, list(x)))

    y = np.asarray(y, dtype=float)
    if step == "step_euler":
        out = y + h * f(y)
    else:
        k1 = f(y)
        k2 = f(y + h / 2 * k1)
        k3 = f(y + h / 2 * k2)
        k4 = f(y + h * k3)
        out = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(model.project(list(out))) if project else out


def central(fun, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    cols = []
    for j in range(len(x)):
        e = np.zeros(len(x))
        e[j] = eps
        cols.append((fun(x + e) - fun(x - e)) / (2 * eps))
    return np.array(cols).T.reshape(-1, len(x))


def python_step(model, step: str, y, u, h: float):
    out, dy, du = getattr(model, step)(list(y), list(u), h, sensitivities=True)
    return np.array(out), np.array(dy).reshape(len(y), len(y)), np.array(du).reshape(len(y), len(u))


@pytest.mark.parametrize("step", STEPS)
@pytest.mark.parametrize("file", [f for f, _ in MODELS])
def test_python_step_is_the_stages_over_the_generated_rhs(python_models, file, step):
    model = python_models[file]
    for seed in range(3):
        y, u = _point(model, seed)
        out, dy, du = python_step(model, step, y, u, H)
        np.testing.assert_allclose(out, reference(model, step, y, u, H), rtol=0, atol=1e-12)
        # without sensitivities: the same state
        assert getattr(model, step)(list(y), list(u), H) == list(out)
        fd_y = central(lambda x, u=u: reference(model, step, x, u, H), y)
        fd_u = central(lambda v, y=y: reference(model, step, y, v, H), u)
        np.testing.assert_allclose(dy, fd_y, rtol=0, atol=1e-7)
        np.testing.assert_allclose(du, fd_u, rtol=0, atol=1e-7)


def test_the_sensitivities_are_exact_not_differences(python_models):
    """RK4's ∂y⁺/∂y agrees with the stage-by-stage chain rule written here with the generated
    Jacobians to rounding, far tighter than any difference quotient could."""
    model = python_models["bart.dcml"]
    y, u = _point(model, 7)
    model.set_action(list(u))

    def f(x):
        return np.array(model.rhs(0.0, list(x)))

    def a(x):
        return np.array(model.jac(0.0, list(x)))

    h, n = 0.2, len(y)
    eye = np.eye(n)
    k1 = f(y)
    d1 = a(y)
    z2 = y + h / 2 * k1
    d2 = a(z2) @ (eye + h / 2 * d1)
    k2 = f(z2)
    z3 = y + h / 2 * k2
    d3 = a(z3) @ (eye + h / 2 * d2)
    k3 = f(z3)
    d4 = a(y + h * k3) @ (eye + h * d3)
    yh = y + h / 6 * (k1 + 2 * f(z2) + 2 * k3 + f(y + h * k3))
    expected = np.array(model.jac_project(list(yh))) @ (eye + h / 6 * (d1 + 2 * d2 + 2 * d3 + d4))
    _, dy, _ = python_step(model, "step_rk4", y, u, h)
    np.testing.assert_allclose(dy, expected, rtol=0, atol=1e-13)


@pytest.mark.parametrize("step", STEPS)
def test_a_step_across_the_seam_wraps_and_its_sensitivity_is_the_unwrapped_ones(python_models, step):
    model = python_models["differential-drive.dcml"]
    y = np.array([0.2, -0.1, math.pi - 1e-3])
    u = np.array([-2.0, 2.0])  # turning counter-clockwise: the heading crosses +pi
    out, dy, du = python_step(model, step, y, u, H)
    unwrapped = reference(model, step, y, u, H, project=False)
    assert unwrapped[2] > math.pi and -math.pi <= out[2] < -math.pi + 0.1
    np.testing.assert_allclose(out[2], unwrapped[2] - 2 * math.pi, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dy, central(lambda x: reference(model, step, x, u, H, project=False), y), atol=1e-7)
    np.testing.assert_allclose(du, central(lambda v: reference(model, step, y, v, H, project=False), u), atol=1e-7)


@pytest.mark.parametrize("step", STEPS)
def test_batched_step_equals_the_scalar_one(python_models, step):
    model = python_models["bart.dcml"]
    points = [_point(model, s) for s in range(5)]
    Y = np.array([y for y, _ in points])
    U = np.array([u for _, u in points])
    out, dy, du = getattr(model, f"{step}_batch")(Y, U, H, sensitivities=True)
    assert out.shape == Y.shape and dy.shape == (5, 9, 9) and du.shape == (5, 9, 4)
    np.testing.assert_array_equal(getattr(model, f"{step}_batch")(Y, U, H), out)
    for i, (y, u) in enumerate(points):
        expected = python_step(model, step, y, u, H)
        for got, want in zip((out[i], dy[i], du[i]), expected, strict=True):
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


# -- the compiled targets, against the Python one ------------------------------------------------
def _cases(python_models):
    """(file, model name, python model, y, u, p) for each model and two points."""
    out = []
    for file, name in MODELS:
        model = python_models[file]
        for seed in (11, 12):
            y, u = _point(model, seed)
            out.append((file, name, model, y, u, np.array(model._p)))
    return out


def _expected(model, y, u):
    return {step: python_step(model, step, y, u, H) for step in STEPS}


def _close(got, expected, where):
    for step in STEPS:
        for a, b, what in zip(got[step], expected[step], ("y+", "dy+/dy", "dy+/du"), strict=True):
            np.testing.assert_allclose(
                np.reshape(a, np.shape(b)), b, rtol=0, atol=1e-12, err_msg=f"{where} {step} {what}"
            )


def test_c_steps_agree_with_python(python_models, tmp_path):
    require(have_gcc(), "gcc")
    libs = {}
    for file, _ in MODELS:
        folder = _generate("c", file, tmp_path)
        lib = tmp_path / f"lib{Path(file).stem}.so"
        run(["gcc", *STRICT_C, "-O2", "-shared", "-fPIC", *map(str, folder.glob("*.c")), "-o", str(lib), "-lm"])
        libs[file] = ctypes.CDLL(str(lib))
    for file, name, model, y, u, p in _cases(python_models):
        n, m = len(y), len(u)
        got = {}
        for step in STEPS:
            fn = getattr(libs[file], f"{name}_{step}")
            out, dy, du = _arr([0.0] * n), _arr([0.0] * n * n), _arr([0.0] * n * m)
            fn(_arr(y), _arr(u), _arr(p), ctypes.c_double(H), out, dy, du)
            got[step] = (out[:n], dy[: n * n], du[: n * m])
            # NULL sensitivities: y⁺ alone, in place (y_next may be y)
            state = _arr(y)
            fn(state, _arr(u), _arr(p), ctypes.c_double(H), state, None, None)
            assert state[:n] == list(out[:n])
        _close(got, _expected(model, y, u), f"C {file}")


_CPP_WRAPPER = textwrap.dedent(
    """
    extern "C" void step_{i}(int which, const double *p, const double *u, const double *y, double h,
                             double *out, double *dy, double *du) {{
        {cls} model;
        model.set_parameters(std::vector<double>(p, p + {cls}::parameter_dimension));
        std::vector<double> state(y, y + {cls}::dimension), next({cls}::dimension);
        std::vector<double> action(u, u + {cls}::action_dimension);
        if (which == 0) model.step_euler(state, action, h, next, dy, du);
        else model.step_rk4(state, action, h, next, dy, du);
        for (std::size_t k = 0; k < next.size(); k++) out[k] = next[k];
    }}
    """
)


def test_cpp_steps_agree_with_python(python_models, tmp_path):
    require(have_gcc() and bool(__import__("shutil").which("g++")), "g++")
    # the standard headers first: each generated header is included inside a namespace of its own
    headers = ("array", "cmath", "cstddef", "initializer_list", "iterator", "limits", "stdexcept", "vector")
    lines = [f"#include <{h}>" for h in headers]
    index = {}
    for i, (file, name) in enumerate(MODELS):
        (header,) = _generate("cpp", file, tmp_path).glob("*.hpp")
        package = _document(file).model(name).package or "dcml.generated"
        lines += [f"namespace doc{i} {{", f'#include "{header}"', "}"]
        lines.append(_CPP_WRAPPER.format(i=i, cls=f"doc{i}::{package.replace('.', '::')}::{name}"))
        index[file] = i
    source = tmp_path / "steps.cpp"
    source.write_text("\n".join(lines))
    lib = tmp_path / "libsteps.so"
    run(["g++", *STRICT_CPP, "-O1", "-shared", "-fPIC", str(source), "-o", str(lib)])
    steps = ctypes.CDLL(str(lib))
    for file, _, model, y, u, p in _cases(python_models):
        n, m = len(y), len(u)
        got = {}
        for which, step in enumerate(STEPS):
            out, dy, du = _arr([0.0] * n), _arr([0.0] * n * n), _arr([0.0] * n * m)
            getattr(steps, f"step_{index[file]}")(which, _arr(p), _arr(u), _arr(y), ctypes.c_double(H), out, dy, du)
            got[step] = (out[:n], dy[: n * n], du[: n * m])
        _close(got, _expected(model, y, u), f"C++ {file}")


_JAVA_MAIN = textwrap.dedent(
    """
    import java.util.Scanner;

    public class StepHarness {
        public static void main(String[] args) throws Exception {
            Scanner in = new Scanner(System.in).useLocale(java.util.Locale.ROOT);
            StringBuilder out = new StringBuilder();
            while (in.hasNext()) {
                String cls = in.next(), step = in.next();
                int k = in.nextInt(), m = in.nextInt(), n = in.nextInt();
                double h = Double.parseDouble(in.next());
                double[] p = read(in, k), u = read(in, m), y = read(in, n);
                Object model = Class.forName(cls).getConstructor().newInstance();
                model.getClass().getMethod("setParameters", double[].class).invoke(model, (Object) p);
                double[] next = new double[n];
                double[][] dy = new double[n][n], du = new double[n][m];
                model.getClass()
                    .getMethod(step, double[].class, double[].class, double.class, double[].class,
                               double[][].class, double[][].class)
                    .invoke(model, y, u, h, next, dy, du);
                for (double v : next) out.append(Double.toString(v)).append(' ');
                for (double[] row : dy) for (double v : row) out.append(Double.toString(v)).append(' ');
                for (double[] row : du) for (double v : row) out.append(Double.toString(v)).append(' ');
                out.append('\\n');
            }
            System.out.print(out);
        }

        private static double[] read(Scanner in, int size) {
            double[] v = new double[size];
            for (int i = 0; i < size; i++) v[i] = Double.parseDouble(in.next());
            return v;
        }
    }
    """
)


def test_java_steps_agree_with_python(python_models, tmp_path):
    require(have_java(), "javac with Commons Math 3 (libcommons-math3-java)")
    harness = tmp_path / "StepHarness.java"
    harness.write_text(_JAVA_MAIN)
    cases = _cases(python_models)
    by_file: dict[str, list] = {}
    for case in cases:
        by_file.setdefault(case[0], []).append(case)
    for file, mine in by_file.items():  # one class path per document: two of them share a class name
        folder = _generate("java", file, tmp_path)
        classes = tmp_path / f"classes-{Path(file).stem}"
        sources = [str(p) for p in folder.rglob("*.java")]
        run(["javac", "-Xlint:all", "-Werror", "-cp", str(COMMONS_MATH), "-d", str(classes), *sources, str(harness)])
        requests = []
        for _, name, _, y, u, p in mine:
            package = _document(file).model(name).package or "dcml.generated"
            for step in STEPS:
                method = "stepEuler" if step == "step_euler" else "stepRk4"
                values = " ".join(repr(float(v)) for v in [*p, *u, *y])
                requests.append(f"{package}.{name} {method} {len(p)} {len(u)} {len(y)} {H!r} {values}")
        result = run(["java", "-cp", f"{classes}:{COMMONS_MATH}", "StepHarness"], input="\n".join(requests) + "\n")
        rows = iter(result.stdout.splitlines())
        for _, _, model, y, u, _ in mine:
            n, m = len(y), len(u)
            got = {}
            for step in STEPS:
                v = np.array([float(x) for x in next(rows).split()])
                got[step] = (v[:n], v[n : n + n * n], v[n + n * n :])
                assert len(got[step][2]) == n * m
            _close(got, _expected(model, y, u), f"Java {file}")


def test_a_new_tableau_is_one_edit_that_every_target_prints(tmp_path):
    """Heun's method registered as a tableau alone: every backend prints it (the C compiles), and
    the Python one is Heun's step over the generated rhs."""
    probe = textwrap.dedent(
        f"""
        from fractions import Fraction
        from dcml.codegen import kernels
        half = Fraction(1, 2)
        kernels.STEPS += (kernels.StepSpec("step_heun", "one Heun step", ((), (Fraction(1),)), (half, half)),)
        import dcml
        from dcml import codegen
        document = dcml.load({str(EXAMPLES / "differential-drive.dcml")!r})
        for target in codegen.TARGETS:
            files = codegen.generate(document, target, source="dd.dcml")
            assert any("heun" in text.lower() for text in files.values()), target
            codegen.write(files, {str(tmp_path)!r} + "/" + target)
        """
    )
    subprocess.run([sys.executable, "-c", probe], check=True, capture_output=True, text=True)
    (path,) = (tmp_path / "python").glob("*.py")
    model = python_module(path, "dcml_step_heun").DifferentialDrive()
    y, u = np.array([0.1, 0.2, 0.3]), np.array([1.0, 2.0])
    model.set_action(list(u))

    def f(x):
        return np.array(model.rhs(0.0, list(x)))

    expected = y + H / 2 * (f(y) + f(y + H * f(y)))
    out, dy, _ = python_step(model, "step_heun", y, u, H)
    np.testing.assert_allclose(out, expected, rtol=0, atol=1e-15)
    np.testing.assert_allclose(dy, central(lambda x: np.array(model.step_heun(list(x), list(u), H)), y), atol=1e-7)
    if have_gcc():
        run(["gcc", *STRICT_C, "-c", *map(str, (tmp_path / "c").glob("*.c")), "-o", str(tmp_path / "heun.o")])


def test_a_backend_without_an_entry_for_a_step_is_refused():
    from dcml.codegen.backend import Backend
    from dcml.codegen.kernels import KERNELS

    with pytest.raises(TypeError, match="add step_rk4 to its `steps`"):

        class Partial(Backend):
            name = dialect = "c"
            model_reserved = frozenset()
            kernels = dict.fromkeys(spec.name for spec in KERNELS)
            steps = {"step_euler": None}  # noqa: RUF012

            def emit(self, units, ctx):
                return {}
