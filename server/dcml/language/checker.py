"""Semantic checks (codes in `codes.py`, listed in the README): from a model's syntax to a
checked `Model` with its diagnostics.

Names are resolved in one pass over the declarations and the expressions; that pass also builds
the position index, so hover, rename and completion never re-walk the syntax.
"""

from __future__ import annotations

import math
from dataclasses import replace
from types import MappingProxyType

from .builtins import CONSTANTS, DERIVATIVE, FUNCTIONS, REQUIRED_SECTIONS, SECTION_ORDER, Kind
from .codes import UNUSED_BY_KIND
from .diagnostics import Diagnostic
from .folding import LARGEST, FoldFailure, evaluate, fold
from .model import Model, Occurrence, PositionIndex, Role
from .positions import Span
from .quoting import quote
from .suggest import closest, did_you_mean
from .syntax import Binary, Call, Decl, Derivative, Equation, Expr, ModelSyntax, Name, Number, Section, Unary, walk

_ASSIGN_CODES = {Kind.ACTION: "DCML402", Kind.PARAM: "DCML403", Kind.CONST: "DCML404"}

Node = tuple[str, str]  # ("v", name): the value of a VAR or algebraic configuration; ("d", name): d(name)


def check(syntax: ModelSyntax, syntax_diagnostics: list[Diagnostic] = (), text: str = "") -> Model:  # type: ignore[assignment]
    """The checked model; `text`, the model's text, lets messages quote what the user wrote."""
    return _Checker(syntax, list(syntax_diagnostics), text).run()


