"""C++17: one header-only file per document, a class per model in the PACKAGE as namespace.

Each class is a Boost.Odeint system (`operator()(const State &y, Deriv &dydt, double t)`, any
container with `operator[]`), with `set_action`/`set_parameters` (any sized sequence or a braced
list; std::invalid_argument on a wrong length), `jacobian_x(y, J)` and `jacobian_u(y, J)` writing
J[i * dimension + j] (row-major, every entry), and `project(y)`, which recomputes the algebraic
configurations in place.
"""

from __future__ import annotations

from ..language.diagnostics import Diagnostic
from ..language.model import Model
from .emitter import DEFAULT_PACKAGE, Context, Unit, indent, statements
from .macros_table import CPP_MACROS
from .naming import C_MATH_NAMES, CPP_KEYWORDS, c_family_diagnostics, identifier, is_reserved_c
from .text import c_block, c_line

NAME = "cpp"
DIALECT = "cpp"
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
        "sign",
        "step",
    ]
)
_USED = frozenset(
    ["std", "y", "u", "dydt", "J", "t", "actions", "parameters", "it", "State", "Deriv", "Matrix", "Sequence"]
)
# A class may not have the name of one of its members, of a name its code uses, or of a macro.
MODEL_RESERVED = CPP_KEYWORDS | C_MATH_NAMES | CPP_MACROS | _MEMBERS | _USED
_SCOPE = CPP_KEYWORDS | C_MATH_NAMES | CPP_MACROS | _MEMBERS | _USED


def scope_reserved(ident: str) -> frozenset[str]:
    # A member may not have the name of its class.
    return _SCOPE | {ident}


def diagnostics(model: Model) -> list[Diagnostic]:
    found = c_family_diagnostics(model, NAME, "C++", file_scope_prefix=False)
    package = model.package
    if not package:
        return found
    section = next(s for s in model.syntax.items if getattr(s, "keyword", None) == "PACKAGE")
    span = model.absolute(section.span)
    for i, segment in enumerate(package.split(".")):
        why = _namespace_problem(segment, first=i == 0)
        if why:
            found.append(
                Diagnostic.make(
                    "DCML601",
                    f"package `{package}` cannot be a C++ namespace: {why}",
                    span,
                    target=NAME,
                    segment=segment,
                )
            )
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


def document_diagnostics(models: list[Model]) -> list[Diagnostic]:
    return []


def emit(units: list[Unit], ctx: Context) -> dict[str, str]:
    name = identifier(ctx.stem(units), CPP_KEYWORDS)
    guard = f"DCML_{name.upper()}_HPP"
    out = [
        c_line(ctx.header),
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "#include <array>",
        "#include <cmath>",
        "#include <cstddef>",
        "#include <initializer_list>",
        "#include <iterator>",
        "#include <stdexcept>",
    ]
    for unit in units:
        namespace = (unit.model.package or DEFAULT_PACKAGE).replace(".", "::")
        out += ["", f"namespace {namespace} {{", "", *_class(unit), "", f"}}  // namespace {namespace}"]
    out += ["", f"#endif  // {guard}", ""]
    return {f"{name}.hpp": "\n".join(out)}


def _class(unit: Unit) -> list[str]:
    s = unit.system
    names = unit.names
    cls = unit.ident
    access = {c: f"y[{i}]" for i, c in enumerate(s.configs)}
    access.update({n: names[n] for n in s.actions + s.params + tuple(c for c, _ in s.constants)})
    temp = "const double {name} = {expr};"
    helpers: set[str] = set()

    def kernel(name: str):
        code = unit.code(name, access)
        helpers.update(code.helpers)
        return code

    public = [
        f"static constexpr std::size_t dimension = {unit.n};",
        f"static constexpr std::size_t action_dimension = {unit.m};",
        f"static constexpr std::size_t parameter_dimension = {len(s.params)};",
        "using state_type = std::array<double, dimension>;",
        "using action_type = std::array<double, action_dimension>;",
        "using parameter_type = std::array<double, parameter_dimension>;",
        "",
        f"{cls}() = default;",
        "",
    ]
    public += _setter("set_action", "actions", "Actions", [names[a] for a in s.actions], "action_dimension")
    public += _setter("set_parameters", "parameters", "Parameters", [names[p] for p in s.params], "parameter_dimension")
    rhs = kernel("rhs")
    public += [
        "// dydt = f(y, u; p): the Boost.Odeint system function (t is unused: the model is time-invariant).",
        "template <class State, class Deriv>",
        "void operator()(const State &y, Deriv &dydt, double t) const {",
        *indent([*_unused(rhs, s.configs, "y"), "(void)t;", *statements(rhs, temp, lambda k, e: f"dydt[{k}] = {e};")]),
        "}",
        "",
    ]
    for name, doc in (
        ("jacobian_x", "J[i * dimension + j] = df_i/dy_j (row-major, dimension x dimension)."),
        ("jacobian_u", "J[i * action_dimension + k] = df_i/du_k (row-major, dimension x action_dimension)."),
    ):
        code = kernel("jac_x" if name == "jacobian_x" else "jac_u")
        public += [
            f"// {doc}",
            "template <class State, class Matrix>",
            f"void {name}(const State &y, Matrix &J) const {{",
            *indent(_unused(code, s.configs, "y") + statements(code, temp, lambda k, e: f"J[{k}] = {e};")),
            "}",
            "",
        ]
    project = kernel("project")
    public += [
        "// Recomputes the algebraic configurations of y from the differential ones, in place.",
        "template <class State>",
        "void project(State &y) const {",
        *indent(
            _unused(project, s.configs, "y") + statements(project, temp, lambda k, e: f"y[{s.algebraic[k]}] = {e};")
        ),
        "}",
    ]
    private = []
    if "sign" in helpers:
        private.append("static double sign(double x) { return static_cast<double>((x > 0.0) - (x < 0.0)); }")
    if "step" in helpers:
        private.append("static double step(double x) { return 0.5 * static_cast<double>((x > 0.0) + (x >= 0.0)); }")
    private += [f"static constexpr double {name} = {value};" for name, value in unit.constants]
    private += [f"double {names[a]} = 0.0;" for a in s.actions]
    private += [f"double {names[p]} = 0.0;" for p in s.params]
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


def _setter(method: str, argument: str, noun: str, targets: list[str], size: str) -> list[str]:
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
    out += [
        "}",
        f"void {method}(std::initializer_list<double> {argument}) {{",
        f"    {method}<std::initializer_list<double>>({argument});",
        "}",
        "",
    ]
    return out
