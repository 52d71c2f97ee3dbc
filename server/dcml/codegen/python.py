"""Python: one module per document, a class per model, for `scipy.integrate.solve_ivp`.

Scalar path on `math` (lists in, lists out; an ndarray state is converted with `tolist()` first,
which is what makes scalar Python fast):

    model = Bart(parameters=[...], action=[...])      # or set_parameters / set_action
    model = Bart(tt_wheel_radius=0.05, ...)            # by name; PARAM_DEFAULTS fill the others
    model.rhs(t, y) -> list                            # solve_ivp's fun
    model.jac(t, y) -> list of rows, n × n             # solve_ivp's jac: jac[i][j] = ∂f_i/∂y_j
    model.jac_u(t, y) -> list of rows, n × m
    model.project(y) -> list                           # y with the algebraic configurations recomputed
    model.jac_project(y) -> list of rows, n × n        # ∂project/∂y (a wrap counts 1)
    model.step_rk4(y, u, h) -> list                    # one RK4 step, u held (it becomes the action)
    model.step_rk4(y, u, h, sensitivities=True) -> (y⁺, ∂y⁺/∂y rows, ∂y⁺/∂u rows)
    model.step_euler(...)                              # the same for one explicit Euler step

Values, limits and angles are class attributes: `CONFIGS`, `ACTIONS`, `PARAMS` (names, in order),
`PARAM_DEFAULTS` (name → default, only the parameters that have one), `PARAM_BOUNDS`,
`ACTION_BOUNDS` and `CONFIG_BOUNDS` ((lo, hi) per name, ±math.inf where unbounded; a periodic
configuration's range, which `project` wraps into, [lo, hi)) and `PERIODIC` (a bool per
configuration). The constructor raises TypeError naming the parameters that have neither a default
nor a value (an instance never computes with an unset parameter), and naming a parameter the model
does not have; ValueError for a parameter outside its limits (the rule of `dcml.language.values`,
which `dcml.numeric.compile`, `simulate` and the scenarios follow). Actions and configurations are
not checked here: `simulate` watches them.

Batched path on NumPy (imported only when called), for N states at once: `Y` has shape (..., n),
`U` shape (..., m) (default: the current action); leading dimensions broadcast. Results are
C-ordered arrays; a large batch is computed in blocks of states along the first axis (about 1 MB
of result each), so that the intermediate arrays stay in the processor's cache.

    model.rhs_batch(Y, U) -> (..., n)
    model.jac_batch(Y, U) -> (..., n, n)
    model.jac_u_batch(Y, U) -> (..., n, m)
    model.project_batch(Y, U) -> (..., n)
    model.jac_project_batch(Y, U) -> (..., n, n)
    model.step_rk4_batch(Y, U, h[, sensitivities=True]) -> (..., n) [, (..., n, n), (..., n, m)]
    model.step_euler_batch(Y, U, h[, sensitivities=True])

Arithmetic follows IEEE 754 in both paths, as in the C, C++ and Java code: a division by zero,
a logarithm of zero or an overflow gives inf or NaN with NumPy's RuntimeWarning (where `math`
raises, the scalar methods compute that state through the batched path), never an exception.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from typing import ClassVar

from .backend import Backend
from .doc_text import one_line, python_docstring, python_line
from .emitter import Generation, Unit, indent
from .kernels import KERNELS, STEPS, KernelSpec, Layout
from .naming import PYTHON_KEYWORDS, identifier, python_reserved
from .step_print import Arrays, linear, scaled
from .steps import IDENTITY, NEXT, NEXT_DU, NEXT_DY, STATE_IN, Call, Shape

NAME = "python"
_USED = frozenset(
    ["math", "np", "self", "t", "y", "u", "p", "Y", "U", "out", "shape", "_blocks", "_ieee", "_parameters"]
)
# Special names (`__all__`, `__builtins__`, `__class__`, …) too: as a class they break the module.
MODEL_RESERVED = python_reserved(PYTHON_KEYWORDS | _USED)
_SCOPE = MODEL_RESERVED


@dataclass(frozen=True)
class _Methods:
    """A kernel as two methods: the scalar one on lists (`signature`) and the batched one on NumPy
    arrays (`batch`), with their docstrings."""

    signature: str
    doc: str
    batch: str
    batch_doc: str


class PythonBackend(Backend[_Methods]):
    name = NAME
    dialect = "python"
    model_reserved = MODEL_RESERVED
    kernels: ClassVar[dict[str, _Methods]] = {
        "rhs": _Methods(
            "rhs(self, t, y)",
            "dy/dt = f(y, u; p) (solve_ivp's fun).",
            "rhs_batch",
            "dy/dt for states Y (..., n) and actions U (..., m): (..., n).",
        ),
        "jac_x": _Methods(
            "jac(self, t, y)",
            "df/dy as n rows of n (solve_ivp's jac).",
            "jac_batch",
            "df/dy for states Y (..., n) and actions U (..., m): (..., n, n).",
        ),
        "jac_u": _Methods(
            "jac_u(self, t, y)",
            "df/du as n rows of m.",
            "jac_u_batch",
            "df/du for states Y (..., n) and actions U (..., m): (..., n, m).",
        ),
        "project": _Methods(
            "project(self, y)",
            "y with its algebraic configurations recomputed from the differential ones.",
            "project_batch",
            "Y with its algebraic configurations recomputed: (..., n).",
        ),
        "jac_project": _Methods(
            "jac_project(self, y)",
            "d project(y)/dy as n rows of n (identity rows where project leaves y alone; a wrap counts 1).",
            "jac_project_batch",
            "d project(Y)/dY for states Y (..., n): (..., n, n).",
        ),
    }
    steps: ClassVar[dict[str, str]] = {spec.name: spec.meaning for spec in STEPS}

    def emit(self, units: list[Unit], ctx: Generation) -> dict[str, str]:
        module, out = module_head(
            units,
            ctx,
            MODEL_RESERVED,
            "Motion models generated by DCML{origin}.",
            [
                "Each class is one model: rhs/jac/jac_u/project on lists (scalar, `math`), and rhs_batch/",
                "jac_batch/jac_u_batch/project_batch on NumPy arrays of shape (..., n) and (..., m).",
            ],
            ["import math"],
        )
        for unit in units:
            out += ["", "", *_class(unit, self._methods(unit))]
        out += ["", "", *PARAMETERS_HELPER, "", "", *_IEEE, "", "", *_BLOCKS, "", "", *_STEP_HELPERS]
        return {f"{module}.py": "\n".join(out) + "\n"}

    def _methods(self, unit: Unit) -> list[str]:
        """Every kernel's scalar method, then every kernel's batched one."""
        scalar = [_scalar(unit, spec, methods, code) for spec, methods, code in self.printed(unit, unit.access())]
        batch = [_batch(unit, spec, self.kernels[spec.name]) for spec in KERNELS]
        steps = [
            _step(unit, spec.name, meaning, program, b) for spec, meaning, program in self.stepped(unit) for b in (0, 1)
        ]
        return [line for block in scalar + batch + steps for line in block]


def module_head(
    units: list[Unit], ctx: Generation, reserved, title: str, summary: list[str], imports: list[str]
) -> tuple[str, list[str]]:
    """A generated module's name and first lines: the marker, its docstring (`title` with
    `{origin}`, then `summary`), `imports`, and `__all__` (the models' classes)."""
    origin = f" from {one_line(ctx.source)}" if ctx.source else ""
    lines = [
        python_line(ctx.header),
        *python_docstring([title.format(origin=origin), "", *summary]),
        "",
        *imports,
        "",
        f"__all__ = [{', '.join(repr(u.ident) for u in units)}]",
    ]
    return identifier(ctx.stem(units), reserved), lines


def _class(unit: Unit, methods: list[str]) -> list[str]:
    s = unit.system
    n, m, k = unit.n, unit.m, len(s.params)
    body = python_docstring(unit.describe())
    body += [
        "",
        f"configurations = {tuple_literal(s.configs)}",
        f"actions = {tuple_literal(s.actions)}",
        f"parameters = {tuple_literal(s.params)}",
        f"algebraic = {tuple_literal(s.algebraic, repr)}",
        f"dimension = {n}",
        "CONFIGS = configurations",
        "ACTIONS = actions",
        "PARAMS = parameters",
        "PARAM_DEFAULTS = {"
        + ", ".join(f"{p!r}: {float_literal(v)}" for p, v in zip(s.params, unit.defaults, strict=True) if v is not None)
        + "}",
        f"PARAM_BOUNDS = {tuple_literal(unit.param_bounds, bounds_literal)}",
        f"ACTION_BOUNDS = {tuple_literal(unit.action_bounds, bounds_literal)}",
        f"CONFIG_BOUNDS = {tuple_literal(unit.config_bounds, bounds_literal)}",
        f"PERIODIC = {tuple_literal(unit.periodic)}",
        "",
        "def __init__(self, parameters=None, action=None, **values):",
        '    """Parameters as a sequence in PARAM order, or by name with PARAM_DEFAULTS filling the',
        '    others (TypeError names any that has neither); actions in ACTION order (default zeros)."""',
        f"    self._u = (0.0,) * {m}",
        "    self.set_parameters(_parameters(type(self), parameters, values))",
        "    if action is not None:",
        "        self.set_action(action)",
        "",
        "def set_parameters(self, parameters):",
        '    """Parameters p in PARAM order (ValueError on a wrong length)."""',
        "    p = tuple(float(v) for v in parameters)",
        f"    if len(p) != {k}:",
        f'        raise ValueError("Parameters must have size {k}.")',
        "    self._p = p",
        "",
        "def set_action(self, action):",
        '    """Actions u in ACTION order (ValueError on a wrong length)."""',
        "    u = tuple(float(v) for v in action)",
        f"    if len(u) != {m}:",
        f'        raise ValueError("Actions must have size {m}.")',
        "    self._u = u",
        "",
    ]
    body += methods
    while body and not body[-1]:
        body.pop()
    return [f"class {unit.ident}:", *indent(body)]


def _scalar(unit: Unit, spec: KernelSpec, methods: _Methods, code) -> list[str]:
    """The scalar method on `math`: lists in, lists out."""
    s = unit.system
    needs_y = spec.layout is Layout.STATE or any(c in code.uses for c in s.configs)
    doc = methods.doc + _wraps(unit, spec)
    lines = [f"def {methods.signature}:", f'    """{doc}"""', *(indent(_as_list()) if needs_y else [])]
    work = _scalar_reads(unit)(code.uses) + [f"{t} = {e}" for t, e in code.temporaries] + _returns(unit, spec, code)
    # math raises where IEEE arithmetic gives inf or NaN: such a state takes the batched path,
    # so every path (and every target) gives the same values.
    lines += indent(
        ["try:", *indent(work), "except (ArithmeticError, ValueError):", f"    return _ieee(self.{methods.batch}, y)"]
    )
    return [*lines, ""]


def _returns(unit: Unit, spec: KernelSpec, code) -> list[str]:
    outs = code.outputs
    if spec.layout is Layout.VECTOR:
        return [f"return [{', '.join(outs)}]"]
    if spec.layout is Layout.STATE:  # a copy of y with the algebraic entries replaced
        return ["y = list(y)", *(f"y[{code.indices[i]}] = {e}" for i, e in enumerate(outs)), "return y"]
    cols = code.cols
    rows = [f"[{', '.join(outs[r * cols : (r + 1) * cols])}]" for r in range(unit.n)]
    return ["return [", *(f"    {row}," for row in rows), "]"]


def _wraps(unit: Unit, spec: KernelSpec) -> str:
    """The projection's documentation, where a configuration is periodic."""
    if spec.name != "project" or not any(unit.periodic):
        return ""
    return " Periodic configurations are wrapped into CONFIG_BOUNDS, [lo, hi)."


def float_literal(value: float) -> str:
    """`value` as Python source that reads back as the same double (`math.inf` for infinity)."""
    from ..symbolic.printing import double

    if value in (math.inf, -math.inf):
        return "math.inf" if value > 0 else "-math.inf"
    return double(value)


def bounds_literal(bounds: tuple[float, float]) -> str:
    """A (low, high) pair as a Python tuple literal."""
    return f"({float_literal(bounds[0])}, {float_literal(bounds[1])})"


def _as_list() -> list[str]:
    return [
        "if y.__class__ is not list:",
        '    y = y.tolist() if hasattr(y, "tolist") else list(y)',
    ]


def _scalar_reads(unit: Unit):
    s = unit.system
    names = unit.names
    values = dict(unit.constants)

    def reads(uses: frozenset[str]) -> list[str]:
        out = []
        if any(c in uses for c in s.configs):
            out.append(f"{_targets([names[c] for c in s.configs])} = y")
        if s.params and any(p in uses for p in s.params):
            out.append(f"{_targets([names[p] for p in s.params])} = self._p")
        if any(a in uses for a in s.actions):
            out.append(f"{_targets([names[a] for a in s.actions])} = self._u")
        out += [f"{names[c]} = {values[names[c]]}" for c, _ in s.constants if c in uses]
        return out

    return reads


def _batch(unit: Unit, spec: KernelSpec, methods: _Methods) -> list[str]:
    """The public batched method (checks, broadcasting, the result array) and the private method
    that fills the result for one block of states."""
    s = unit.system
    names = unit.names
    n, m = unit.n, unit.m
    method, doc = methods.batch, methods.batch_doc + _wraps(unit, spec)
    code = unit.code(spec.name, unit.access(), dialect="numpy")
    shape = {Layout.VECTOR: (n,), Layout.MATRIX: (n, code.cols), Layout.STATE: None}[spec.layout]
    values = dict(unit.constants)
    block = f"_{method[: -len('_batch')]}_block"
    if shape is None:
        allocate = "out = np.array(np.broadcast_to(Y, shape + Y.shape[-1:]))"
        targets = [(f"out[..., {code.indices[i]}]", i) for i in range(len(code.outputs))]
        size = n
    else:
        fill = "zeros" if any(not nz for nz in code.nonzero) else "empty"
        allocate = f"out = np.{fill}(shape + {shape!r})"
        cols = shape[1] if len(shape) == 2 else None
        targets = [
            (f"out[..., {f'{i // cols}, {i % cols}' if cols else i}]", i) for i, nz in enumerate(code.nonzero) if nz
        ]
        size = shape[0] * (shape[1] if len(shape) == 2 else 1)
    outputs = [(_store(target, code.outputs[i], code.operations[i]), i) for target, i in targets]
    public = [
        f"def {method}(self, Y, U=None):",
        f'    """{doc}"""',
        "    import numpy as np",
        "",
        "    Y = np.asarray(Y, dtype=float)",
        "    U = np.asarray(self._u if U is None else U, dtype=float)",
        f"    if Y.shape[-1:] != ({n},) or U.shape[-1:] != ({m},):",
        f'        raise ValueError("states must have shape (..., {n}) and actions (..., {m})")',
        "    shape = np.broadcast_shapes(Y.shape[:-1], U.shape[:-1])",
        f"    {allocate}",
        f"    _blocks(self.{block}, Y, U, out, len(shape), {_block_rows(size)})",
        "    return out",
        "",
    ]
    body = [f"{names[c]} = Y[..., {i}]" for i, c in enumerate(s.configs) if c in code.uses]
    body += [f"{names[a]} = U[..., {i}]" for i, a in enumerate(s.actions) if a in code.uses]
    if s.params and any(p in code.uses for p in s.params):
        # NumPy scalars, not floats: an expression of parameters alone (1/k) follows NumPy's rules too.
        body.append(f"{_targets([names[p] for p in s.params])} = np.array(self._p)")
    body += [f"{names[c]} = {values[names[c]]}" for c, _ in s.constants if c in code.uses]
    body += _early_and_freed(code, outputs)
    if not outputs:
        body.append("pass")
    private = [f"def {block}(self, Y, U, out):", *(["    import numpy as np", ""] if "np." in "\n".join(body) else [])]
    return [*public, *private, *indent(body), ""]


#: Doubles of result per block: about 1 MB, so that a block's arrays stay in the processor's cache.
_BLOCK_DOUBLES = 2**17


def _block_rows(size: int) -> int:
    """States per block for a result of `size` doubles per state: a power of two in [1024, 16384]."""
    rows = 1024
    while rows < 16384 and 2 * rows * size <= _BLOCK_DOUBLES:
        rows *= 2
    return rows


_IEEE = [
    "def _ieee(batch, y):",
    '    """A state where `math` raises (a division by zero, a logarithm of zero, an overflow): the',
    "    values of the batched path for it, inf or NaN with NumPy's RuntimeWarning, as the C, C++ and",
    '    Java code gives (a wrong-length state gets the batched path\'s ValueError)."""',
    "    return batch([float(v) for v in y]).tolist()",
]

#: The generated classes' `_parameters` helper (defaults, names, limits), shared with the CasADi target.
PARAMETERS_HELPER = [
    "def _parameters(cls, parameters, values):",
    '    """The parameter values of a new instance of `cls`: the sequence `parameters`, or `values` by',
    '    name with the defaults filling the others (TypeError names the missing and the unknown ones)."""',
    "    if parameters is not None:",
    "        if values:",
    '            raise TypeError(f"{cls.__name__}() takes the parameters as a sequence or by name, not both")',
    "        return _within(cls, [float(v) for v in parameters])",
    "    unknown = [name for name in values if name not in cls.PARAMS]",
    "    if unknown:",
    "        raise TypeError(f\"{cls.__name__}() has no parameter {', '.join(map(repr, unknown))}\")",
    "    given = {**cls.PARAM_DEFAULTS, **values}",
    "    missing = [name for name in cls.PARAMS if name not in given]",
    "    if missing:",
    '        names = ", ".join(map(repr, missing))',
    "        raise TypeError(",
    '            f"{cls.__name__}() needs a value for {names}: "',
    '            + ("it has no default" if len(missing) == 1 else "they have no default")',
    "        )",
    "    return _within(cls, [given[name] for name in cls.PARAMS])",
    "",
    "",
    "def _within(cls, parameters):",
    '    """`parameters` (PARAM order), each inside PARAM_BOUNDS (closed at both ends; ValueError names',
    '    the first outside, in the words of dcml.language.values)."""',
    "    for name, value, (lo, hi) in zip(cls.PARAMS, parameters, cls.PARAM_BOUNDS):",
    "        if not lo <= value <= hi and (lo, hi) != (-math.inf, math.inf):  # NaN is outside any limit",
    "            shown = str(int(value)) if math.isfinite(value) and value == int(value) else repr(float(value))",
    "            ends = [str(int(v)) if math.isfinite(v) and v == int(v) else repr(float(v)) for v in (lo, hi)]",
    "            raise ValueError(",
    '                f"{cls.__name__}(): {shown} is outside the limits [{ends[0]}, {ends[1]}] of `{name}`;"',
    '                " give a value inside them (or change the limits in the model)"',
    "            )",
    "    return parameters",
]

_BLOCKS = [
    "def _blocks(block, Y, U, out, lead, rows):",
    '    """Run `block(Y, U, out)` on slices of `rows` states along the first axis (operands that',
    "    broadcast along it are passed whole): the arrays of a slice stay in the processor's cache,",
    '    which makes large batches about twice as fast as one pass over all states."""',
    "    if lead == 0 or out.shape[0] <= rows:",
    "        block(Y, U, out)",
    "        return",
    "    split_y = Y.ndim - 1 == lead and Y.shape[0] != 1",
    "    split_u = U.ndim - 1 == lead and U.shape[0] != 1",
    "    for i in range(0, out.shape[0], rows):",
    "        j = i + rows",
    "        block(Y[i:j] if split_y else Y, U[i:j] if split_u else U, out[i:j])",
]


#: How a step calls the kernels: the scalar methods on lists, the batched ones on arrays.
_CALLS = (
    {"rhs": "self.rhs(0.0, {at})", "jac_x": "self.jac(0.0, {at})", "jac_u": "self.jac_u(0.0, {at})"}
    | {"jac_project": "self.jac_project({at})", "project": "self.project({at})"},
    {
        k: f"self.{k.replace('jac_x', 'jac')}_batch({{at}}, U)"
        for k in ("rhs", "jac_x", "jac_u", "jac_project", "project")
    },
)


def _vector_combination(base: str | None, scale: str, groups: list[tuple[str | None, list[str]]]) -> str:
    """base + scale * (c1 * (t + ...) + ...) over lists, element by element, as one comprehension
    summed in `_comb`'s order (each group left to right, scaled unless 1, the groups left to right),
    so the bits are the same."""
    names = [name for _, group in groups for name in group]
    items = [f"_t{k}" for k in range(len(names))]
    parts, k = [], 0
    for c, group in groups:
        inner = " + ".join(items[k : k + len(group)])
        k += len(group)
        if len(group) > 1:
            inner = f"({inner})"
        parts.append(inner if c is None else f"{c} * {inner}")
    value = f"{scale} * ({' + '.join(parts)})"
    if base is None:
        loop = f"{items[0]} in {names[0]}" if len(names) == 1 else f"{', '.join(items)} in zip({', '.join(names)})"
        return f"[{value} for {loop}]"
    return f"[_b + {value} for _b, {', '.join(items)} in zip({base}, {', '.join(names)})]"


def _step(unit: Unit, name: str, meaning: str, program, batch: int) -> list[str]:
    """A step as a method: the program of its stages (`dcml.codegen.steps`), on lists through the
    scalar kernels (`batch` 0) or on NumPy arrays through the batched ones (1)."""
    n = unit.n
    state = "Y" if batch else "y"
    calls = _CALLS[batch]

    def var(v: str) -> str:
        return state if v == STATE_IN else v

    def call(op: Call) -> str:
        return calls[op.kernel].format(at=var(op.at))

    def combine(base: str | None, terms: tuple[tuple[str, Fraction], ...], shape: Shape) -> str:
        if batch:
            return linear("I" if base == IDENTITY else base and var(base), terms)
        scale, groups = scaled(terms)
        if shape is Shape.VECTOR and base != IDENTITY:  # one comprehension: no call per stage
            return _vector_combination(base and var(base), scale, groups)
        pairs = ", ".join(f"({c or '1.0'}, ({', '.join(names)},))" for c, names in groups)
        start = f"_eye({n})" if base == IDENTITY else base and var(base)
        return f"_comb({start}, {scale}, ({pairs},))"

    def product(left: str, right: str) -> str:
        return f"({left} @ {right})" if batch else f"_matmul({left}, {right})"

    arrays = Arrays(
        combine,
        product,
        call,
        lambda v: calls["project"].format(at=v),
        lambda block: ["if sensitivities:", *indent(block)],
    )
    body = arrays.body(program)
    if not batch:
        # a plus term is written `plus + product`: on lists that is concatenation, so it is a call
        body = [_list_plus(line) for line in body]
    title = meaning[0].upper() + meaning[1:]
    results = f"return ({NEXT}, {NEXT_DY}, {NEXT_DU}) if sensitivities else {NEXT}"
    if batch:
        head = [
            f"def {name}_batch(self, Y, U, h, sensitivities=False):",
            f'    """{title} of length h for states Y (..., n) and actions U (..., m), held over the',
            "    step: Y⁺ (..., n), and with `sensitivities` (Y⁺, dY⁺/dY (..., n, n), dY⁺/dU (..., n, m)),",
            '    exact through the stages (a wrap of a periodic configuration counts as the identity)."""',
            "    import numpy as np",
            "",
            "    Y = np.asarray(Y, dtype=float)",
            "    U = np.asarray(U, dtype=float)",
            *(
                [f"    I = np.eye({n})"]
                if any(getattr(op, "base", None) == IDENTITY for op in program.operations)
                else []
            ),
        ]
    else:
        head = [
            f"def {name}(self, y, u, h, sensitivities=False):",
            f'    """{title} of length h from y with the action set to u (held over the step): y⁺,',
            "    and with `sensitivities` (y⁺, dy⁺/dy as n rows of n, dy⁺/du as n rows of m), exact through the stages",
            '    (a wrap of a periodic configuration counts as the identity)."""',
            "    self.set_action(u)",
        ]
    return [*head, *indent(body), f"    {results}", ""]


def _list_plus(line: str) -> str:
    """`out = plus + _matmul(a, b)` on lists: `_matmul(a, b, plus)`."""
    target, _, value = line.partition(" = ")
    plus, sep, rest = value.partition(" + _matmul(")
    if not sep:
        return line
    return f"{target} = _matmul({rest[:-1]}, {plus})"


_STEP_HELPERS = [
    "def _eye(n):",
    "    return [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]",
    "",
    "",
    "def _comb(base, h, groups):",
    '    """base + h * (c1 * (t + ...) + c2 * (t + ...) + ...) over lists, or lists of rows (base None:',
    "    zero), in the order of the C, C++ and Java steps: each group summed left to right, scaled by",
    '    its coefficient (unless 1), the groups summed left to right."""',
    "    first = groups[0][1][0]",
    "    if first and isinstance(first[0], list):",
    "        rows = range(len(first))",
    "        return [",
    "            _comb(None if base is None else base[i], h, [(c, [t[i] for t in ts]) for c, ts in groups])",
    "            for i in rows",
    "        ]",
    "    s = None  # whole lists at a time, each element summed in the same order as one at a time",
    "    for c, ts in groups:",
    "        g = ts[0]",
    "        for t in ts[1:]:",
    "            g = [a + b for a, b in zip(g, t)]",
    "        if c != 1.0:",
    "            g = [c * a for a in g]",
    "        s = g if s is None else [a + b for a, b in zip(s, g)]",
    "    if base is None:",
    "        return [h * a for a in s]",
    "    return [b + h * a for b, a in zip(base, s)]",
    "",
    "",
    "def _matmul(a, b, plus=None):",
    '    """a @ b (+ plus) over lists of rows, accumulated in the order of the other targets."""',
    "    out = []",
    "    for i, row in enumerate(a):",
    "        line = []",
    "        for j in range(len(b[0]) if b else 0):",
    "            s = 0.0 if plus is None else plus[i][j]",
    "            for k, x in enumerate(row):",
    "                s += x * b[k][j]",
    "            line.append(s)",
    "        out.append(line)",
    "    return out",
]


_UFUNCS = {"add": "np.add", "sub": "np.subtract", "mul": "np.multiply", "div": "np.divide", "neg": "np.negative"}


def _store(target: str, expr: str, operation) -> str:
    """The statement that computes an output into its place: its last operation writes there
    (`np.multiply(a, b, out=...)`), which saves an array and a copy."""
    if operation is None:
        return f"{target} = {expr}"
    op, operands = operation
    return f"{_UFUNCS[op]}({', '.join(operands)}, out={target})"


def _early_and_freed(code, outputs: list[tuple[str, int]]) -> list[str]:
    """Array statements ordered so that each output (statement, output slot) is stored as soon as
    the temporaries it reads exist and each temporary array is released after its last use: fewer
    live arrays stay in cache and NumPy can reuse their memory (about 25% faster on BART at
    N = 10^5). What reads what comes from the operation graph (`Code.temporary_reads`,
    `Code.output_reads`), by temporaries' positions."""
    names = [name for name, _ in code.temporaries]
    steps: list[tuple[str, frozenset[int]]] = []  # (statement, temporaries it reads)
    pending = sorted(outputs, key=lambda o: max(code.output_reads[o[1]], default=-1))
    k = 0
    for i in range(-1, len(names)):
        if i >= 0:
            steps.append((f"{names[i]} = {code.temporaries[i][1]}", code.temporary_reads[i]))
        while k < len(pending) and max(code.output_reads[pending[k][1]], default=-1) <= i:
            steps.append((pending[k][0], code.output_reads[pending[k][1]]))
            k += 1
    last = {t: j for j, (_, used) in enumerate(steps) for t in used}
    out: list[str] = []
    for j, (statement, _) in enumerate(steps):
        out.append(statement)
        dead = sorted(t for t, at in last.items() if at == j)
        if dead:
            out.append(f"del {', '.join(names[t] for t in dead)}")
    return out


def _targets(names: list[str]) -> str:
    return names[0] + "," if len(names) == 1 else ", ".join(names)


def tuple_literal(items, fmt=repr) -> str:
    """`items` as a Python tuple literal, each written by `fmt` (a one-item tuple keeps its comma)."""
    inner = ", ".join(fmt(x) for x in items)
    return f"({inner},)" if len(items) == 1 else f"({inner})"


BACKEND = PythonBackend()


def fixed_step(step: str, name: str) -> str:
    """Registered step `step` (`kernels.STEPS`) as the source of a Python function
    `name(rate, t, y, h)` on NumPy vectors for a caller whose rates vary along the step (actions of
    time and state, as `simulate`'s NumPy RK4): `rate(t, z)` gives (f, the actions); returns (y⁺,
    the actions at the step's start), the stages in the order every generated step has, without
    sensitivities or a projection."""
    from .step_print import stage_time
    from .steps import fixed

    spec = next(s for s in STEPS if s.name == step)
    operations, offsets = fixed(spec)
    body = []
    for op in operations:
        if isinstance(op, Call):
            body.append(f"{op.out}, {'u' if op.out == 'k1' else '_'} = rate({stage_time(offsets[op.out])}, {op.at})")
        else:
            body.append(f"{op.out} = {linear(op.base, op.terms)}")
    return "\n".join([f"def {name}(rate, t, y, h):", *indent(body), f"    return {NEXT}, u", ""])
