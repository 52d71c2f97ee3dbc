"""C++17: one header-only file per document, a class per model in the PACKAGE as namespace.

Each class is a Boost.Odeint system (`operator()(const State &y, Deriv &dydt, double t)`, any
container with `operator[]`), with `set_action`/`set_parameters` (any sized sequence or a braced
list; std::invalid_argument on a wrong length), `jacobian_x(y, J)` and `jacobian_u(y, J)` writing
J[i * dimension + j] (row-major, every entry), and `project(y)`, which recomputes the algebraic
configurations in place and wraps the periodic ones into their ranges (`jacobian_project(y, J)`:
its derivative). Discrete-time steps `step_euler`/`step_rk4(y, u, h, y_next, dy_dy, dy_du)` set
the action to u, write y⁺ into y_next (which may be y) and, where the pointers are not null,
∂y⁺/∂y and ∂y⁺/∂u row-major, exact through the stages. Values, limits and angles
are `static constexpr std::array`s, as C's: `P_DEFAULT` (NaN where a parameter has none), `U_LO`/
`U_HI`, `Y_LO`/`Y_HI` (±infinity where unbounded; a periodic configuration's range) and
`Y_PERIODIC` (bool). The default constructor sets the defaults; a model with parameters without
one keeps a flag, `parameters_set`, which `set_parameters` sets: until then a member function that
reads one of them throws std::logic_error naming them.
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
from .kernels import STEPS
from .macros_table import CPP_MACROS
from .naming import (
    C_MATH_NAMES,
    CPP_KEYWORDS,
    c_family_diagnostics,
    identifier,
    is_reserved_c,
    package_diagnostics,
)
from .step_print import Loops
from .steps import NEXT, NEXT_DU, NEXT_DY, Shape, rows_cols

NAME = "cpp"
_MEMBERS = frozenset(
    [
        "dimension",
        "action_dimension",
        "parameter_dimension",
        "state_type",
        "action_type",
        "parameter_type",
        "set_action",
        "set_parameters",
        "jacobian_x",
        "jacobian_u",
        "project",
        "jacobian_project",
        "step_euler",
        "step_rk4",
        "sign",
        "step",
        # values, limits and angles, and the flag of unset parameters
        "P_DEFAULT",
        "U_LO",
        "U_HI",
        "Y_LO",
        "Y_HI",
        "Y_PERIODIC",
        "parameters_set",
    ]
)
_USED = frozenset(
    ["std", "y", "u", "dydt", "J", "t", "actions", "parameters", "it", "State", "Deriv", "Matrix", "Sequence"]
) | {"Action", "Out"}  # the steps' template parameters
# A class may not have the name of one of its members, of a name its code uses, or of a macro.
MODEL_RESERVED = CPP_KEYWORDS | C_MATH_NAMES | CPP_MACROS | _MEMBERS | _USED
_SCOPE = CPP_KEYWORDS | C_MATH_NAMES | CPP_MACROS | _MEMBERS | _USED


@dataclass(frozen=True)
class _Member:
    """A kernel as a member function template; its outputs go to `array`."""

    comment: str
    template: str
    signature: str
    array: str
    #: Statements before the kernel's (marking parameters it does not read).
    prologue: tuple[str, ...] = ()


def _package_problems(segments: list[str]) -> list[tuple[str, str]]:
    found = []
    for i, segment in enumerate(segments):
        why = _namespace_problem(segment, first=i == 0)
        if why:
            found.append((segment, why))
    return found


def _namespace_problem(segment: str, first: bool) -> str | None:
    if segment in CPP_KEYWORDS:
        return f"`{segment}` is a C++ keyword; rename that segment"
    if segment == "std":
        if first:
            return "adding to namespace `std` is undefined behaviour"
        return "a namespace `std` inside it hides the standard library from the generated code; rename that segment"
    if is_reserved_c(segment) or (first and segment.startswith("_")):
        return f"`{segment}` is a name reserved for the compiler; rename that segment"
    if segment in CPP_MACROS or segment in C_MATH_NAMES:
        return f"`{segment}` is a macro or function of the C++ headers; rename that segment"
    return None


class CppBackend(Backend[_Member]):
    name = NAME
    dialect = "cpp"
    model_reserved = MODEL_RESERVED
    kernels: ClassVar[dict[str, _Member]] = {
        "rhs": _Member(
            "dydt = f(y, u; p): the Boost.Odeint system function (t is unused: the model is time-invariant).",
            "template <class State, class Deriv>",
            "void operator()(const State &y, Deriv &dydt, double t) const",
            "dydt",
            ("(void)t;",),
        ),
        "jac_x": _Member(
            "J[i * dimension + j] = df_i/dy_j (row-major, dimension x dimension).",
            "template <class State, class Matrix>",
            "void jacobian_x(const State &y, Matrix &J) const",
            "J",
        ),
        "jac_u": _Member(
            "J[i * action_dimension + k] = df_i/du_k (row-major, dimension x action_dimension).",
            "template <class State, class Matrix>",
            "void jacobian_u(const State &y, Matrix &J) const",
            "J",
        ),
        "project": _Member(
            "Recomputes the algebraic configurations of y from the differential ones, in place.",
            "template <class State>",
            "void project(State &y) const",
            "y",
        ),
        "jac_project": _Member(
            "J[i * dimension + j] = d project(y)_i/dy_j (row-major; identity rows where project leaves y alone).",
            "template <class State, class Matrix>",
            "void jacobian_project(const State &y, Matrix &J) const",
            "J",
        ),
    }
    steps: ClassVar[dict[str, str]] = {spec.name: spec.meaning for spec in STEPS}

    def scope_reserved(self, ident: str) -> frozenset[str]:
        # A member may not have the name of its class.
        return _SCOPE | {ident}

    def diagnostics(self, model: Model) -> list[Diagnostic]:
        found = c_family_diagnostics(model, NAME, "C++", file_scope_prefix=False)
        return found + package_diagnostics(model, NAME, "be a C++ namespace", _package_problems)

    def emit(self, units: list[Unit], ctx: Generation) -> dict[str, str]:
        name = header_stem(units, ctx)
        guard = f"DCML_{name.upper()}_HPP"
        out = opening(
            ctx,
            guard,
            "#include <array>",
            "#include <cmath>",
            "#include <cstddef>",
            "#include <initializer_list>",
            "#include <iterator>",
            "#include <limits>",
            "#include <stdexcept>",
        )
        for unit in units:
            namespace = unit.package.replace(".", "::")
            out += ["", f"namespace {namespace} {{", "", *self._class(unit), "", f"}}  // namespace {namespace}"]
        out += ["", f"#endif  // {guard}", ""]
        return {f"{name}.hpp": "\n".join(out)}

    def _class(self, unit: Unit) -> list[str]:
        return _class(unit, self._members(unit))

    def _members(self, unit: Unit) -> tuple[list[str], set[str]]:
        """The kernels as member functions, and the helpers their code calls."""
        out: list[str] = []
        helpers: set[str] = set()
        access = unit.access({c: f"y[{i}]" for i, c in enumerate(unit.system.configs)})
        for spec, member, code in self.printed(unit, access):
            helpers.update(code.helpers)
            body = [*_unused(code, unit.system.configs, "y"), *member.prologue]
            if code.uses.intersection(unit.unset):  # no silent zero for a parameter never set
                body += ["if (!parameters_set)", f'    throw std::logic_error("{unit.unset_message()}");']
            body += statements(code, "const double {name} = {expr};", into(member.array, code))
            comment = member.comment
            if spec.name == "project" and any(unit.periodic):
                comment += " Wraps each periodic y[i] into [Y_LO[i], Y_HI[i])."
            out += [f"// {comment}", member.template, f"{member.signature} {{", *indent(body), "}", ""]
        for spec, meaning, program in self.stepped(unit):
            out += _step(unit, spec.name, meaning, program)
        return out[:-1], helpers


def opening(ctx: Generation, guard: str, *lines: str) -> list[str]:
    """A generated header's first lines: the marker, the include guard (closed by the caller), then `lines`."""
    return [c_line(ctx.header), f"#ifndef {guard}", f"#define {guard}", "", *lines]


