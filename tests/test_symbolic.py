"""The symbolic layer: chain rule, Jacobians, CSE, the builtin table and the printers' meaning."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import dcml
import pytest
import sympy
from dcml.language.builtins import FUNCTIONS
from dcml.symbolic import DIALECTS, SymbolicError, lower, render
from dcml.symbolic.functions import FUNCTIONS as SYMPY_FUNCTIONS

ROOT = Path(__file__).resolve().parents[1]


def _model(equations: str, configs: str = "x, y", actions: str = "u", extra: str = "") -> dcml.Model:
    return dcml.loads(f"BEGIN M\nACTION : {actions};\n{extra}CONFIG : {configs};\n{equations}\nEND;\n").model()


def test_every_builtin_has_a_sympy_meaning():
    assert set(SYMPY_FUNCTIONS) == set(FUNCTIONS)


def test_bart_chain_rule_matches_direct_differentiation():
    bart = dcml.load(ROOT / "examples" / "listing4-bart.dcml").model("Bart")
    system = lower(bart)
    assert system.algebraic == (0, 1, 2)
    s = {c: sympy.Symbol(c, real=True) for c in system.configs}
    f = dict(zip(system.configs, system.rhs.exprs, strict=True))
    assert sympy.simplify(f["x"] - (f["x_front"] + f["x_rear"]) / 2) == 0
    theta = sympy.atan2(s["y_front"] - s["y_rear"], s["x_front"] - s["x_rear"])
    direct = sum(theta.diff(s[c]) * f[c] for c in ("x_front", "y_front", "x_rear", "y_rear"))
    assert sympy.simplify(f["theta"] - direct) == 0
    # f reads the differential configurations only: algebraic columns of df/dx are zero
    n = len(system.configs)
    for i in range(n):
        for j in system.algebraic:
            assert system.jac_x.exprs[i * n + j] == 0


def test_derivative_of_an_algebraic_configuration_can_be_used():
    system = lower(_model("d(x) = u;\ny = x^2;\nd(z) = d(y);", configs="x, y, z"))
    x, u = sympy.symbols("x u", real=True)
    assert sympy.simplify(system.rhs.exprs[2] - 2 * x * u) == 0


def test_projection_recomputes_algebraic_configurations():
    system = lower(_model("d(x) = u;\ny = 2 * x + 1;"))
    (expr,) = system.project.exprs
    assert system.project.indices == (1,)
    assert expr == 2 * sympy.Symbol("x", real=True) + 1


def test_jacobians_and_cse():
    bart = dcml.load(ROOT / "examples" / "listing4-bart.dcml").model("Bart")
    system = lower(bart)
    assert (system.jac_x.rows, system.jac_x.cols) == (9, 9) and len(system.jac_x.exprs) == 81
    assert (system.jac_u.rows, system.jac_u.cols) == (9, 4)
    replacements, _ = system.rhs.cse()
    assert replacements  # shared subexpressions (cos(phi_front), k, …) computed once
    code = render(system.rhs, "c", {n: n for n in system.rhs.uses}, lambda i: f"t{i}")
    assert sum("cos(phi_front)" in e for _, e in code.temporaries) == 1
    assert not any("cos(phi_front)" in e for e in code.outputs)


def test_nonsmooth_derivatives_are_real():
    system = lower(_model("d(x) = abs(sqrt(x)) + max(x, u) + sign(x) * x;\nd(y) = hypot(x, y);"))
    for e in system.jac_x.exprs + system.jac_u.exprs:
        assert not e.has(sympy.re, sympy.im, sympy.DiracDelta, sympy.Derivative)


def test_refuses_values_no_target_can_compute():
    with pytest.raises(SymbolicError, match="division by zero"):
        lower(_model("d(x) = u / 0;\nd(y) = u;"))
    # The checker refuses constant parts with no finite value (DCML409); what only SymPy sees,
    # a value that cancels to one, the symbolic layer refuses itself.
    with pytest.raises(SymbolicError, match="complex, infinite"):
        lower(_model("d(x) = u + log(a - a);\nd(y) = u;", extra="PARAM : a;\n"))
    with pytest.raises(SymbolicError, match="complex, infinite"):
        lower(_model("d(x) = u + sqrt(a - a - 1);\nd(y) = u;", extra="PARAM : a;\n"))


def _print(expr: str, dialect: str) -> str:
    system = lower(_model(f"d(x) = {expr};\nd(y) = u;", extra="PARAM : a, b;\n"))
    code = render(system.rhs, dialect, {"x": "x", "y": "y", "u": "u", "a": "a", "b": "b"}, lambda i: f"t{i}")
    assert not code.temporaries
    return code.outputs[0]


@pytest.mark.parametrize("dialect", sorted(DIALECTS))
def test_printed_expressions_keep_their_meaning(dialect):
    # Evaluate the printed Python dialects directly; check the C-like ones' spelling.
    cases = {
        "1/2 * u": 0.5 * 0.3,
        "sign(a - a) + sign(u)": 1.0,
        "atan2(u, a)": math.atan2(0.3, 2.0),
        "pow(a, b) + a^2": 2.0**1.5 + 4.0,
        "hypot(a, u) + min(a, b) + max(a, b) + abs(u - a)": math.hypot(2.0, 0.3) + 1.5 + 2.0 + 1.7,
        "pi + e": math.pi + math.e,
        "-a^2": -4.0,
    }
    for expr, expected in cases.items():
        text = _print(expr, dialect)
        if dialect == "python":
            assert eval(text, {"math": math}, {"u": 0.3, "a": 2.0, "b": 1.5}) == pytest.approx(expected, rel=1e-15)
        elif dialect == "numpy":
            import numpy as np

            assert eval(text, {"np": np}, {"u": 0.3, "a": 2.0, "b": 1.5}) == pytest.approx(expected, rel=1e-15)
        else:
            assert "/2" not in text and "M_PI" not in text, text


def test_sign_of_zero_is_zero_in_c():
    text = _print("sign(u)", "c")
    assert text == "dcml_sign(u)"
    assert _print("sign(u)", "java") == "java.lang.Math.signum(u)"


def test_language_core_does_not_import_sympy():
    script = "import sys, dcml; dcml.load(sys.argv[1]); print('sympy' in sys.modules, 'numpy' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", script, str(ROOT / "examples" / "listing4-bart.dcml")],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.split() == ["False", "False"]


# -- the optimizer (dcml.symbolic.optimize) ---------------------------------------------------
def _c(kernel) -> object:
    return render(kernel, "c", {n: n for n in kernel.uses}, lambda i: f"t{i}")


def test_chain_rule_reads_the_rates_it_combines():
    system = lower(dcml.load(ROOT / "examples" / "listing4-bart.dcml").model("Bart"))
    code = _c(system.rhs)
    names = {name for name, _ in code.temporaries}
    # d(x_front), d(y_front), d(x_rear), d(y_rear) are computed once, as temporaries …
    assert all(code.outputs[i] in names for i in (3, 4, 6, 7))
    # … which x, y and theta combine, without evaluating sin or cos again
    import re

    o = code.outputs
    for i, rates in ((0, {o[3], o[6]}), (1, {o[4], o[7]}), (2, {o[3], o[4], o[6], o[7]})):
        assert "sin" not in o[i] and "cos" not in o[i]
        assert rates <= set(re.findall(r"\w+", o[i])), o[i]
    assert sum("sin(" in e or "cos(" in e for _, e in code.temporaries) == 4


def test_invariant_operands_come_before_the_calls():
    system = lower(dcml.load(ROOT / "examples" / "listing4-bart.dcml").model("Bart"))
    for kernel in (system.rhs, system.jac_x, system.jac_u):
        code = _c(kernel)
        state = {"x_front", "y_front", "phi_front", "x_rear", "y_rear", "phi_rear"}
        first_call = next(i for i, (_, e) in enumerate(code.temporaries) if "sin(" in e or "cos(" in e)
        invariant = [i for i, (_, e) in enumerate(code.temporaries) if not state & set(_words(e, code))]
        assert invariant and max(invariant) < first_call, kernel.name
        # k = offset / half_axis: one division by the parameter, whatever uses it
        assert sum(e.count("/tt_wheel_half_axis") for _, e in code.temporaries) == 1


def _words(expr: str, code) -> list[str]:
    """Identifiers in `expr`, temporaries expanded."""
    import re

    temps = dict(code.temporaries)
    out = []
    for w in re.findall(r"[A-Za-z_][A-Za-z0-9_]*", expr):
        out += _words(temps[w], code) if w in temps else [w]
    return out


def test_a_difference_and_its_negation_are_one_node():
    system = lower(_model("d(x) = a - b * x;\nd(y) = b * x - a;", extra="PARAM : a, b;\n"))
    code = _c(system.rhs)
    assert [e for _, e in code.temporaries] == ["a - b*x"]
    assert code.outputs == ("t0", "-t0")


def test_a_shared_denominator_is_one_reciprocal():
    system = lower(_model("d(x) = u / (x + y);\nd(y) = x / (x + y);"))
    code = _c(system.rhs)
    assert [e for _, e in code.temporaries] == ["1.0/(x + y)"]
    assert code.outputs == ("u*t0", "x*t0")
    # used once, a denominator is a division (unless known well before its numerator)
    single = _c(lower(_model("d(x) = u / (x + y);\nd(y) = u;")).rhs)
    assert single.outputs == ("u/(x + y)", "u")
