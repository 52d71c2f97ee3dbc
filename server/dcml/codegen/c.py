"""C99: one header and one source per document, plain functions over `const double *` arrays.

For each model M (identifier from its name):

    enum { M_NX = n, M_NU = m, M_NP = np, M_JAC_X_NNZ = …, M_JAC_U_NNZ = … };
    void M_rhs(const double *y, const double *u, const double *p, double *dydt);
    void M_jac_x(const double *y, const double *u, const double *p, double *dfdy);  // n×n, row-major
    void M_jac_u(const double *y, const double *u, const double *p, double *dfdu);  // n×m, row-major
    void M_project(double *y, const double *u, const double *p);                    // algebraic y[i] in place
    void M_jac_project(const double *y, const double *u, const double *p, double *dpdy);  // ∂project/∂y, n×n
    // Discrete-time steps (u held over the step): y_next, and when not NULL ∂y_next/∂y (n×n) and
    // ∂y_next/∂u (n×m), row-major, exact through the stages; y_next may be y.
    void M_step_euler(const double *y, const double *u, const double *p, double h,
                      double *y_next, double *dy_dy, double *dy_du);
    void M_step_rk4(…the same…);
    // The same Jacobians as their structural nonzeros only (compressed sparse rows):
    extern const int M_jac_x_row[M_NX + 1], M_jac_x_col[];
    void M_jac_x_nz(const double *y, const double *u, const double *p, double *nz);  // M_JAC_X_NNZ
    extern const int M_jac_u_row[M_NX + 1], M_jac_u_col[];
    void M_jac_u_nz(const double *y, const double *u, const double *p, double *nz);  // M_JAC_U_NNZ

    // Values, limits and angles, in declaration order (every model has them):
    extern const double M_P_DEFAULT[];             // parameter defaults, NAN where none
    extern const double M_U_LO[], M_U_HI[];        // action limits, -HUGE_VAL/HUGE_VAL where none
    extern const double M_Y_LO[], M_Y_HI[];        // configuration limits; a periodic one's range
    extern const int M_Y_PERIODIC[];               // 1 where M_project wraps y[i] into [lo, hi)

C has no exceptions, so nothing refuses a parameter that has no default: callers read
M_P_DEFAULT (isnan marks the ones without) and must pass every value in p. C has no empty array
either: an array of a model without parameters (or actions) has one unused element.

Row-major: dfdy[i*M_NX + j] = ∂f_i/∂y_j, dfdu[i*M_NU + k] = ∂f_i/∂u_k. Every entry is written
(structural zeros first, then the rest). Sparse: row i of ∂f/∂y is nz[k] for M_jac_x_row[i] <= k <
M_jac_x_row[i + 1], in column M_jac_x_col[k] (CasADi's layout of the transpose). Inputs are read
before anything is written. Clean under -std=c99 -Wall -Wextra -Werror -pedantic; links with -lm only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from ..language.diagnostics import Diagnostic
from ..language.model import Model
from .backend import Backend
from .doc_text import c_block, c_line
from .emitter import Generation, Unit, indent, into, statements
from .kernels import KERNELS, STEPS, Layout
from .macros_table import C_MACROS
from .naming import C_KEYWORDS, C_MATH_NAMES, CPP_KEYWORDS, c_family_diagnostics, identifier
from .step_print import Loops
from .steps import NEXT, NEXT_DU, NEXT_DY, STATE_IN, Shape, rows_cols

NAME = "c"
_HELPERS = {
    "dcml_sign": "static double dcml_sign(double x) { return (double)((x > 0.0) - (x < 0.0)); }",
    "dcml_step": "static double dcml_step(double x) { return 0.5 * (double)((x > 0.0) + (x >= 0.0)); }",
}
_USED = frozenset(["y", "u", "p", "dydt", "dfdy", "dfdu", "dpdy", "nz"]) | frozenset(_HELPERS)
# Model identifiers prefix function names; keywords of C++ too, since the header may be included there.
MODEL_RESERVED = C_KEYWORDS | CPP_KEYWORDS
# Locals: also every macro of <math.h> (`linux` and `unix` in GNU mode) and GNU C's `asm`.
_SCOPE = C_KEYWORDS | C_MATH_NAMES | _USED | C_MACROS | {"asm"}


@dataclass(frozen=True)
class _Function:
    """A kernel as a function `M_<kernel>(state, u, p[, result])`; `doc` is the header's comment
    (`{m}` is the model's identifier), `math` the name of a matrix in the sparse variant's."""

    state: str
    result: str | None
    doc: str
    math: str = ""

    def params(self, result: str | None) -> str:
        return ", ".join([self.state, "const double *u", "const double *p"] + ([f"double *{result}"] if result else []))


class CBackend(Backend[_Function]):
    name = NAME
    dialect = "c"
    model_reserved = MODEL_RESERVED
    kernels: ClassVar[dict[str, _Function]] = {
        "rhs": _Function("const double *y", "dydt", "dydt = f(y, u; p), all {m}_NX entries."),
        "jac_x": _Function("const double *y", "dfdy", "df/dy, {m}_NX x {m}_NX, row-major.", "df/dy"),
        "jac_u": _Function("const double *y", "dfdu", "df/du, {m}_NX x {m}_NU, row-major.", "df/du"),
        "project": _Function(
            "double *y", None, "Recomputes the algebraic configurations of y from the differential ones, in place."
        ),
        "jac_project": _Function(
            "const double *y", "dpdy", "d project(y)/dy, {m}_NX x {m}_NX, row-major (a wrap counts 1).", "dP/dy"
        ),
    }
    steps: ClassVar[dict[str, str]] = {spec.name: spec.meaning for spec in STEPS}

    def scope_reserved(self, ident: str) -> frozenset[str]:
        return _SCOPE

    def diagnostics(self, model: Model) -> list[Diagnostic]:
        return c_family_diagnostics(model, NAME, "C", file_scope_prefix=True)

    def emit(self, units: list[Unit], ctx: Generation) -> dict[str, str]:
        name = identifier(ctx.stem(units), C_KEYWORDS)
        guard = f"DCML_{name.upper()}_H"
        header = [
            c_line(ctx.header),
            f"#ifndef {guard}",
            f"#define {guard}",
            "",
            "#ifdef __cplusplus",
            'extern "C" {',
            "#endif",
        ]
        source = [c_line(ctx.header), f'#include "{name}.h"', "", "#include <math.h>", "#include <stddef.h>", ""]
        helpers: set[str] = set()
        functions: list[str] = []
        for unit in units:
            header += ["", *self._declarations(unit)]
            text, used = self._definitions(unit)
            functions += text
            helpers |= used
        header += ["", "#ifdef __cplusplus", "}", "#endif", "", f"#endif /* {guard} */", ""]
        source += [_HELPERS[h] for h in sorted(helpers)]
        if helpers:
            source.append("")
        source += functions
        return {f"{name}.h": "\n".join(header), f"{name}.c": "\n".join(source).rstrip("\n") + "\n"}

    def _sparse(self) -> list[tuple[str, _Function]]:
        """The matrix kernels, which also have a variant that writes the structural nonzeros only."""
        return [(spec.name, self.kernels[spec.name]) for spec in KERNELS if spec.layout is Layout.MATRIX]

    def _declarations(self, unit: Unit) -> list[str]:
        m = unit.ident
        s = unit.system
        doc = [
            *unit.describe(),
            "",
            f"Jacobians are row-major: dfdy[i*{m}_NX + j] = df_i/dy_j, dfdu[i*{m}_NU + k] = df_i/du_k.",
            "The _nz variants write the structural nonzeros only, row by row: row i of df/dy is nz[k] for",
            f"{m}_jac_x_row[i] <= k < {m}_jac_x_row[i + 1], in column {m}_jac_x_col[k] (likewise for df/du).",
            f"{m}_project recomputes the algebraic configurations of y in place.",
        ]
        counts = [f"{m}_{name.upper()}_NNZ = {sum(s.kernel(name).nonzero)}" for name, _ in self._sparse()]
        out = [
            *c_block(doc),
            f"enum {{ {m}_NX = {unit.n}, {m}_NU = {unit.m}, {m}_NP = {len(s.params)}, {', '.join(counts)} }};",
            "",
        ]
        out += [
            "/* Defaults (NAN: none; C cannot refuse an unset parameter, so pass every value in p), limits",
            f"   (+-HUGE_VAL: none; a periodic configuration's is its range), and 1 where {m}_project wraps y[i]. */",
            f"extern const double {m}_P_DEFAULT[];",
            f"extern const double {m}_U_LO[], {m}_U_HI[];",
            f"extern const double {m}_Y_LO[], {m}_Y_HI[];",
            f"extern const int {m}_Y_PERIODIC[];",
            "",
        ]
        for spec in KERNELS:
            function = self.kernels[spec.name]
            doc = function.doc.format(m=m)
            if spec.name == "project" and any(unit.periodic):
                doc += f" Wraps each periodic y[i] into [{m}_Y_LO[i], {m}_Y_HI[i])."
            out += [f"/* {doc} */", f"void {m}_{spec.name}({function.params(function.result)});"]
        for spec, meaning, _ in self.stepped(unit):
            out += [
                f"/* y_next = {meaning} of length h from y, u held (y_next may be y); when not NULL,",
                f"   dy_dy = dy_next/dy ({m}_NX x {m}_NX) and dy_du = dy_next/du ({m}_NX x {m}_NU), row-major,",
                "   exact through the stages. */",
                f"void {m}_{spec.name}({_STEP_PARAMS});",
            ]
        for name, function in self._sparse():
            out += [
                f"/* {function.math} as its {m}_{name.upper()}_NNZ structural nonzeros, compressed sparse rows. */",
                f"extern const int {m}_{name}_row[{m}_NX + 1];",
                f"extern const int {m}_{name}_col[];",
                f"void {m}_{name}_nz({function.params('nz')});",
            ]
        return out

    def _definitions(self, unit: Unit) -> tuple[list[str], set[str]]:
        # Every input is read into a local first: the function then writes its result, structural
        # zeros first (they overlap with the arithmetic), and a result array that overlaps the state
        # cannot change what is read.
        out: list[str] = _values(unit)
        helpers: set[str] = set()
        codes = {}
        for spec, function, code in self.printed(unit, unit.access()):
            codes[spec.name] = code
            helpers |= code.helpers
            out += _function(unit, spec.name, code, function, function.result, into(function.result or "y", code))
        for name, function in self._sparse():
            code = codes[name]
            cols = code.cols
            entries = [k for k, nz in enumerate(code.nonzero) if nz]
            slot = {k: j for j, k in enumerate(entries)}
            rows = [sum(1 for k in entries if k < i * cols) for i in range(unit.n + 1)]
            columns = [k % cols for k in entries] or [0]  # C99 has no empty array
            m = unit.ident
            out += [
                f"const int {m}_{name}_row[{m}_NX + 1] = {{{', '.join(map(str, rows))}}};",
                f"const int {m}_{name}_col[{len(columns)}] = {{{', '.join(map(str, columns))}}};",
                "",
            ]
            out += _function(unit, f"{name}_nz", code, function, "nz", _slots(slot), zeros=False)
        for spec, _, program in self.stepped(unit):
            out += _step(unit, spec.name, program)
        return out, helpers


def _function(unit: Unit, name: str, code, function: _Function, result: str | None, assign, zeros: bool = True):
    """`M_<name>`; `zeros`: write the structural zeros (first); otherwise only the nonzeros exist."""
    s = unit.system
    uses_state = any(c in code.uses for c in s.configs)
    uses_u = any(a in code.uses for a in s.actions)
    uses_p = any(p in code.uses for p in s.params)
    unused = [v for v, used in (("y", uses_state), ("u", uses_u), ("p", uses_p)) if not used]
    if result and not (code.outputs if zeros else any(code.nonzero)):
        unused.append(result)
    body = [f"(void){v};" for v in unused] + _reads(unit, code.uses)
    if zeros:
        body += [assign(k, e) for k, (e, nz) in enumerate(zip(code.outputs, code.nonzero, strict=True)) if not nz]
    body += statements(code, "const double {name} = {expr};", assign, zeros=False)
    return [f"void {unit.ident}_{name}({function.params(result)})", "{", *indent(body), "}", ""]


_STEP_PARAMS = (
    "const double *y, const double *u, const double *p, double h, double *y_next, double *dy_dy, double *dy_du"
)
#: The step's results in C: y_next is the caller's array; the sensitivities are copied out when asked for.
_RESULTS = {STATE_IN: "y", NEXT: "y_next", NEXT_DY: "s_dy", NEXT_DU: "s_du"}


def _step(unit: Unit, name: str, program) -> list[str]:
    """`M_<step>`: the program of the step's stages over local arrays (`dcml.codegen.steps`)."""
    m, n, nu = unit.ident, unit.n, unit.m

    def element(v: str, shape: Shape, i: str, j: str | None) -> str:
        # row strides by name: no integer literal in arithmetic
        cols = f"{m}_NX" if shape is Shape.STATE else f"{m}_NU"
        return f"{v}[{i}]" if j is None else f"{v}[{i} * {cols} + {j}]"

    calls = {k: f"{m}_{k}({{at}}, u, p, {{out}});" for k in ("rhs", "jac_x", "jac_u", "jac_project")}
    loops = Loops(n, nu, element, calls, f"{m}_project({{var}}, u, p);", _RESULTS)
    size = {shape: max(1, r * c) for shape in Shape for r, c in [rows_cols(shape, n, nu)]}
    body = ["const int sensitivities = dy_dy != NULL || dy_du != NULL;"]
    body += [f"double {loops.name(v)}[{size[shape]}];" for v, shape in program.variables if v != NEXT]
    body += loops.body(program)
    for out, local, count in (("dy_dy", "s_dy", n * n), ("dy_du", "s_du", n * nu)):
        body += [f"if ({out} != NULL)", f"    for (int i = 0; i < {count}; i++)", f"        {out}[i] = {local}[i];"]
    return [f"void {m}_{name}({_STEP_PARAMS})", "{", *indent(body), "}", ""]


def _values(unit: Unit) -> list[str]:
    """The arrays of defaults, limits and periodic flags (one unused element where a model has
    none: C99 has no empty array)."""
    m = unit.ident
    lows, highs = (tuple(b[i] for b in unit.action_bounds) for i in (0, 1))
    y_lows, y_highs = (tuple(b[i] for b in unit.config_bounds) for i in (0, 1))

    def array(kind: str, name: str, values: tuple, literal=_double) -> str:
        items = [literal(v) for v in values] or [literal(None)]
        return f"const {kind} {m}_{name}[{len(items)}] = {{{', '.join(items)}}};"

    return [
        array("double", "P_DEFAULT", unit.defaults),
        array("double", "U_LO", lows),
        array("double", "U_HI", highs),
        array("double", "Y_LO", y_lows),
        array("double", "Y_HI", y_highs),
        array("int", "Y_PERIODIC", unit.periodic, lambda v: "1" if v else "0"),
        "",
    ]


def _double(value: float | None) -> str:
    """A value of the arrays: NAN for none, HUGE_VAL for infinity (both from <math.h>)."""
    from ..symbolic.printing import double

    if value is None or value != value:
        return "NAN"
    if value in (math.inf, -math.inf):
        return "HUGE_VAL" if value > 0 else "-HUGE_VAL"
    return double(value)


def _slots(slot: dict[int, int]):
    """Assignment of dense entry k to its place among the nonzeros."""
    return lambda k, e: f"nz[{slot[k]}] = {e};"


def _reads(unit: Unit, uses: frozenset[str]) -> list[str]:
    """Locals for the configurations, actions, parameters and constants a function reads (only
    those: unused locals are errors under -Werror)."""
    s = unit.system
    out = [f"const double {unit.names[c]} = y[{i}];" for i, c in enumerate(s.configs) if c in uses]
    out += [f"const double {unit.names[a]} = u[{i}];" for i, a in enumerate(s.actions) if a in uses]
    out += [f"const double {unit.names[p]} = p[{i}];" for i, p in enumerate(s.params) if p in uses]
    values = dict(unit.constants)
    out += [f"const double {unit.names[c]} = {values[unit.names[c]]};" for c, _ in s.constants if c in uses]
    return out


BACKEND = CBackend()


# -- the native runtime's view of a model's C ---------------------------------------------------------


@dataclass(frozen=True)
class CLibrary:
    """One model's generated C for a library built around it: the header and the source (file name,
    text), the model's prefix, and the C name of each function it defines, by kernel or step name
    (`rhs`, `project`, `step_rk4`, … as in `kernels.KERNELS` and `kernels.STEPS`, and `jac_x_nz`, …
    for the matrix kernels' structural nonzeros)."""

    header_name: str
    header: str
    source_name: str
    source: str
    prefix: str
    functions: dict[str, str]


def library(model: Model) -> CLibrary:
    """The C of `model` alone (its files named after it, no document digest in their marker), with
    the names of its functions; GenerationError when the model cannot be generated for C."""
    from . import GenerationError, stamp
    from .emitter import build_units

    backend = CBackend()
    problems = [*backend.diagnostics(model), *backend.document_diagnostics([model])]
    if model.has_errors or problems:
        raise GenerationError("the model cannot be generated for c", problems)
    units = build_units([model], backend)
    files = backend.emit(units, Generation("", None))
    (h_name, h_text), (c_name, c_text) = sorted(files.items(), key=lambda item: not item[0].endswith(".h"))
    prefix = units[0].ident
    names = [spec.name for spec in KERNELS] + [spec.name for spec in STEPS]
    names += [f"{name}_nz" for name, _ in backend._sparse()]
    return CLibrary(h_name, stamp(h_text), c_name, stamp(c_text), prefix, {k: f"{prefix}_{k}" for k in names})


def fixed_step(step: str, signature: str, size: int, rate: str, state: str = "z") -> str:
    """Registered step `step` (`kernels.STEPS`) as a C function `signature` that moves the `size`
    values of `state` in place by one step of `h` from time `t`, each stage's rate computed by the
    statement template `rate` ({t}: the stage's time, {at}: its values, {out}: the rate), which may
    return. For a caller whose rates vary along the step (actions of time and state, as the native
    `simulate`): the tableau's stages in the order every generated step has, without sensitivities or
    a projection."""
    from .step_print import stage_time
    from .steps import Call, Program, fixed

    spec = next(s for s in STEPS if s.name == step)
    operations, offsets = fixed(spec)
    loops = Loops(size, 0, lambda v, shape, i, j: f"{v}[{i}]", {}, "", {STATE_IN: state, NEXT: state})
    outs = {op.out for op in operations if not isinstance(op, Call)} - {NEXT}
    body = [f"double {v}[{max(1, size)}];" for v in [*offsets, *sorted(outs)]]
    for op in operations:
        if isinstance(op, Call):
            body.append(rate.format(t=stage_time(offsets[op.out]), at=loops.name(op.at), out=op.out))
        else:
            body += loops.body(Program(spec, (op,), ()))
    return "\n".join([signature, "{", *indent(body), "    return 0;", "}", ""])
