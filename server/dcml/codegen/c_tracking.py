"""The c target's tracking adapter (`dcml generate --target c --with tracking --scenario S.toml`):
`<stem>_tracking.h` and `<stem>_tracking.c`, a tracking law (`law_table.LawTable`) as fixed-size
tables and the function a control loop calls, for the law's model M (its C prefix):

    enum { M_TRACK_N = N, M_TRACK_NX = n, M_TRACK_NU = m };
    extern const double M_TRACK_T0, M_TRACK_DT;                  // the reference's start and step [s]
    extern const double M_TRACK_X_REF[], M_TRACK_U_REF[];        // (N + 1) x n and N x m, row-major
    extern const double M_TRACK_GAINS[];                         // N x m x n, row-major
    extern const double M_TRACK_PERIOD[], M_TRACK_U_LO[], M_TRACK_U_HI[];
    long M_track_step_at(double t);                               // the step of time t, in [0, N]
    void M_track_at_step(long k, const double *x, double *u);     // u = the law at step k, state x
    void M_track(double t, const double *x, double *u);           // the same at time t

`x` holds every configuration in CONFIG order (the algebraic ones' gains are zero), `u` receives
every action in ACTION order, within the actions' limits. Clean under -std=c99 -Wall -Wextra -Werror
-pedantic; links with -lm only; needs nothing else (not even the model's own C).
"""

from __future__ import annotations

from .doc_text import c_block, c_line
from .emitter import Generation, Unit
from .law_table import STEP_SLACK, LawTable, describe, literals, rows, tables, unit_of
from .naming import C_KEYWORDS, identifier

ADAPTER = "tracking"
PER_LINE = 4


#: A C double literal that reads back as the value exactly (HUGE_VAL for an infinity).
literal = literals("NAN", "HUGE_VAL", "-HUGE_VAL")


def emit(units: list[Unit], ctx: Generation, tracking: LawTable) -> dict[str, str]:
    """{`<stem>_tracking.h`: text, `<stem>_tracking.c`: text} for the law's model among `units`."""
    unit = unit_of(units, tracking)
    stem = identifier(ctx.stem(units), C_KEYWORDS)
    M = unit.ident
    law = tracking
    guard = f"DCML_{stem.upper()}_TRACKING_H"
    doc = describe(
        law, order=f"{M}.h's", limits="u_lo, u_hi", call=f"{M}_track(t, x, u) takes k = {M}_track_step_at(t)"
    )
    header = [
        c_line(ctx.header),
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "#ifdef __cplusplus",
        'extern "C" {',
        "#endif",
        "",
        *c_block(doc),
        f"enum {{ {M}_TRACK_N = {law.steps}, {M}_TRACK_NX = {law.n}, {M}_TRACK_NU = {law.m} }};",
        "",
        f"extern const double {M}_TRACK_T0, {M}_TRACK_DT;",
        f"extern const double {M}_TRACK_X_REF[], {M}_TRACK_U_REF[], {M}_TRACK_GAINS[];",
        f"extern const double {M}_TRACK_PERIOD[], {M}_TRACK_U_LO[], {M}_TRACK_U_HI[];",
        "",
        f"/* The law's step at time t, in [0, {M}_TRACK_N] (0 before T0 and for NaN). */",
        f"long {M}_track_step_at(double t);",
        f"/* u = the law at step k (clamped into [0, {M}_TRACK_N]) for the state x. */",
        f"void {M}_track_at_step(long k, const double *x, double *u);",
        "/* u = the law at time t for the state x. */",
        f"void {M}_track(double t, const double *x, double *u);",
        "",
        "#ifdef __cplusplus",
        "}",
        "#endif",
        "",
        f"#endif /* {guard} */",
        "",
    ]

    def table(name: str, _size: str, values: tuple[float, ...]) -> list[str]:
        return [
            f"const double {M}_TRACK_{name}[{max(1, len(values))}] = {{",
            *rows(values or (0.0,), literal, PER_LINE, "    "),
            "};",
        ]

    source = [
        c_line(ctx.header),
        f'#include "{stem}_tracking.h"',
        "",
        "#include <math.h>",
        "",
        f"const double {M}_TRACK_T0 = {literal(law.t0)};",
        f"const double {M}_TRACK_DT = {literal(law.dt)};",
        *tables(law, table),
        "",
        "/* NumPy's float remainder: the divisor's sign (the wrap of the law's Python). */",
        f"static double {M}_track_remainder(double a, double b)",
        "{",
        "    double mod = fmod(a, b);",
        "    if (mod != 0.0) {",
        "        if ((b < 0.0) != (mod < 0.0)) mod += b;",
        "    } else {",
        "        mod = copysign(0.0, b);",
        "    }",
        "    return mod;",
        "}",
        "",
        f"long {M}_track_step_at(double t)",
        "{",
        f"    double s = (t - {M}_TRACK_T0) / {M}_TRACK_DT + {STEP_SLACK!r};",
        "    if (!(s >= 0.0)) return 0;",
        f"    if (s >= (double){M}_TRACK_N) return {M}_TRACK_N;",
        "    return (long)floor(s);",
        "}",
        "",
        f"void {M}_track_at_step(long k, const double *x, double *u)",
        "{",
        f"    long kx = k < 0 ? 0 : (k > {M}_TRACK_N ? {M}_TRACK_N : k);",
        f"    long ku = kx > {M}_TRACK_N - 1 ? {M}_TRACK_N - 1 : kx;",
        f"    const double *xr = {M}_TRACK_X_REF + kx * {M}_TRACK_NX;",
        f"    double e[{M}_TRACK_NX];",
        "    int i, a;",
        f"    for (i = 0; i < {M}_TRACK_NX; i++) {{",
        "        double d = x[i] - xr[i];",
        f"        double period = {M}_TRACK_PERIOD[i];",
        f"        if (period > 0.0) d = {M}_track_remainder(d + period / 2.0, period) - period / 2.0;",
        "        e[i] = d;",
        "    }",
        f"    for (a = 0; a < {M}_TRACK_NU; a++) {{",
        f"        const double *row = {M}_TRACK_GAINS + (ku * {M}_TRACK_NU + a) * {M}_TRACK_NX;",
        "        double acc = 0.0, v;",
        f"        for (i = 0; i < {M}_TRACK_NX; i++) acc += row[i] * e[i];",
        f"        v = {M}_TRACK_U_REF[ku * {M}_TRACK_NU + a] - acc;",
        f"        v = v < {M}_TRACK_U_LO[a] ? {M}_TRACK_U_LO[a] : v;",
        f"        u[a] = v > {M}_TRACK_U_HI[a] ? {M}_TRACK_U_HI[a] : v;",
        "    }",
        "}",
        "",
        f"void {M}_track(double t, const double *x, double *u)",
        "{",
        f"    {M}_track_at_step({M}_track_step_at(t), x, u);",
        "}",
        "",
    ]
    return {f"{stem}_tracking.h": "\n".join(header), f"{stem}_tracking.c": "\n".join(source)}
