"""Java on Apache Commons Math 3, in the shape of the paper's Listing 3.

Per package: `IFirstOrderModel.java`, extending `FirstOrderDifferentialEquations` (and Commons
Math's `MainStateJacobianProvider`, so `JacobianMatrices` can use the generated Jacobian). Per
model: `<Model>.java` with a public no-argument constructor (which sets the parameters' defaults),
`setAction`/`setParameters` with Listing 3's length checks, `getDimension`, `computeDerivatives`,
`computeMainStateJacobian` (dFdY[i][j] = ∂f_i/∂y_j), `computeActionJacobian` (dFdU[i][k] =
∂f_i/∂u_k), `project`, which recomputes the algebraic configurations of y in place and wraps the
periodic ones into their ranges, and `computeProjectionJacobian` (its derivative). Discrete-time
steps `stepEuler`/`stepRk4(y, u, h, yNext, dYdY, dYdU)` set the action to u, write y⁺ into yNext
(which may be y) and, where not null, ∂y⁺/∂y and ∂y⁺/∂u, exact through the stages.
Values, limits and angles: `getParameterDefaults()` (NaN where a parameter has none),
`getActionBounds()` and `getConfigurationBounds()` ({lo, hi} rows, infinite where unbounded),
`isPeriodic(i)`; all return copies. A model with parameters without a default
keeps a flag, `parametersSet`, which `setParameters` sets: until then every method that reads one
of them throws IllegalStateException naming them. Everything is ASCII.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

from ..language.diagnostics import Diagnostic
from ..language.model import Model
from .backend import Backend
from .doc_text import java_block, java_line
from .emitter import DEFAULT_PACKAGE, Generation, Unit, indent, into, statements
from .kernels import KERNELS, STEPS, KernelSpec, Layout
from .naming import JAVA_KEYWORDS, Namer, package_diagnostics
from .step_print import Loops
from .steps import NEXT, NEXT_DU, NEXT_DY, Shape, rows_cols

if TYPE_CHECKING:
    from ..symbolic import Code

NAME = "java"
INTERFACE = "IFirstOrderModel"
#: Names the generated code refers to: a field or class with one of these names would hide it.
_USED = frozenset(
    [
        "y",
        "t",
        "yDot",
        "dFdY",
        "dFdU",
        "dPdY",
        "actions",
        "parameters",
        "java",
        "org",
        "Math",
        "String",
        "Object",
        "Override",
        "System",
        "IllegalArgumentException",
        "IllegalStateException",
        "Double",
        "FirstOrderDifferentialEquations",
        "MainStateJacobianProvider",
        # the fields behind the values, limits and angles, and the flag of unset parameters
        "PARAMETER_DEFAULTS",
        "ACTION_BOUNDS",
        "CONFIGURATION_BOUNDS",
        "PERIODIC",
        "parametersSet",
    ]
) | {INTERFACE}
MODEL_RESERVED = JAVA_KEYWORDS | _USED
_COMMONS = "org.apache.commons.math3.ode"


@dataclass(frozen=True)
class _Method:
    """A kernel as a method: its signature, and the array its outputs go to; `declared`, the
    Javadoc of its declaration in the interface (None: Commons Math's interfaces declare it)."""

    signature: str
    array: str
    declared: str | None = None


def _package_problems(segments: list[str]) -> list[tuple[str, str]]:
    found = [(s, f"`{s}` is a Java keyword; rename that segment") for s in segments if s in JAVA_KEYWORDS]
    if segments[0] == "java":
        found.append(("java", "packages under `java` are reserved for the JDK"))
    return found


def _document_diagnostics(models: list[Model]) -> list[Diagnostic]:
    """Two classes whose file names differ only in case collide on case-insensitive file systems."""
    idents = Namer(MODEL_RESERVED).names(m.name for m in models)  # as build_units names them
    seen: dict[tuple[str, str], str] = {}
    found = []
    for model in models:
        package = model.package or DEFAULT_PACKAGE
        for cls in (INTERFACE, idents[model.name]):
            first = seen.setdefault((package, cls.lower()), cls)
            if first != cls:
                found.append(
                    Diagnostic.make(
                        "DCML601",
                        f"model `{model.name}` would be written as {cls}.java next to {first}.java in package "
                        f"`{package}`; the names differ only in case, which breaks on case-insensitive file "
                        "systems: rename the model",
                        model.absolute(model.syntax.name_span),
                        target=NAME,
                    )
                )
    return found


class JavaBackend(Backend[_Method]):
    name = NAME
    dialect = "java"
    model_reserved = MODEL_RESERVED
    kernels: ClassVar[dict[str, _Method]] = {
        "rhs": _Method("public void computeDerivatives(double t, double[] y, double[] yDot)", "yDot"),
        "jac_x": _Method(
            "public void computeMainStateJacobian(double t, double[] y, double[] yDot, double[][] dFdY)", "dFdY"
        ),
        "jac_u": _Method(
            "public void computeActionJacobian(double t, double[] y, double[][] dFdU)",
            "dFdU",
            "dFdU[i][k] = df_i/du_k at state y, for the current actions and parameters.",
        ),
        "project": _Method(
            "public void project(double[] y)",
            "y",
            "Recomputes the algebraic configurations of y, in place, from the differential ones.",
        ),
        "jac_project": _Method(
            "public void computeProjectionJacobian(double[] y, double[][] dPdY)",
            "dPdY",
            "dPdY[i][j] = d project(y)_i / dy_j (identity rows where project leaves y alone; a wrap counts 1).",
        ),
    }
    steps: ClassVar[dict[str, str]] = {spec.name: spec.meaning for spec in STEPS}

    def diagnostics(self, model: Model) -> list[Diagnostic]:
        return package_diagnostics(model, NAME, "be used in Java", _package_problems)

    def document_diagnostics(self, models: list[Model]) -> list[Diagnostic]:
        return _document_diagnostics(models)

    def emit(self, units: list[Unit], ctx: Generation) -> dict[str, str]:
        files: dict[str, str] = {}
        for unit in units:
            folder = unit.package.replace(".", "/")
            files[f"{folder}/{INTERFACE}.java"] = _interface(unit.package, ctx, self._declarations())
            files[f"{folder}/{unit.ident}.java"] = self._model(unit, ctx)
        return files

    def _declarations(self) -> list[str]:
        """The interface's declarations of the kernels Commons Math does not declare."""
        out: list[str] = []
        for spec in KERNELS:
            method = self.kernels[spec.name]
            if method.declared is not None:
                out += ["", f"/** {method.declared} */", f"{method.signature.removeprefix('public ')};"]
        for spec in STEPS:
            out += [
                "",
                f"/** Sets the action to u and writes {spec.meaning} of length h from y into yNext (which may be y);",
                "    where not null, dYdY = dyNext/dy and dYdU = dyNext/du, exact through the stages. */",
                f"{_step_signature(spec.name).removeprefix('public ')};",
            ]
        return out

    def _model(self, unit: Unit, ctx: Generation) -> str:
        access = unit.access({c: f"y[{i}]" for i, c in enumerate(unit.system.configs)})
        methods: list[str] = []
        for spec, method, code in self.printed(unit, access):
            body = _guard(unit, code) + statements(code, _TEMPORARY, _assign(method.array, spec, code))
            methods += _method(method.signature, body)
        for spec, _, program in self.stepped(unit):
            methods += _method(_step_signature(spec.name), _step(unit, program))
        return _model(unit, ctx, methods)


def _step_signature(name: str) -> str:
    method = "".join(w if i == 0 else w.capitalize() for i, w in enumerate(name.split("_")))
    return f"public void {method}(double[] y, double[] u, double h, double[] yNext, double[][] dYdY, double[][] dYdU)"


#: The step's results in Java: yNext is the caller's array; the sensitivities are copied out when asked for.
_RESULTS = {NEXT: "yNext", NEXT_DY: "sDy", NEXT_DU: "sDu"}
_CALLS = {
    "rhs": "computeDerivatives(0.0, {at}, {out});",
    "jac_x": "computeMainStateJacobian(0.0, {at}, null, {out});",
    "jac_u": "computeActionJacobian(0.0, {at}, {out});",
    "jac_project": "computeProjectionJacobian({at}, {out});",
}


def _step(unit: Unit, program) -> list[str]:
    """A step's body: the program of its stages (`dcml.codegen.steps`) over local arrays."""
    n, m = unit.n, unit.m

    def element(v: str, shape: Shape, i: str, j: str | None) -> str:
        return f"{v}[{i}]" if j is None else f"{v}[{i}][{j}]"

    loops = Loops(n, m, element, _CALLS, "project({var});", _RESULTS)
    body = ["setAction(u);", "final boolean sensitivities = dYdY != null || dYdU != null;"]
    for v, shape in program.variables:
        if v != NEXT:
            rows, cols = rows_cols(shape, n, m)
            name = loops.name(v)
            body.append(
                f"double[] {name} = new double[{rows}];"
                if shape is Shape.VECTOR
                else f"double[][] {name} = new double[{rows}][{cols}];"
            )
    body += loops.body(program)
    for out, local in (("dYdY", "sDy"), ("dYdU", "sDu")):
        body += [
            f"if ({out} != null)",
            f"    for (int i = 0; i < {n}; i++)",
            f"        System.arraycopy({local}[i], 0, {out}[i], 0, {local}[i].length);",
        ]
    return body


def _guard(unit: Unit, code: Code) -> list[str]:
    """A method that reads a parameter without a default starts by refusing to run before
    setParameters (no silent zero)."""
    if not code.uses.intersection(unit.unset):
        return []
    return ["if (!parametersSet)", f'    throw new IllegalStateException("{unit.unset_message()}");']


_TEMPORARY = "final double {name} = {expr};"


def _assign(array: str, spec: KernelSpec, code: Code):
    """Output k into its place: a[i][j] for a matrix, a[i] otherwise (see `kernels.Layout`)."""
    if spec.layout is Layout.MATRIX:
        return lambda k, e: f"{array}[{code.indices[k] // code.cols}][{code.indices[k] % code.cols}] = {e};"
    return into(array, code)


def _interface(package: str, ctx: Generation, declarations: list[str]) -> str:
    out = [
        java_line(ctx.shared_header),
        f"package {package};",
        "",
        "/**",
        " * A first-order motion model x' = f(x, u; p) generated by DCML, for Apache Commons Math 3 solvers.",
        " * The state vector y is the model's CONFIG list in declaration order; algebraic configurations",
        " * evolve by the chain rule and {@link #project} recomputes them from the differential ones.",
        " */",
        f"public interface {INTERFACE} extends {_COMMONS}.FirstOrderDifferentialEquations,",
        f"        {_COMMONS}.MainStateJacobianProvider {{",
        "    /** Sets the actions u, in ACTION order; throws IllegalArgumentException on a wrong length. */",
        "    void setAction(double[] actions);",
        "",
        "    /** Sets the parameters p, in PARAM order; throws IllegalArgumentException on a wrong length. */",
        "    void setParameters(double[] parameters);",
        "",
        "    /** The number of actions. */",
        "    int getActionDimension();",
        "",
        "    /** The number of parameters. */",
        "    int getParameterDimension();",
        "",
        "    /** The parameters' defaults in PARAM order, NaN where a parameter has none (a copy). */",
        "    double[] getParameterDefaults();",
        "",
        "    /** {lo, hi} per action in ACTION order, infinite where unbounded (a copy). */",
        "    double[][] getActionBounds();",
        "",
        "    /** {lo, hi} per configuration (a periodic one's range, which project wraps into: [lo, hi)). */",
        "    double[][] getConfigurationBounds();",
        "",
        "    /** Whether configuration i is periodic (an angle that project wraps). */",
        "    boolean isPeriodic(int i);",
        *indent(declarations),
        "}",
        "",
    ]
    return "\n".join(out)


def _model(unit: Unit, ctx: Generation, methods: list[str]) -> str:
    s = unit.system
    names = unit.names
    fields = [names[p] for p in s.params] + [names[a] for a in s.actions]

    body: list[str] = []
    if fields:
        body.append(f"private double {', '.join(fields)};")
    if unit.unset:
        body.append("private boolean parametersSet;")
    body += [f"private static final double {name} = {value};" for name, value in unit.constants]
    body += _value_fields(unit)
    defaults = [f"{names[p]} = {_double(v)};" for p, v in zip(s.params, unit.defaults, strict=True) if v is not None]
    body += ["", f"public {unit.ident}() {{", *indent(defaults), "}", ""]
    body += _setter("setAction", "actions", "Actions", [names[a] for a in s.actions])
    body += _setter(
        "setParameters",
        "parameters",
        "Parameters",
        [names[p] for p in s.params],
        ["parametersSet = true;"] * bool(unit.unset),
    )
    body += [
        "public int getDimension() {",
        f"    return {unit.n};",
        "}",
        "",
        "public int getActionDimension() {",
        f"    return {unit.m};",
        "}",
        "",
        "public int getParameterDimension() {",
        f"    return {len(s.params)};",
        "}",
        "",
        "public double[] getParameterDefaults() {",
        "    return PARAMETER_DEFAULTS.clone();",
        "}",
        "",
        "public double[][] getActionBounds() {",
        "    return copyOf(ACTION_BOUNDS);",
        "}",
        "",
        "public double[][] getConfigurationBounds() {",
        "    return copyOf(CONFIGURATION_BOUNDS);",
        "}",
        "",
        "public boolean isPeriodic(int i) {",
        "    return PERIODIC[i];",
        "}",
        "",
        "private static double[][] copyOf(double[][] rows) {",
        "    double[][] copy = new double[rows.length][];",
        "    for (int i = 0; i < rows.length; i++)",
        "        copy[i] = rows[i].clone();",
        "    return copy;",
        "}",
        "",
    ]
    body += methods
    while body and not body[-1]:
        body.pop()
    out = [
        java_line(ctx.header),
        f"package {unit.package};",
        "",
        *java_block(unit.describe()),
        f"public class {unit.ident} implements {INTERFACE} {{",
        *indent(body),
        "}",
        "",
    ]
    return "\n".join(out)


def _setter(method: str, argument: str, noun: str, targets: list[str], after: list[str] | None = None) -> list[str]:
    out = [
        f"public void {method}(double[] {argument}) {{",
        f"    if ({argument}.length != {len(targets)})",
        f'        throw new IllegalArgumentException("{noun} must have size {len(targets)}.");',
    ]
    out += [f"    {name} = {argument}[{i}];" for i, name in enumerate(targets)]
    out += [f"    {line}" for line in after or []]
    return [*out, "}", ""]


def _value_fields(unit: Unit) -> list[str]:
    """The static arrays behind getParameterDefaults, getActionBounds, getConfigurationBounds and
    isPeriodic."""
    defaults, actions, configs = (
        ", ".join(map(_double, unit.defaults)),
        ", ".join(f"{{{_double(lo)}, {_double(hi)}}}" for lo, hi in unit.action_bounds),
        ", ".join(f"{{{_double(lo)}, {_double(hi)}}}" for lo, hi in unit.config_bounds),
    )
    periodic = ", ".join("true" if v else "false" for v in unit.periodic)
    return [
        f"private static final double[] PARAMETER_DEFAULTS = {{{defaults}}};",
        f"private static final double[][] ACTION_BOUNDS = {{{actions}}};",
        f"private static final double[][] CONFIGURATION_BOUNDS = {{{configs}}};",
        f"private static final boolean[] PERIODIC = {{{periodic}}};",
    ]


def _double(value: float | None) -> str:
    """A Java double: NaN for none, the infinities of java.lang.Double."""
    from ..symbolic.printing import double

    if value is None or value != value:
        return "Double.NaN"
    if value in (math.inf, -math.inf):
        return "Double.POSITIVE_INFINITY" if value > 0 else "Double.NEGATIVE_INFINITY"
    return double(value)


def _method(signature: str, body: list[str]) -> list[str]:
    return [f"{signature} {{", *indent(body), "}", ""]


BACKEND = JavaBackend()

__all__ = ["BACKEND", "DEFAULT_PACKAGE", "NAME"]
