"""Every target, compiled and run with its real toolchain: javac against Commons Math 3
with DormandPrince853, gcc in strict C99 through ctypes, g++ with Boost.Odeint's dopri5, and the
generated Python with SciPy. On every example and safety-corpus model, all targets agree with
each other and with an independent NumPy evaluation; Jacobians match central differences;
integration reproduces the differential drive's circle and keeps BART's algebraic
configurations consistent. Each target is built once per session."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest
from test_codegen_harness import (
    BuiltC,
    BuiltCpp,
    BuiltJava,
    BuiltPython,
    _arr,
    angle_aware_residual,
    assert_close,
    cases,
    central_differences,
    have_gcc,
    have_gpp,
    have_java,
    identifier_of,
    random_point,
    reference_f,
    reference_projection,
    require,
)

CASES = cases()
POINTS = 3  # random (p, u, x) per model
KERNELS = ("rhs", "jac_x", "jac_u", "project")


def points(case):
    rng = np.random.default_rng(sum(map(ord, case.id)))  # deterministic per model
    return [random_point(case, rng) for _ in range(POINTS)]


@pytest.fixture(scope="session")
def python_target(tmp_path_factory):
    return BuiltPython(tmp_path_factory.mktemp("python"))


@pytest.fixture(scope="session")
def c_target(tmp_path_factory):
    require(have_gcc(), "gcc")
    return BuiltC(tmp_path_factory.mktemp("c"))


@pytest.fixture(scope="session")
def cpp_target(tmp_path_factory):
    require(have_gpp(), "g++ with Boost (libboost-dev)")
    return BuiltCpp(tmp_path_factory.mktemp("cpp"), CASES)


@pytest.fixture(scope="session")
def java_target(tmp_path_factory):
    require(have_java(), "javac with Commons Math 3 (libcommons-math3-java)")
    return BuiltJava(tmp_path_factory.mktemp("java"))


@pytest.fixture(scope="session")
def java_results(java_target):
    """Every evaluation the Java tests need, in one JVM run."""
    requests = [(case, point) for case in CASES for point in points(case)]
    keys = [(c.id, i % POINTS) for i, (c, _) in enumerate(requests)]
    return dict(zip(keys, java_target.evaluate_many(requests), strict=True))


@pytest.fixture(scope="session")
def results(python_target, c_target, cpp_target, java_results):
    """{target: {(case id, point index): {kernel: array}}}."""
    out = {"java": java_results}
    for name, built in (("python", python_target), ("c", c_target), ("cpp", cpp_target)):
        out[name] = {(c.id, i): built.evaluate(c, *pt) for c in CASES for i, pt in enumerate(points(c))}
    return out


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_targets_agree_with_reference(case, results):
    for i, (p, u, x) in enumerate(points(case)):
        expected_f = reference_f(case.model, p, u, x)
        expected_projection = reference_projection(case.model, p, u, x)
        for target, table in results.items():
            got = table[(case.id, i)]
            assert_close(got["rhs"], expected_f, what=f"{target} f at point {i}")
            assert_close(got["project"], expected_projection, what=f"{target} projection at point {i}")


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_targets_agree_with_each_other(case, results):
    for i in range(POINTS):
        base = results["python"][(case.id, i)]
        for target in ("java", "c", "cpp"):
            for kernel in KERNELS:
                assert_close(results[target][(case.id, i)][kernel], base[kernel], what=f"{target} {kernel} point {i}")


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_jacobians_match_central_differences(case, results):
    for i, (p, u, x) in enumerate(points(case)):
        got = results["c"][(case.id, i)]
        # The state Jacobian is ∂f/∂y of the generated f over the whole vector: f reads the
        # differential configurations, so the algebraic columns are zero.
        fd_x = central_differences(lambda y, p=p, u=u: reference_f(case.model, p, u, y), x)
        fd_u = central_differences(lambda v, p=p, x=x: reference_f(case.model, p, v, x), u)
        assert_close(got["jac_x"], fd_x, tol=1e-6, what=f"df/dx at point {i}")
        assert_close(got["jac_u"], fd_u, tol=1e-6, what=f"df/du at point {i}")


def _case(name: str, stem: str):
    return next(c for c in CASES if c.model.name == name and c.path.stem == stem)


DRIVE, LISTING_BART = "listing1-differential-drive", "listing4-bart"


def _circle(p, u, y0, t):
    L, r = p
    u_l, u_r = u
    v, w = r / 2 * (u_l + u_r), r / L * (u_r - u_l)
    x0, y0_, th0 = y0
    th = th0 + w * t
    return np.array([x0 + v / w * (np.sin(th) - np.sin(th0)), y0_ - v / w * (np.cos(th) - np.cos(th0)), th])


CIRCLE = ((0.4, 0.1), (1.0, 2.0), np.array([0.5, -0.3, 0.2]), 3.0)


@pytest.mark.parametrize("target", ["python", "c", "cpp"])
def test_differential_drive_integrates_to_the_circle(target, request):
    built = request.getfixturevalue(f"{target}_target")
    case = _case("DifferentialDrive", DRIVE)
    p, u, y0, t = CIRCLE
    assert_close(built.integrate(case, p, u, y0, t), _circle(p, u, y0, t), tol=1e-8)


def test_differential_drive_integrates_to_the_circle_java(java_target):
    case = _case("DifferentialDrive", DRIVE)
    p, u, y0, t = CIRCLE
    (end,) = java_target.integrate_many([(case, (p, u, y0), t)])
    assert_close(end, _circle(p, u, y0, t), tol=1e-8)


BART = ((0.2, 0.05, 0.03), (1.0, 2.0, 1.5, -0.5), 2.0)


def _bart_start(case):
    p, u, _ = BART
    x0 = np.array([0, 0, 0, 0.25, 0.1, 0.3, -0.25, -0.1, -0.2])
    return p, u, reference_projection(case.model, p, u, x0)


@pytest.mark.parametrize("stem", [LISTING_BART, "bart"])  # the listing, and its version with periodic angles
@pytest.mark.parametrize("target", ["python", "c", "cpp", "java"])
def test_bart_algebraic_configurations_stay_consistent(target, stem, request):
    built = request.getfixturevalue(f"{target}_target")
    case = _case("Bart", stem)
    p, u, y0 = _bart_start(case)
    t = BART[2]
    end = built.integrate_many([(case, (p, u, y0), t)])[0] if target == "java" else built.integrate(case, p, u, y0, t)
    assert np.abs(end - y0).max() > 0.1  # it moved
    residual = angle_aware_residual(case.model, end, reference_projection(case.model, p, u, end))
    assert residual.max() < 1e-8


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.id)
def test_c_sparse_jacobians_hold_the_dense_nonzeros(case, c_target):
    # M_jac_x_nz / M_jac_u_nz: the structural nonzeros row by row, positions in M_*_row / M_*_col.
    lib, name = c_target.libs[case.path.stem], identifier_of(case, "c")
    n = case.n
    for p, u, x in points(case):
        dense = c_target.evaluate(case, p, u, x)
        for kernel, cols in (("jac_x", n), ("jac_u", case.m)):
            rows = (ctypes.c_int * (n + 1)).in_dll(lib, f"{name}_{kernel}_row")
            nnz = rows[n]
            assert rows[0] == 0 and all(rows[i] <= rows[i + 1] for i in range(n))
            columns = (ctypes.c_int * max(nnz, 1)).in_dll(lib, f"{name}_{kernel}_col")
            values = (ctypes.c_double * max(nnz, 1))()
            getattr(lib, f"{name}_{kernel}_nz")(_arr(x), _arr(u), _arr(p), values)
            rebuilt = np.zeros((n, cols))
            for i in range(n):
                got = [columns[k] for k in range(rows[i], rows[i + 1])]
                assert got == sorted(set(got)) and all(0 <= c < cols for c in got)
                rebuilt[i, got] = values[rows[i] : rows[i + 1]]
            assert_close(rebuilt, dense[kernel], tol=1e-15, what=f"{kernel}_nz")
            assert nnz == np.count_nonzero(case_pattern(case, kernel))


def case_pattern(case, kernel: str) -> np.ndarray:
    """The structural nonzeros of a Jacobian, from the symbolic layer."""
    from dcml.symbolic import lower

    k = getattr(lower(case.model), kernel)
    return np.array(k.nonzero).reshape(k.rows, k.cols)
