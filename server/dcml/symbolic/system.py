"""A checked model as SymPy expressions: f over the whole configuration vector, its Jacobians and
the projection onto the algebraic configurations, which also wraps the periodic ones into their
ranges (docs/language.md, "Equations").

VARs and algebraic configurations are substituted, so every expression depends only on the
differential configurations, the actions, the parameters and the named constants (kept as
symbols, so generated code names them). An algebraic configuration c = g(…) gets the exact
chain-rule derivative dc/dt = Σ ∂g/∂s · ds/dt over the differential configurations s; actions
are held constant between solver steps, so they contribute no time derivative. Consequently the
columns of ∂f/∂x that belong to algebraic configurations are zero: f reads the differential
configurations only, and the projection recomputes the algebraic ones from them.

Each kernel carries its expressions twice: `exprs`, fully substituted (the mathematical meaning,
and the sparsity pattern), and a `Program` that code is generated from, where every rate is a
named definition: the chain rule reads the rates it combines (dθ/dt = ∂θ/∂x_f·ẋ_f + …, with ẋ_f
computed once), and the Jacobians are taken in forward mode through the definitions (∂ẋ_f/∂φ_f
a definition of its own, reused by every output that needs it).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import cached_property

import sympy

from ..language.builtins import Kind
from ..language.model import Model
from .convert import SymbolicError, convert
from .functions import BUILTIN_OF, Fmod, Step, wrap
from .functions import Abs as RealAbs
from .functions import Sign as RealSign
from .optimize import ACTION, PARAMETER, STATE, Plan, Program, plan

#: Functions an expression may contain after lowering (the builtins', and the step that max and
#: min differentiate into); anything else is a bug caught early.
_ALLOWED = (*BUILTIN_OF, Step, Fmod)
_NOT_REAL = (sympy.S.ComplexInfinity, sympy.S.Infinity, sympy.S.NegativeInfinity, sympy.S.NaN, sympy.S.ImaginaryUnit)


@contextmanager
def deep_recursion(limit: int = 20_000) -> Iterator[None]:
    """SymPy recurses over expression trees; substituted VAR chains can be deep."""
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, limit))
    try:
        yield
    except RecursionError:
        raise SymbolicError("the model's expressions are nested too deeply to generate code") from None
    finally:
        sys.setrecursionlimit(old)


@dataclass(frozen=True)
class Kernel:
    """One generated function's outputs, row-major; `indices` names the output slots (state
    indices for the projection, flat row-major positions otherwise)."""

    name: str
    rows: int
    cols: int
    exprs: tuple[sympy.Expr, ...]
    indices: tuple[int, ...]
    #: What code is generated from (same values as `exprs`); None: `exprs` themselves.
    program: Program | None = None
    #: Rank of every input name (`graph.STATE`, `ACTION`, `PARAMETER`).
    ranks: tuple[tuple[str, int], ...] = ()
    _cse: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def nonzero(self) -> tuple[bool, ...]:
        return tuple(not e.is_zero for e in self.exprs)

    def plan(self) -> Plan:
        """The optimized kernel code is printed from (computed once)."""
        if "plan" not in self._cse:
            program = self.program or Program((), self.exprs)
            with deep_recursion():
                self._cse["plan"] = plan(program, dict(self.ranks), self.nonzero)
        return self._cse["plan"]

    def cse(self) -> tuple[list[tuple[sympy.Symbol, sympy.Expr]], list[sympy.Expr]]:
        """SymPy's common subexpressions of `exprs` (for inspection: code is printed from
        `plan()`); temporaries are named `cse.0`, `cse.1`, … (a name no DCML identifier can have)."""
        if "result" not in self._cse:
            with deep_recursion():
                temps = sympy.numbered_symbols("cse.", real=True)
                replacements, reduced = sympy.cse(list(self.exprs), symbols=temps, order="canonical")
            self._cse["result"] = (replacements, reduced)
        return self._cse["result"]

    @cached_property
    def uses(self) -> frozenset[str]:
        """Names of the model read by this kernel (by `exprs` or by its code)."""
        return frozenset(s.name for e in self.exprs for s in e.free_symbols) | self.plan().uses


@dataclass(frozen=True)
class System:
    model_name: str
    configs: tuple[str, ...]
    actions: tuple[str, ...]
    params: tuple[str, ...]
    constants: tuple[tuple[str, float], ...]
    algebraic: tuple[int, ...]
    rhs: Kernel
    jac_x: Kernel
    jac_u: Kernel
    project: Kernel
    jac_project: Kernel

    @property
    def kernels(self) -> tuple[Kernel, ...]:
        """Every kernel, in the order of the code generators' registry (`dcml.codegen.kernels`)."""
        return (self.rhs, self.jac_x, self.jac_u, self.project, self.jac_project)

    def kernel(self, name: str) -> Kernel:
        for kernel in self.kernels:
            if kernel.name == name:
                return kernel
        raise KeyError(f"no kernel `{name}`")