class _Checker:
    def __init__(self, syntax: ModelSyntax, diagnostics: list[Diagnostic], text: str = "") -> None:
        self.syntax = syntax
        self.text = text
        self.diagnostics = diagnostics
        self.broken = any(d.is_error for d in diagnostics)
        self.symbols: dict[str, Decl] = {}
        self.occurrences: list[Occurrence] = []
        self.used: set[str] = set()
        #: id(equation) → the names its expression reads, as ("v", name) or ("d", name) for d(name)
        self.reads: dict[int, list[Node]] = {}

    def report(self, code: str, message: str, span: Span, **data) -> None:
        self.diagnostics.append(Diagnostic.make(code, message, span, **data))

    def run(self) -> Model:
        syntax = self.syntax
        sections = [i for i in syntax.items if isinstance(i, Section)]
        equations = tuple(i for i in syntax.items if isinstance(i, Equation))
        self.check_sections(sections, equations)
        declarations = tuple(d for s in sections for d in s.decls)
        self.declare(declarations)
        equation_for = self.check_targets(equations)
        constants = self.check_constants(declarations)
        declarations = self.check_declared_values(declarations, constants)
        for eq in equations:
            if eq.expr is not None:
                self.check_values(self.check_expression(eq), constants)
        self.check_completeness(equation_for, equations)
        self.check_angles(equations, equation_for)
        self.check_unused(declarations, equations)
        order = self.order(equations, equation_for)
        self.occurrences.sort(key=lambda o: o.span.offset)
        self.diagnostics.sort(key=lambda d: d.span.offset)
        return Model(
            syntax=syntax,
            declarations=declarations,
            equations=equations,
            symbols=MappingProxyType(self.symbols),
            equation_for=MappingProxyType(equation_for),
            order=order,
            index=PositionIndex(tuple(self.occurrences)),
            diagnostics=tuple(self.diagnostics),
            text=self.text,
        )

    # -- structure ----------------------------------------------------------------------------
    def check_sections(self, sections: list[Section], equations: tuple[Equation, ...]) -> None:
        seen: dict[str, Section] = {}
        for section in sections:
            first = seen.get(section.keyword)
            if first is not None:
                self.report(
                    "DCML202",
                    f"second {section.keyword} section in model `{self.syntax.name}`: merge its names into "
                    "the first one",
                    section.keyword_span,
                    section=section.keyword,
                )
            else:
                seen[section.keyword] = section
        for keyword, code in zip(REQUIRED_SECTIONS, ("DCML203", "DCML204"), strict=True):
            if keyword not in seen:
                what = "actions (inputs)" if keyword == "ACTION" else "configuration variables (the state)"
                self.report(
                    code,
                    f"model `{self.syntax.name}` has no {keyword} section: declare its {what} with "
                    f"`{keyword} : name, …;`",
                    self.syntax.name_span,
                    section=keyword,
                )
        if not equations and not self.broken:
            self.report(
                "DCML205",
                f"model `{self.syntax.name}` has no equations: give each configuration `d(name) = …;`",
                self.syntax.name_span,
            )
        rank = -1
        previous = ""
        for item in self.syntax.items:
            here = item.rank
            label = f"the {item.keyword} section" if isinstance(item, Section) else "equations"
            if here < rank:
                span = item.keyword_span if isinstance(item, Section) else item.span
                self.report(
                    "DCML207",
                    f"{label[0].upper() + label[1:]} should come before {previous}: the usual order is "
                    f"{', '.join(SECTION_ORDER)}, then the equations (`dcml fmt` reorders them)",
                    span,
                )
                break
            if here > rank:
                rank, previous = here, label

    # -- declarations -------------------------------------------------------------------------
    def declare(self, declarations: tuple[Decl, ...]) -> None:
        for decl in declarations:
            self.occurrences.append(Occurrence(decl.name, decl.span, Role.DECLARATION))
            name = decl.name
            if name == DERIVATIVE:
                self.report(
                    "DCML305",
                    "`d` is reserved for the derivative operator `d(…)`; choose another name",
                    decl.span,
                    name=name,
                )
                continue
            if name in CONSTANTS:
                self.report(
                    "DCML303",
                    f"`{name}` is a predefined constant ({CONSTANTS[name].doc.split(',')[0]}); choose another name",
                    decl.span,
                    name=name,
                )
                continue
            if name in FUNCTIONS:
                self.report(
                    "DCML304", f"`{name}` is the name of a built-in function; choose another name", decl.span, name=name
                )
                continue
            first = self.symbols.get(name)
            if first is not None:
                self.report(
                    "DCML301",
                    f"`{name}` is already declared as {_article(first.kind.noun)} in this model; names must be "
                    "unique across its sections",
                    decl.span,
                    name=name,
                )
                continue
            self.symbols[name] = decl

    # -- values -------------------------------------------------------------------------------
    def check_constants(self, declarations: tuple[Decl, ...]) -> dict[str, float]:
        """The values of `pi`, `e` and the model's constants; a constant out of range is reported."""
        constants = {name: c.value for name, c in CONSTANTS.items()}
        for decl in declarations:
            if decl.kind is not Kind.CONST or decl.value is None or self.symbols.get(decl.name) is not decl:
                continue
            if math.isfinite(decl.value):
                constants[decl.name] = decl.value
            else:
                self.report(
                    "DCML409",
                    f"constant `{decl.name}`: the number `{decl.value_text}` is out of range (larger than "
                    f"{LARGEST}); write a smaller number, or change the units",
                    decl.span,
                    name=decl.name,
                )
        return constants

    def check_declared_values(self, declarations: tuple[Decl, ...], constants: dict[str, float]) -> tuple[Decl, ...]:
        """Check where each declaration's default, limits and `periodic` belong, resolve and fold
        the expressions, check the numbers; the declarations with their values (the symbol table
        now holds these)."""
        out: list[Decl] = []
        for decl in declarations:
            self.check_placement(decl)
            if decl.default is None and decl.bounds is None:
                out.append(decl)
                continue
            default_value = self.declared_value(decl, "default", decl.default, constants)
            bounds = decl.bounds
            if bounds is not None:
                bounds = replace(
                    bounds,
                    lower_value=self.declared_value(decl, "lower limit", bounds.lower, constants),
                    upper_value=self.declared_value(decl, "upper limit", bounds.upper, constants),
                )
            folded = replace(decl, default_value=default_value, bounds=bounds)
            self.check_limits(folded)
            self.check_period(folded)
            if self.symbols.get(decl.name) is decl:
                self.symbols[decl.name] = folded
            out.append(folded)
        return tuple(out)

    def check_placement(self, decl: Decl) -> None:
        """A default only on a parameter, `periodic` only on a configuration, limits not on a
        constant or variable, a half-open interval only on a periodic name."""
        what = f"`{decl.name}` is {_article(decl.kind.noun)}"
        if decl.periodic and decl.kind is not Kind.CONFIG and decl.periodic_span is not None:
            self.report(
                "DCML704",
                f"{what}: only configuration variables can be `periodic` (an angle that wraps); remove `periodic`",
                decl.periodic_span,
                name=decl.name,
            )
        if decl.default is not None and decl.kind is not Kind.PARAM:
            self.report(
                "DCML705",
                f"{what}: only parameters take a default value ({_NO_DEFAULT[decl.kind]}); remove `= …`",
                decl.default.span,
                name=decl.name,
            )
        bounds = decl.bounds
        if bounds is None:
            return
        if decl.kind in (Kind.CONST, Kind.VAR):
            self.report(
                "DCML706",
                f"{what}: limits are for actions, parameters and configurations ({_NO_LIMITS[decl.kind]}); "
                "remove `in […]`",
                bounds.span,
                name=decl.name,
            )
        elif bounds.upper_open and not decl.periodic:
            span = bounds.span
            close = Span(span.end_line, span.end_column - 1, span.end_offset - 1, *span[3:])
            periodic = f", or, for an angle that wraps by a full turn, mark `{decl.name} periodic`"
            periodic = periodic if decl.kind is Kind.CONFIG else ""
            self.report(
                "DCML708",
                f"`[lower, upper)` leaves the upper limit out, which only the range of a periodic configuration "
                f"does: close the limits of `{decl.name}` with `]`{periodic}",
                close,
                name=decl.name,
            )

    def check_limits(self, decl: Decl) -> None:
        """lower < upper, and the default inside the limits."""
        bounds = decl.bounds
        if bounds is None or bounds.lower_value is None or bounds.upper_value is None:
            return
        lower, upper = bounds.lower_value, bounds.upper_value
        if lower >= upper:
            self.report(
                "DCML701",
                f"the lower limit of `{decl.name}` ({_number(lower)}) is not below its upper limit "
                f"({_number(upper)}): write the smaller one first",
                bounds.span,
                name=decl.name,
            )
            return
        value = decl.default_value
        if value is None or decl.default is None or decl.kind is not Kind.PARAM:
            return
        inside = lower <= value < upper if bounds.upper_open else lower <= value <= upper
        if not inside:
            close = ")" if bounds.upper_open else "]"
            self.report(
                "DCML702",
                f"the default of `{decl.name}` ({_number(value)}) is outside its limits "
                f"[{_number(lower)}, {_number(upper)}{close}: change the default or the limits",
                decl.default.span,
                name=decl.name,
            )

    def check_period(self, decl: Decl) -> None:
        """DCML709: a periodic configuration whose range is not a full turn. `periodic` marks an
        angle, which wraps by 2*pi; a shorter range is almost always a limit written as a wrap
        (`phi periodic in [-0.6, 0.6)` turns full left steering into nearly full right)."""
        bounds = decl.bounds
        if not decl.periodic or decl.kind is not Kind.CONFIG or bounds is None or decl.periodic_span is None:
            return
        lower, upper = bounds.lower_value, bounds.upper_value
        if lower is None or upper is None or not lower < upper or not math.isfinite(upper - lower):
            return
        period = upper - lower
        if abs(period - FULL_TURN) <= 1e-6 * FULL_TURN:
            return
        past = upper + period / 12  # a value just past the upper end, and where the wrap puts it
        wrapped = lower + math.fmod(math.fmod(past - lower, period) + period, period)
        written = f"[{self.source(bounds.lower, lower)}, {self.source(bounds.upper, upper)}]"
        self.report(
            "DCML709",
            f"`{decl.name}` wraps with period {_number(period)}, not a full turn (2*pi): a value of {_number(past)} "
            f"becomes {_number(wrapped)}; for a limit write `{decl.name} in {written}` without `periodic`",
            decl.periodic_span,
            name=decl.name,
        )

    def source(self, expr: Expr, value: float) -> str:
        """What the user wrote for `expr` (a limit), else its value."""
        written = self.text[expr.span.offset : expr.span.end_offset] if self.text else ""
        return written if written and "\n" not in written and len(written) <= 40 else _number(value)

    def declared_value(self, decl: Decl, what: str, expr: Expr | None, constants: dict[str, float]) -> float | None:
        """The value of a default or limit expression (None when it has none), whose names join
        the position index as uses; a name that is not a constant is reported."""
        if expr is None:
            return None
        nodes = list(walk(expr))
        symbols = self.symbols
        constant = True
        for node in nodes:
            if isinstance(node, Name):
                name = node.name
                found = symbols.get(name)
                if found is not None:
                    self.occurrences.append(Occurrence(name, node.span, Role.USE))
                    self.used.add(name)
                    if found.kind is not Kind.CONST:
                        constant = False
                        self.report(
                            "DCML703",
                            f"the {what} of `{decl.name}` reads `{name}`, {_article(found.kind.noun)}: defaults "
                            "and limits are constant expressions (numbers, CONST names, `pi`, `e`, built-in "
                            f"functions); write a number, or declare `{name}` in CONST",
                            node.span,
                            name=name,
                        )
                elif not self.resolve_builtin(node, None):
                    constant = False
                    self.undeclared(name, node.span, None)
            elif isinstance(node, Derivative):
                constant = False
                if node.name in symbols:
                    self.occurrences.append(Occurrence(node.name, node.name_span, Role.DERIVATIVE))
                    self.used.add(node.name)
                self.report(
                    "DCML703",
                    f"the {what} of `{decl.name}` reads `d({node.name})`, a rate of change: defaults and limits "
                    "are constant expressions; write a number",
                    node.span,
                    name=node.name,
                )
            else:
                self.check_operation(node, None)
        value, problems = evaluate(nodes, constants)
        if constant:
            self.report_folding(problems)
        return value

    def check_values(self, nodes: list[Expr], constants: dict[str, float]) -> None:
        self.report_folding(fold(nodes, constants))

    def report_folding(self, problems: list[FoldFailure]) -> None:
        for node, reason in problems:
            if isinstance(node, Number):
                self.report(
                    "DCML409",
                    f"the number `{node.text}` {reason}; write a smaller number, or change the units",
                    node.span,
                )
                continue
            shown = quote(self.text[node.span.offset : node.span.end_offset], 40) if self.text else "this expression"
            self.report(
                "DCML409",
                f"{shown} {reason}: its value is computed from constants alone; change them so that it is a "
                "finite real number",
                node.span,
            )

    # -- equations ----------------------------------------------------------------------------
    def check_targets(self, equations: tuple[Equation, ...]) -> dict[str, Equation]:
        equation_for: dict[str, Equation] = {}
        for eq in equations:
            decl = self.symbols.get(eq.target)
            role = Role.DERIVATIVE_TARGET if eq.derivative else Role.TARGET
            if decl is None:
                self.undeclared(eq.target, eq.target_span, eq, as_target=True)
                continue
            self.occurrences.append(Occurrence(eq.target, eq.target_span, role, eq))
            if eq.derivative and decl.kind is not Kind.CONFIG:
                self.report(
                    "DCML401",
                    f"`d({eq.target})`: `{eq.target}` is {_article(decl.kind.noun)}, and only configuration "
                    "variables have derivatives",
                    eq.target_span,
                    name=eq.target,
                )
                continue
            if decl.kind in _ASSIGN_CODES:
                self.report(
                    _ASSIGN_CODES[decl.kind],
                    f"`{eq.target}` is {_article(decl.kind.noun)}: its value comes from outside the model and "
                    "cannot be assigned",
                    eq.target_span,
                    name=eq.target,
                )
                continue
            first = equation_for.get(eq.target)
            if first is not None:
                self.report(
                    "DCML406",
                    f"`{eq.target}` already has an equation (`{first.label} = …`); each name has exactly one",
                    eq.target_span,
                    name=eq.target,
                )
                continue
            equation_for[eq.target] = eq
        return equation_for

    def undeclared(self, name: str, span: Span, eq: Equation | None, as_target: bool = False) -> None:
        if as_target and name in CONSTANTS:
            self.report("DCML404", f"`{name}` is a predefined constant and cannot be assigned", span, name=name)
            return
        candidates = list(self.symbols) + ([] if as_target else list(CONSTANTS))
        suggestion = closest(name, candidates)
        self.report(
            "DCML302",
            f"`{name}` is not declared{did_you_mean(suggestion)}",
            span,
            name=name,
            suggestion=suggestion,
            derivative=as_target and eq is not None and eq.derivative,
        )

    def check_expression(self, eq: Equation) -> list[Expr]:
        """Resolve the names of `eq`'s expression; return its nodes, parents before children."""
        symbols = self.symbols
        reads: list[Node] = []
        self.reads[id(eq)] = reads
        nodes = list(walk(eq.expr))  # type: ignore[arg-type]
        for node in nodes:
            if isinstance(node, Name):
                name = node.name
                reads.append(("v", name))
                if name in symbols:
                    self.occurrences.append(Occurrence(name, node.span, Role.USE, eq))
                    self.used.add(name)
                elif not self.resolve_builtin(node, eq):
                    self.undeclared(name, node.span, eq)
            elif isinstance(node, Derivative):
                reads.append(("d", node.name))
                decl = symbols.get(node.name)
                if decl is None:
                    self.undeclared(node.name, node.name_span, eq)
                    continue
                self.occurrences.append(Occurrence(node.name, node.name_span, Role.DERIVATIVE, eq))
                self.used.add(node.name)
                if decl.kind is not Kind.CONFIG:
                    self.report(
                        "DCML401",
                        f"`d({node.name})`: `{node.name}` is {_article(decl.kind.noun)}, and only configuration "
                        "variables have derivatives",
                        node.name_span,
                        name=node.name,
                    )
            else:
                self.check_operation(node, eq)
        return nodes

    def resolve_builtin(self, node: Name, eq: Equation | None) -> bool:
        """Record a predefined constant, or report a function used as a value; False for any other name."""
        name = node.name
        if name in CONSTANTS:
            self.occurrences.append(Occurrence(name, node.span, Role.CONSTANT, eq))
            return True
        if name in FUNCTIONS:
            fn = FUNCTIONS[name]
            self.report("DCML308", f"`{name}` is a function: call it as `{fn.signature}`", node.span, name=name)
            return True
        return False

    def check_operation(self, node: Expr, eq: Equation | None) -> None:
        """The checks every expression gets, whatever it computes: calls, and division by a literal 0."""
        if isinstance(node, Call):
            self.check_call(node, eq)
        elif isinstance(node, Binary) and node.op == "/" and _is_zero(node.right):
            self.report("DCML505", "division by zero: the right side of `/` is the literal 0", node.right.span)

    def check_call(self, call: Call, eq: Equation | None) -> None:
        fn = FUNCTIONS.get(call.function)
        if fn is None:
            decl = self.symbols.get(call.function)
            if decl is not None or call.function in CONSTANTS:
                noun = decl.kind.noun if decl else "predefined constant"
                self.report(
                    "DCML309",
                    f"`{call.function}` is {_article(noun)}, not a function: it cannot be called",
                    call.function_span,
                    name=call.function,
                )
                if decl is not None:
                    self.used.add(call.function)
                return
            suggestion = closest(call.function, FUNCTIONS)
            self.report(
                "DCML306",
                f"unknown function `{call.function}`{did_you_mean(suggestion)}",
                call.function_span,
                name=call.function,
                suggestion=suggestion,
            )
            return
        self.occurrences.append(Occurrence(call.function, call.function_span, Role.FUNCTION, eq))
        if len(call.args) != fn.arity:
            plural = "argument" if fn.arity == 1 else "arguments"
            self.report(
                "DCML307",
                f"`{fn.name}` takes {fn.arity} {plural} ({fn.signature}), not {len(call.args)}",
                call.span,
                name=fn.name,
            )

    def check_angles(self, equations: tuple[Equation, ...], equation_for: dict[str, Equation]) -> None:
        """DCML707: a configuration not marked `periodic` that the equations treat as an angle. It
        is one when every value of it read in the equations sits inside the argument of sin, cos or
        tan, where only sums, differences, signs and integer multiples lead to it (so the equations
        are 2*pi-periodic in it), and it is read at least once; or when it is algebraic and its own
        equation is an atan2 (plus or minus constant terms) and every read of it is so.

        Only a model that describes values already (some default, limit or `periodic`) is hinted:
        a model written without them, like the paper's listings, keeps exactly its diagnostics. A
        configuration with limits is never hinted: it is bounded, and must not wrap."""
        if any(eq.expr is None for eq in equations):
            return  # a broken expression may read it otherwise
        if not any(d.default is not None or d.bounds is not None or d.periodic for d in self.symbols.values()):
            return
        angular: set[str] = set()
        other: set[str] = set()
        for eq in equations:
            for name, is_angle in _value_reads(eq.expr):  # type: ignore[arg-type]
                (angular if is_angle else other).add(name)
        for decl in self.symbols.values():
            if decl.kind is not Kind.CONFIG or decl.periodic or decl.bounds is not None or decl.name in other:
                continue  # a configuration with limits is bounded (a steering angle): it must not wrap
            eq = equation_for.get(decl.name)
            by_atan2 = eq is not None and not eq.derivative and _is_atan2(eq.expr, self.symbols)
            if decl.name not in angular and not by_atan2:
                continue
            how = "its equation is an atan2" if by_atan2 else "the equations read it only through sin, cos and tan"
            self.report(
                "DCML707",
                f"configuration `{decl.name}` looks like an angle ({how}): mark it `{decl.name} periodic` so that "
                "its value wraps into [-pi, pi)",
                decl.span,
                name=decl.name,
            )

    def check_completeness(self, equation_for: dict[str, Equation], equations: tuple[Equation, ...]) -> None:
        targets = {eq.target for eq in equations}
        for decl in self.symbols.values():
            if decl.name in targets:
                continue
            if decl.kind is Kind.CONFIG:
                self.report(
                    "DCML405",
                    f"configuration `{decl.name}` has no equation: add `d({decl.name}) = …;` or, for an algebraic "
                    f"configuration, `{decl.name} = …;`",
                    decl.span,
                    name=decl.name,
                )
            elif decl.kind is Kind.VAR:
                self.report(
                    "DCML407",
                    f"variable `{decl.name}` is never defined: add `{decl.name} = …;`",
                    decl.span,
                    name=decl.name,
                )

    def check_unused(self, declarations: tuple[Decl, ...], equations: tuple[Equation, ...]) -> None:
        if any(eq.expr is None for eq in equations):
            return  # a broken expression may be where the name is used
        for decl in self.symbols.values():
            code = UNUSED_BY_KIND.get(decl.kind)
            if code and decl.name not in self.used:
                self.report(
                    code,
                    f"{decl.kind.noun} `{decl.name}` is declared but never used",
                    decl.span,
                    name=decl.name,
                )

    # -- dependencies -------------------------------------------------------------------------
    def order(self, equations: tuple[Equation, ...], equation_for: dict[str, Equation]) -> tuple[Equation, ...]:
        """Topological order of the equations; a cycle is reported once, naming its members."""
        symbols = self.symbols

        def is_value(name: str) -> bool:  # a name computed by an equation (not a state or an input)
            eq = equation_for.get(name)
            return eq is not None and not eq.derivative

        def node_of(eq: Equation) -> Node:
            return ("d" if eq.derivative else "v", eq.target)

        graph: dict[Node, list[Node]] = {}

        def deps(eq: Equation) -> list[Node]:
            return [
                (kind, name)
                for kind, name in self.reads.get(id(eq), ())
                if (kind == "v" and is_value(name)) or (kind == "d" and name in equation_for)
            ]

        def chain_rule(name: str) -> list[Node]:
            """d(name) of an algebraic configuration or VAR needs its value's inputs' derivatives."""
            found: list[Node] = [("v", name)]
            for kind, read in self.reads.get(id(equation_for[name]), ()):
                decl = symbols.get(read)
                if kind == "v" and read in equation_for and decl is not None and decl.kind in (Kind.CONFIG, Kind.VAR):
                    found.append(("d", read))
            return found

        pending = [node_of(eq) for eq in equation_for.values()]
        while pending:
            node = pending.pop()
            if node in graph:
                continue
            kind, name = node
            eq = equation_for.get(name)
            if eq is None:
                graph[node] = []
            elif kind == "d" and not eq.derivative:
                graph[node] = chain_rule(name)
            else:
                graph[node] = deps(eq)
            pending.extend(graph[node])

        cycles = _strongly_connected(graph)
        for cycle in cycles:
            members = [equation_for[name] for _, name in cycle if name in equation_for]
            first = min(members, key=lambda e: e.span.offset)
            labels = [f"d({n})" if k == "d" else n for k, n in cycle]
            self.report(
                "DCML408",
                f"dependency cycle: {' → '.join(f'`{x}`' for x in labels + labels[:1])}; one of these equations "
                "must not depend on the others",
                first.target_span,
                cycle=labels,
            )
        if cycles:
            return equations
        order: list[Equation] = []
        done: set[Node] = set()
        for start in [node_of(eq) for eq in equations if equation_for.get(eq.target) is eq]:
            stack = [(start, iter(graph.get(start, ())))]
            if start in done:
                continue
            done.add(start)
            while stack:
                node, children = stack[-1]
                child = next(children, None)
                if child is None:
                    stack.pop()
                    eq = equation_for.get(node[1])
                    if eq is not None and node == node_of(eq):
                        order.append(eq)
                elif child not in done:
                    done.add(child)
                    stack.append((child, iter(graph.get(child, ()))))
        return tuple(order)


