"""The python target's tracking adapter (`dcml generate --target python --with tracking --scenario S.toml`):
`<stem>_tracking.py`, a tracking law (`law_table.LawTable`) as tuples and the functions a control
loop calls, on `math` only (no NumPy, no import of the model's module):

    N, NX, NU, T0, DT, X_REF, U_REF, GAINS, PERIOD, U_LO, U_HI   # flat tuples, row-major
    step_at(t) -> int              # the step of time t, in [0, N]
    track_step(k, x) -> list       # the law at step k for the state x (every configuration)
    track(t, x) -> list            # the same at time t

The same arithmetic as the c target's (`c_tracking`) and the law's NumPy (`dcml.control.law`).
"""

from __future__ import annotations

from .doc_text import python_docstring, python_line
from .emitter import Generation, Unit
from .law_table import STEP_SLACK, LawTable, describe, literals, rows, tables, unit_of
from .naming import PYTHON_KEYWORDS, identifier

ADAPTER = "tracking"
PER_LINE = 4


literal = literals('float("nan")', 'float("inf")', 'float("-inf")')


def emit(units: list[Unit], ctx: Generation, tracking: LawTable) -> dict[str, str]:
    """{`<stem>_tracking.py`: text} for the law's model among `units`."""
    unit_of(units, tracking)
    stem = identifier(ctx.stem(units), PYTHON_KEYWORDS)
    law = tracking
    doc = describe(
        law,
        order="the model's CONFIGS",
        limits="U_LO, U_HI",
        call="track(t, x) takes k = step_at(t)",
        indent="    ",
        spaced=True,
    )

    def table(name: str, _size: str, values: tuple[float, ...]) -> list[str]:
        return [f"{name} = (", *rows(values, literal, PER_LINE, "    "), ")"]

    out = [
        python_line(ctx.header),
        *python_docstring(doc),
        "",
        "import math",
        "",
        f"MODEL = {law.model_name!r}",
        f"CONFIGS = {tuple(law.config_names)!r}",
        f"ACTIONS = {tuple(law.action_names)!r}",
        f"N = {law.steps}",
        f"NX = {law.n}",
        f"NU = {law.m}",
        f"T0 = {literal(law.t0)}",
        f"DT = {literal(law.dt)}",
        *tables(law, table),
        "",
        "",
        "def _remainder(a, b):",
        '    """NumPy\'s float remainder: the divisor\'s sign."""',
        "    mod = math.fmod(a, b)",
        "    if mod != 0.0:",
        "        if (b < 0.0) != (mod < 0.0):",
        "            mod += b",
        "    else:",
        "        mod = math.copysign(0.0, b)",
        "    return mod",
        "",
        "",
        "def step_at(t):",
        '    """The law\'s step at time t, in [0, N] (0 before T0 and for NaN)."""',
        f"    s = (t - T0) / DT + {STEP_SLACK!r}",
        "    if not s >= 0.0:",
        "        return 0",
        "    if s >= N:",
        "        return N",
        "    return math.floor(s)",
        "",
        "",
        "def track_step(k, x):",
        '    """The law\'s actions (a list, ACTIONS order) at step k (clamped into [0, N]) for the state x."""',
        "    kx = 0 if k < 0 else (N if k > N else k)",
        "    ku = N - 1 if kx > N - 1 else kx",
        "    e = []",
        "    for i in range(NX):",
        "        d = x[i] - X_REF[kx * NX + i]",
        "        period = PERIOD[i]",
        "        if period > 0.0:",
        "            d = _remainder(d + period / 2.0, period) - period / 2.0",
        "        e.append(d)",
        "    u = []",
        "    for a in range(NU):",
        "        base = (ku * NU + a) * NX",
        "        acc = 0.0",
        "        for i in range(NX):",
        "            acc += GAINS[base + i] * e[i]",
        "        v = U_REF[ku * NU + a] - acc",
        "        v = U_LO[a] if v < U_LO[a] else v",
        "        u.append(U_HI[a] if v > U_HI[a] else v)",
        "    return u",
        "",
        "",
        "def track(t, x):",
        '    """The law\'s actions at time t for the state x."""',
        "    return track_step(step_at(t), x)",
        "",
    ]
    return {f"{stem}_tracking.py": "\n".join(out)}