def lower(model: Model) -> System:
    """The symbolic system of a checked model without errors (`SymbolicError` otherwise)."""
    if model.has_errors:
        raise SymbolicError(f"model `{model.name}` has errors")
    with deep_recursion():
        return _Lowering(model).run()


def rates(model: Model) -> tuple[sympy.Expr, ...]:
    """f alone, over the whole configuration vector: the expressions of `lower(model).rhs.exprs`,
    without the Jacobians and the projection (which cost most of a large model's lowering), for the
    analysis layer when the "lowered" stage is not computed yet."""
    if model.has_errors:
        raise SymbolicError(f"model `{model.name}` has errors")
    with deep_recursion():
        return tuple(_Lowering(model).rates()[1])


class _Lowering:
    def __init__(self, model: Model) -> None:
        self.model = model
        self.symbols = {
            d.name: sympy.Symbol(d.name, real=True)
            for kind in (Kind.CONFIG, Kind.ACTION, Kind.PARAM, Kind.CONST)
            for d in model.of_kind(kind)
        }
        self.differential = [d.name for d in model.differential_configs]
        # VARs and algebraic configurations, substituted; a `d(…)` in them is a rate symbol.
        self.value: dict[str, sympy.Expr] = {}
        self.rate_symbol: dict[str, sympy.Symbol] = {}  # configuration → the symbol of its rate
        # rate symbol → its definition (over rate symbols), in dependency order
        self.definitions: dict[sympy.Symbol, sympy.Expr] = {}
        self.full: dict[sympy.Symbol, sympy.Expr] = {}  # rate symbol → its value, substituted
        self.current = None  # the equation being converted, for error spans

    def name(self, name: str) -> sympy.Expr:
        if name in self.value:
            return self.value[name]
        if name in self.symbols and not self.model.is_algebraic(name):
            return self.symbols[name]
        raise self.fail(f"`{name}` is used before its equation (a bug in the dependency order)")

    def substituted(self, expr: sympy.Expr) -> sympy.Expr:
        return expr.xreplace(self.full) if any(s in self.full for s in expr.free_symbols) else expr

    def derivative(self, name: str) -> sympy.Expr:
        if name in self.rate_symbol:
            return self.rate_symbol[name]
        if not self.model.is_algebraic(name) or name not in self.value:
            raise self.fail(f"d({name}) is used before its equation (a bug in the dependency order)")
        g = self.substituted(self.value[name])
        missing = [s for s in self.differential if self.symbols[s] in g.free_symbols and s not in self.rate_symbol]
        if missing:
            raise self.fail(f"d({name}) needs d({missing[0]}) first (a bug in the dependency order)")
        inputs = [s for s in self.differential if self.symbols[s] in g.free_symbols]
        return self.define(name, sympy.Add(*(g.diff(self.symbols[s]) * self.rate_symbol[s] for s in inputs)))

    def define(self, name: str, expr: sympy.Expr) -> sympy.Symbol:
        symbol = sympy.Symbol(f"rate.{name}", real=True)  # a name no DCML identifier can have
        self.rate_symbol[name] = symbol
        self.definitions[symbol] = expr
        self.full[symbol] = self.substituted(expr)
        return symbol

    def fail(self, message: str) -> SymbolicError:
        return SymbolicError(message, self.current.span if self.current is not None else None)

    def rates(self) -> tuple[list[sympy.Symbol], list[sympy.Expr]]:
        """The rate symbol of every configuration and f, its fully substituted value."""
        model = self.model
        for eq in model.order:
            self.current = eq
            expr = real_forms(convert(eq.expr, self.name, self.derivative))
            _check_real(self.substituted(expr), eq)
            if eq.derivative:
                self.define(eq.target, expr)
            else:
                self.value[eq.target] = expr
        self.current = None
        rates = [self.derivative(d.name) for d in model.configs]
        # factor_terms undoes SymPy's distribution of numeric factors (r/2*(a + b) → r*a/2 + r*b/2).
        f = [_clean(sympy.factor_terms(self.full[r])) for r in rates]
        for d, e in zip(model.configs, f, strict=True):
            _check_real(e, model.equation_for[d.name])
        return rates, f

    def run(self) -> System:
        model = self.model
        rates, f = self.rates()
        configs = [d.name for d in model.configs]
        actions = [d.name for d in model.actions]
        xs = [self.symbols[c] for c in configs]
        us = [self.symbols[a] for a in actions]
        jac_x = [_clean(fi.diff(x)) for fi in f for x in xs]
        jac_u = [_clean(fi.diff(u)) for fi in f for u in us]
        algebraic = tuple(i for i, c in enumerate(configs) if model.is_algebraic(c))
        n, m = len(configs), len(actions)
        definitions = tuple(self.definitions.items())
        ranks = tuple(
            (d.name, STATE if kind is Kind.CONFIG else ACTION if kind is Kind.ACTION else PARAMETER)
            for kind in (Kind.CONFIG, Kind.ACTION, Kind.PARAM, Kind.CONST)
            for d in model.of_kind(kind)
        )

        def jacobian(wrt: list[sympy.Symbol]) -> Program:
            extra, derivative = _forward(definitions, wrt)
            return Program(definitions + extra, tuple(derivative.get((r, w), sympy.S.Zero) for r in rates for w in wrt))

        project, written = _projection(
            model, configs, algebraic, self.symbols, lambda c: self.substituted(self.value[c])
        )
        return System(
            model_name=model.name,
            configs=tuple(configs),
            actions=tuple(actions),
            params=tuple(d.name for d in model.params),
            constants=tuple((d.name, float(d.value)) for d in model.constants),
            algebraic=algebraic,
            rhs=Kernel("rhs", n, 1, tuple(f), tuple(range(n)), Program(definitions, tuple(rates)), ranks),
            jac_x=Kernel("jac_x", n, n, tuple(jac_x), tuple(range(n * n)), jacobian(xs), ranks),
            jac_u=Kernel("jac_u", n, m, tuple(jac_u), tuple(range(n * m)), jacobian(us), ranks),
            project=Kernel("project", len(written), 1, project, written, None, ranks),
            jac_project=Kernel(
                "jac_project", n, n, _projection_jacobian(xs, project, written), tuple(range(n * n)), None, ranks
            ),
        )