def header_stem(units: list[Unit], ctx: Generation) -> str:
    """The document's header is `<stem>.hpp`; adapters (`dcml.codegen.cpp_ompl`) name theirs after it."""
    return identifier(ctx.stem(units), CPP_KEYWORDS)


#: The step's results in C++: y_next is the caller's; the sensitivities are copied out when asked for.
_RESULTS = {NEXT: "y_next", NEXT_DY: "s_dy", NEXT_DU: "s_du"}
_CALLS = {
    "rhs": "(*this)({at}, {out}, 0.0);",
    "jac_x": "jacobian_x({at}, {out});",
    "jac_u": "jacobian_u({at}, {out});",
    "jac_project": "jacobian_project({at}, {out});",
}


def _step(unit: Unit, name: str, meaning: str, program) -> list[str]:
    """A step as a member function template: the program of its stages (`dcml.codegen.steps`)."""
    n, m = unit.n, unit.m

    def element(v: str, shape: Shape, i: str, j: str | None) -> str:
        cols = "dimension" if shape is Shape.STATE else "action_dimension"  # no integer literal in arithmetic
        return f"{v}[{i}]" if j is None else f"{v}[{i} * {cols} + {j}]"

    loops = Loops(n, m, element, _CALLS, "project({var});", _RESULTS)
    body = ["set_action(u);", "const bool sensitivities = dy_dy != nullptr || dy_du != nullptr;"]
    for v, shape in program.variables:
        if v != NEXT:
            rows, cols = rows_cols(shape, n, m)
            body.append(f"std::array<double, {rows * cols}> {loops.name(v)}{{}};")
    body += loops.body(program)
    for out, local, count in (("dy_dy", "s_dy", n * n), ("dy_du", "s_du", n * m)):
        body += [f"if ({out} != nullptr)", f"    for (int i = 0; i < {count}; i++)", f"        {out}[i] = {local}[i];"]
    return [
        f"// y_next = {meaning} of length h from y with the action set to u (y_next may be y); where not null,",
        "// dy_dy = dy_next/dy (dimension x dimension) and dy_du = dy_next/du, row-major, exact through the stages.",
        "template <class State, class Action, class Out>",
        f"void {name}(const State &y, const Action &u, double h, Out &y_next, double *dy_dy = nullptr,",
        "        double *dy_du = nullptr) {",
        *indent(body),
        "}",
        "",
    ]