def _strongly_connected(graph: dict[Node, list[Node]]) -> list[list[Node]]:
    """Tarjan's algorithm without recursion: the cycles (components of more than one node, or a
    node that depends on itself), each in dependency order."""
    index: dict[Node, int] = {}
    low: dict[Node, int] = {}
    on_stack: set[Node] = set()
    stack: list[Node] = []
    cycles: list[list[Node]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(graph[root]))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(graph.get(child, ()))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1 or node in graph.get(node, ()):
                    cycles.append(component[::-1])
    return cycles


#: Why each kind of name but a parameter has no default (DCML705), and why constants and variables
#: have no limits (DCML706).
_NO_DEFAULT = {
    Kind.ACTION: "an action's value is an input, given at every instant",
    Kind.CONST: "a constant's value is its number",
    Kind.CONFIG: "a configuration's value is the state, integrated from its initial value",
    Kind.VAR: "a variable's value comes from its equation",
}
_NO_LIMITS = {Kind.CONST: "a constant has one value", Kind.VAR: "a variable's value follows from its equation"}


_TRIG = frozenset({"sin", "cos", "tan"})

#: The period of an angle (DCML709 reports a periodic configuration whose range is another).
FULL_TURN = 2 * math.pi


def _value_reads(expr: Expr) -> list[tuple[str, bool]]:
    """Each name read as a value in `expr`, and whether it is read as an angle: inside the argument
    of sin/cos/tan, reached from it through +, -, signs and integer multiples only."""
    found: list[tuple[str, bool]] = []
    stack: list[tuple[Expr, bool]] = [(expr, False)]
    while stack:
        node, angle = stack.pop()
        if isinstance(node, Name):
            found.append((node.name, angle))
        elif isinstance(node, Call):
            trig = node.function in _TRIG and len(node.args) == 1
            stack.extend((arg, trig) for arg in node.args)
        elif isinstance(node, Unary):
            stack.append((node.operand, angle))
        elif isinstance(node, Binary):
            if node.op in "+-":
                stack += [(node.left, angle), (node.right, angle)]
            elif node.op == "*" and _is_integer(node.left):
                stack += [(node.left, False), (node.right, angle)]
            elif node.op == "*" and _is_integer(node.right):
                stack += [(node.left, angle), (node.right, False)]
            else:
                stack += [(node.left, False), (node.right, False)]
    return found


def _is_integer(expr: Expr) -> bool:
    return isinstance(expr, Number) and expr.value.is_integer()


def _is_atan2(expr: Expr | None, symbols) -> bool:
    """`atan2(…)`, possibly plus or minus terms made of numbers and constants only."""
    terms: list[Expr] = [expr] if expr is not None else []
    calls = 0
    while terms:
        node = terms.pop()
        if isinstance(node, Binary) and node.op in "+-":
            terms += [node.left, node.right]
        elif isinstance(node, Unary):
            terms.append(node.operand)
        elif isinstance(node, Call) and node.function == "atan2":
            calls += 1
        elif not all(_is_constant_leaf(n, symbols) for n in walk(node)):
            return False
    return calls == 1


def _is_constant_leaf(node: Expr, symbols) -> bool:
    if isinstance(node, Name):
        decl = symbols.get(node.name)
        return node.name in CONSTANTS or (decl is not None and decl.kind is Kind.CONST)
    return not isinstance(node, Derivative)


def _number(value: float) -> str:
    return f"{value:.6g}"


def _is_zero(expr) -> bool:
    return isinstance(expr, Number) and expr.value == 0


def _article(noun: str) -> str:
    return f"an {noun}" if noun[0] in "aeiou" else f"a {noun}"