def _projection(
    model: Model, configs: list[str], algebraic: tuple[int, ...], symbols: dict[str, sympy.Symbol], value
) -> tuple[tuple[sympy.Expr, ...], tuple[int, ...]]:
    """The projection's outputs and the state indices they go to: each algebraic configuration
    recomputed from the differential ones, which are read wrapped when periodic (so the result
    satisfies its equations), then wrapped itself when periodic; and each periodic differential
    configuration wrapped (`functions.wrap`, the one formula of every target). The differential
    ones come last: a target that writes y in place has then read every input before it writes one."""
    ranges = model.config_bounds
    periodic = {i for i, c in enumerate(model.configs) if c.periodic and all(map(math.isfinite, ranges[i]))}
    wrapped = {symbols[configs[i]]: wrap(symbols[configs[i]], *ranges[i]) for i in periodic if i not in algebraic}
    outputs: list[sympy.Expr] = []
    for i in algebraic:
        g = value(configs[i]).xreplace(wrapped)
        g = real_forms(g)
        outputs.append(wrap(g, *ranges[i]) if i in periodic else g)
    differential = tuple(sorted(i for i in periodic if i not in algebraic))
    outputs += [wrapped[symbols[configs[i]]] for i in differential]
    return tuple(outputs), algebraic + differential


