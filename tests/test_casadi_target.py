"""The CasADi target: generating it needs no CasADi; the generated module's functions agree with
the Python target (itself checked against Java, C and C++) to 1e-12 — f, the Jacobians, the
projection and the steps with their sensitivities — and with CasADi's own differentiation of the
step; inputs, outputs and symbols carry the model's names; defaults and bounds are the model's."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import dcml
import numpy as np
import pytest
from dcml import codegen
from test_codegen_harness import python_module

ca = pytest.importorskip("casadi", reason="the mpc extra (casadi) is not installed")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
MODELS = (
    ("differential-drive.dcml", "DifferentialDrive"),
    ("bart.dcml", "Bart"),
    ("listing1-differential-drive.dcml", "DifferentialDrive"),
    ("car-trailer.dcml", None),
)


def _load(target: str, file: str, out: Path):
    folder = out / target / Path(file).stem
    codegen.write(codegen.generate(dcml.load(EXAMPLES / file), target, source=file), folder)
    (path,) = folder.glob("*.py")
    return python_module(path, f"dcml_{target}_{Path(file).stem.replace('-', '_')}")


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    """(file, CasADi model, Python model with the defaults) per model."""
    out = tmp_path_factory.mktemp("casadi")
    found = []
    for file, name in MODELS:
        sx, py = _load("casadi", file, out), _load("python", file, out)
        name = name or py.__all__[0]
        model = getattr(py, name)
        params = [model.PARAM_DEFAULTS.get(p, 0.4) for p in model.PARAMS]
        found.append((file, getattr(sx, name)(), model(parameters=params), params))
    return found


def _points(model, count: int = 3):
    rng = np.random.default_rng(5)
    for _ in range(count):
        y = rng.uniform(-1.2, 1.2, len(model.CONFIGS))
        u = rng.uniform(-2.0, 2.0, len(model.ACTIONS))
        yield np.array(model.project(list(y))), u


def _dense(value) -> np.ndarray:
    return np.array(ca.DM(value).full())


def test_generation_does_not_import_casadi():
    probe = (
        "import sys, dcml\nfrom dcml import codegen\n"
        f"codegen.generate(dcml.load({str(EXAMPLES / 'bart.dcml')!r}), 'casadi')\n"
        "print('casadi' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"


def test_kernels_agree_with_the_python_target(pairs):
    for file, sx, py, p in pairs:
        for y, u in _points(py):
            py.set_action(list(u))
            expected = {
                "rhs": np.array(py.rhs(0.0, list(y))).reshape(-1, 1),
                "jac_x": np.array(py.jac(0.0, list(y))),
                "jac_u": np.array(py.jac_u(0.0, list(y))).reshape(len(y), len(u)),
                "project": np.array(py.project(list(y))).reshape(-1, 1),
                "jac_project": np.array(py.jac_project(list(y))),
            }
            for kernel, want in expected.items():
                got = _dense(getattr(sx, kernel)(y, u, p))
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-12, err_msg=f"{file} {kernel}")


@pytest.mark.parametrize("step", ["step_euler", "step_rk4"])
def test_steps_agree_with_the_python_target_and_with_casadi_ad(pairs, step):
    for file, sx, py, p in pairs:
        function = getattr(sx, step)
        h = ca.SX.sym("h")
        y_next = function(sx.y, sx.u, sx.p, h)[0]
        ad = ca.Function("ad", [sx.y, sx.u, sx.p, h], [ca.jacobian(y_next, sx.y), ca.jacobian(y_next, sx.u)])
        for y, u in _points(py):
            out, dy, du = getattr(py, step)(list(y), list(u), 0.05, sensitivities=True)
            got = [_dense(v) for v in function(y, u, p, 0.05)]
            for g, want, what in zip(got, (out, dy, du), ("y_next", "dy", "du"), strict=True):
                np.testing.assert_allclose(
                    g.reshape(np.shape(want)), want, rtol=0, atol=1e-12, err_msg=f"{file} {what}"
                )
            for g, want in zip((_dense(v) for v in ad(y, u, p, 0.05)), got[1:], strict=True):
                np.testing.assert_allclose(g, want, rtol=0, atol=1e-12, err_msg=f"{file} AD")


def test_names_defaults_and_bounds_are_the_models(pairs):
    _, sx, _, _ = next(x for x in pairs if x[0] == "differential-drive.dcml")
    step = sx.step_rk4
    assert [step.name_in(i) for i in range(step.n_in())] == ["y", "u", "p", "h"]
    assert [step.name_out(i) for i in range(step.n_out())] == ["y_next", "dy_next_dy", "dy_next_du"]
    assert sx.rhs.name() == "DifferentialDrive_rhs" and sx.rhs.name_out(0) == "dydt"
    assert str(sx.y) == "[x, y, theta]" and str(sx.u) == "[u_l, u_r]" and str(sx.p) == "[L, r]"
    assert sx.PARAM_DEFAULTS == {"L": 0.16, "r": 0.033} and sx.parameters() == [0.16, 0.033]
    assert sx.parameters(r=0.05) == [0.16, 0.05]
    assert sx.PARAM_BOUNDS == ((0.05, 1.0), (0.01, 0.3))
    assert sx.ACTION_BOUNDS == ((-6.7, 6.7), (-6.7, 6.7)) and sx.PERIODIC == (False, False, True)
    with pytest.raises(TypeError, match="no parameter 'R'"):
        sx.parameters(R=1.0)
    bart = next(x[1] for x in pairs if x[0] == "bart.dcml")
    assert bart.ALGEBRAIC == (0, 1, 2)
    # the Jacobians keep the structural zeros: what an NLP solver's sparsity sees
    assert sx.jac_x.sparsity_out(0).nnz() == 2


@pytest.mark.parametrize("step", ["step_euler", "step_rk4"])
def test_an_unwrapped_step_for_defect_constraints(pairs, step):
    """M(wrap=False): project and the steps leave the periodic configurations unwrapped (a defect
    constraint of a shooting method sees no jump by the period at ±π); everything else, the
    sensitivities included, is the wrapped step's, and M() is unchanged."""
    crossed = []
    for file, sx, py, p in pairs:
        plain = type(sx)(wrap=False)
        periodic = [i for i, flag in enumerate(sx.PERIODIC) if flag]
        for y, u in _points(py):
            y = y.copy()
            for i in periodic:
                y[i] = 3.132  # just below π: a step with a positive rate crosses it
            wrapped = [_dense(v) for v in getattr(sx, step)(list(y), list(u), p, 0.05)]
            unwrapped = [_dense(v) for v in getattr(plain, step)(list(y), list(u), p, 0.05)]
            for a, b in zip(wrapped[1:], unwrapped[1:], strict=True):
                assert np.allclose(a, b, rtol=0, atol=1e-12), file
            for i, (a, b) in enumerate(zip(wrapped[0].ravel(), unwrapped[0].ravel(), strict=True)):
                if i in periodic:
                    assert abs(math.remainder(b - a, 2 * math.pi)) < 1e-12, file
                    assert -math.pi <= a < math.pi, file  # M() still wraps
                else:
                    assert abs(a - b) < 1e-12, file
        if periodic:  # turning left across π (wheel speeds -5, 5, …): wrapped it jumps, unwrapped it does not
            y = [0.0] * len(sx.CONFIGS)
            i = periodic[-1]
            y[i] = 3.132
            u = [5.0 * (-1) ** (j + 1) for j in range(len(sx.ACTIONS))]
            moved = [_dense(getattr(m, step)(y, u, p, 0.05)[0]).ravel()[i] for m in (sx, plain)]
            if moved[1] > math.pi:
                crossed.append(file)
                assert moved[0] < 0 and moved[1] - moved[0] == pytest.approx(2 * math.pi), file
    assert "differential-drive.dcml" in crossed and "bart.dcml" in crossed, crossed