def _class(unit: Unit, members: tuple[list[str], set[str]]) -> list[str]:
    s = unit.system
    names = unit.names
    cls = unit.ident
    kernels, helpers = members
    public = [
        f"static constexpr std::size_t dimension = {unit.n};",
        f"static constexpr std::size_t action_dimension = {unit.m};",
        f"static constexpr std::size_t parameter_dimension = {len(s.params)};",
        "using state_type = std::array<double, dimension>;",
        "using action_type = std::array<double, action_dimension>;",
        "using parameter_type = std::array<double, parameter_dimension>;",
        "",
        *_values(unit),
        "",
        f"{cls}() = default;",
        "",
    ]
    public += _setter("set_action", "actions", "Actions", [names[a] for a in s.actions], "action_dimension")
    public += _setter(
        "set_parameters",
        "parameters",
        "Parameters",
        [names[p] for p in s.params],
        "parameter_dimension",
        ["parameters_set = true;"] if unit.unset else [],
    )
    public += kernels
    private = []
    if "sign" in helpers:
        private.append("static double sign(double x) { return static_cast<double>((x > 0.0) - (x < 0.0)); }")
    if "step" in helpers:
        private.append("static double step(double x) { return 0.5 * static_cast<double>((x > 0.0) + (x >= 0.0)); }")
    private += [f"static constexpr double {name} = {value};" for name, value in unit.constants]
    private += [f"double {names[a]} = 0.0;" for a in s.actions]
    private += [f"double {names[p]} = {_double(v, 0.0)};" for p, v in zip(s.params, unit.defaults, strict=True)]
    if unit.unset:
        private.append("bool parameters_set = false;")
    return [
        *c_block(unit.describe()),
        f"class {cls} {{",
        "public:",
        *indent(public),
        *(["", "private:", *indent(private)] if private else []),
        "};",
    ]


def _unused(code, configs: tuple[str, ...], state: str) -> list[str]:
    return [] if any(c in code.uses for c in configs) else [f"(void){state};"]


def _values(unit: Unit) -> list[str]:
    """The defaults, limits and periodic flags, as C's arrays (the same names without the prefix)."""

    def array(kind: str, size: str, name: str, items: list[str]) -> str:
        return f"static constexpr std::array<{kind}, {size}> {name} = {{{{{', '.join(items)}}}}};"

    lows, highs = ([_double(b[i]) for b in unit.action_bounds] for i in (0, 1))
    y_lows, y_highs = ([_double(b[i]) for b in unit.config_bounds] for i in (0, 1))
    return [
        "// Defaults (NaN: none), limits (infinite: none; a periodic configuration's is its range, [lo, hi)),",
        "// and which configurations project wraps, in declaration order.",
        array("double", "parameter_dimension", "P_DEFAULT", [_double(v) for v in unit.defaults]),
        array("double", "action_dimension", "U_LO", lows),
        array("double", "action_dimension", "U_HI", highs),
        array("double", "dimension", "Y_LO", y_lows),
        array("double", "dimension", "Y_HI", y_highs),
        array("bool", "dimension", "Y_PERIODIC", ["true" if v else "false" for v in unit.periodic]),
    ]


def _double(value: float | None, none: float | None = None) -> str:
    """A C++ double: `none` (or NaN) for no value, std::numeric_limits' infinity."""
    from ..symbolic.printing import double

    if value is None:
        value = none
    if value is None or value != value:
        return "std::numeric_limits<double>::quiet_NaN()"
    if value in (math.inf, -math.inf):
        return ("" if value > 0 else "-") + "std::numeric_limits<double>::infinity()"
    return double(value)


def _setter(
    method: str, argument: str, noun: str, targets: list[str], size: str, after: list[str] | None = None
) -> list[str]:
    out = [
        f"// Sets the {noun.lower()} in declaration order from any sized sequence; throws std::invalid_argument.",
        "template <class Sequence>",
        f"void {method}(const Sequence &{argument}) {{",
        f"    if (static_cast<std::size_t>(std::size({argument})) != {size})",
        f'        throw std::invalid_argument("{noun} must have size {len(targets)}.");',
    ]
    if targets:
        out.append(f"    auto it = std::begin({argument});")
        out += [f"    {name} = static_cast<double>(*it++);" for name in targets]
    out += [f"    {line}" for line in after or []]
    out += [
        "}",
        f"void {method}(std::initializer_list<double> {argument}) {{",
        f"    {method}<std::initializer_list<double>>({argument});",
        "}",
        "",
    ]
    return out


BACKEND = CppBackend()