def _projection_jacobian(
    xs: list[sympy.Symbol], outputs: tuple[sympy.Expr, ...], written: tuple[int, ...]
) -> tuple[sympy.Expr, ...]:
    """∂P/∂y of the whole projected state (row-major, n × n): identity rows for the configurations
    the projection leaves alone; a wrap differentiates to 1 (almost everywhere: it is a translation
    by a multiple of the period, `Fmod.fdiff`). Discrete-time steps chain it after the update."""
    value = dict(zip(written, outputs, strict=True))
    rows = [value.get(i, x) for i, x in enumerate(xs)]
    return tuple(_clean(r.diff(x)) for r in rows for x in xs)


def _forward(
    definitions: tuple[tuple[sympy.Symbol, sympy.Expr], ...], wrt: list[sympy.Symbol]
) -> tuple[tuple[tuple[sympy.Symbol, sympy.Expr], ...], dict[tuple[sympy.Symbol, sympy.Symbol], sympy.Expr]]:
    """Forward-mode derivatives of every definition with respect to each of `wrt`: the chain rule
    through the definitions it reads. Returns the new definitions (one per nonzero derivative) and
    (definition, variable) → the symbol of that derivative."""
    extra: list[tuple[sympy.Symbol, sympy.Expr]] = []
    derivative: dict[tuple[sympy.Symbol, sympy.Symbol], sympy.Expr] = {}
    known: list[sympy.Symbol] = []
    for symbol, expr in definitions:
        free = expr.free_symbols
        partials = {k: expr.diff(k) for k in known if k in free}
        for w in wrt:
            d = expr.diff(w) if w in free else sympy.S.Zero
            for k, partial in partials.items():
                dk = derivative.get((k, w))
                if dk is not None:
                    d += partial * dk
            d = _clean(d)
            if d != 0:
                name = sympy.Symbol(f"d.{symbol.name}.{w.name}", real=True)
                extra.append((name, d))
                derivative[(symbol, w)] = name
        known.append(symbol)
    return tuple(extra), derivative


def real_forms(expr: sympy.Expr) -> sympy.Expr:
    """`expr` with SymPy's own `Abs` and `sign`, which its rewrites bring in ((y*y)^a is
    Abs(y)^(2*a) for a real y), as the language's real-valued ones (`functions`), which every
    target prints and which differentiate without `re`/`im` terms."""
    if expr.has(sympy.Abs, sympy.sign):
        expr = expr.replace(sympy.Abs, RealAbs).replace(sympy.sign, RealSign)
    return expr


def _clean(expr: sympy.Expr) -> sympy.Expr:
    """Drop the Dirac deltas SymPy's own step functions differentiate into (they are zero almost
    everywhere), and refuse anything no target can print."""
    if expr.has(sympy.DiracDelta):
        expr = expr.replace(lambda e: isinstance(e, sympy.DiracDelta), lambda e: sympy.S.Zero)
    expr = real_forms(expr)
    for node in sympy.preorder_traversal(expr):
        if isinstance(node, sympy.Function) and not isinstance(node, _ALLOWED):
            raise SymbolicError(f"internal: `{type(node).__name__}` cannot be generated")
        if isinstance(node, sympy.Derivative | sympy.Subs):
            raise SymbolicError("internal: an unevaluated derivative remained")
    return expr


def _check_real(expr: sympy.Expr, eq) -> None:
    if expr.has(*_NOT_REAL):
        raise SymbolicError(
            f"the equation for {eq.label} evaluates to a complex, infinite or undefined value "
            "(e.g. log(0), sqrt(-1) or 0/0 of literals); no target can compute it",
            eq.span,
        )
