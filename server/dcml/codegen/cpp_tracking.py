"""The cpp target's tracking adapter (`dcml generate --target cpp --with tracking --scenario S.toml`):
`<stem>_tracking.hpp`, header-only, a tracking law (`law_table.LawTable`) for the law's model M as
`dcml_tracking::M`, a struct of static members:

    N, NX, NU, T0, DT                            // steps, sizes, the reference's start and step [s]
    X_REF, U_REF, GAINS                          // std::array: (N + 1) x NX, N x NU, N x NU x NX, row-major
    PERIOD, U_LO, U_HI                           // per configuration / action
    long step_at(double t);                      // the step of time t, in [0, N]
    std::array<double, NU> at_step(long k, const State &x);   // the law at step k (any x[i] container)
    std::array<double, NU> track(double t, const State &x);   // the same at time t

The same arithmetic as the c target's (`c_tracking`) and the law's Python. C++17, clean under
-Wall -Wextra -Werror -pedantic; includes nothing of the model's own header.
"""

from __future__ import annotations

from .doc_text import c_block, c_line
from .emitter import Generation, Unit
from .law_table import STEP_SLACK, LawTable, describe, literals, rows, tables, unit_of
from .naming import CPP_KEYWORDS, identifier

ADAPTER = "tracking"
PER_LINE = 4


INFINITY = "std::numeric_limits<double>::infinity()"
literal = literals("std::numeric_limits<double>::quiet_NaN()", INFINITY, "-" + INFINITY)


def emit(units: list[Unit], ctx: Generation, tracking: LawTable) -> dict[str, str]:
    """{`<stem>_tracking.hpp`: text} for the law's model among `units`."""
    unit = unit_of(units, tracking)
    stem = identifier(ctx.stem(units), CPP_KEYWORDS)
    M = unit.ident
    law = tracking
    guard = f"DCML_{stem.upper()}_TRACKING_HPP"
    doc = describe(law, order="the model's", limits="U_LO, U_HI", call="track(t, x) takes k = step_at(t)")

    def table(name: str, size: str, values: tuple[float, ...]) -> list[str]:
        return [
            f"    static constexpr std::array<double, {size}> {name} = {{{{",
            *rows(values, literal, PER_LINE, "        "),
            "    }};",
        ]

    out = [
        c_line(ctx.header),
        f"#ifndef {guard}",
        f"#define {guard}",
        "",
        "#include <array>",
        "#include <cmath>",
        "#include <limits>",
        "",
        "namespace dcml_tracking {",
        "",
        *c_block(doc),
        f"struct {M} {{",
        f"    static constexpr long N = {law.steps};",
        f"    static constexpr int NX = {law.n};",
        f"    static constexpr int NU = {law.m};",
        f"    static constexpr double T0 = {literal(law.t0)};",
        f"    static constexpr double DT = {literal(law.dt)};",
        *tables(law, table),
        "",
        "    /* The law's step at time t, in [0, N] (0 before T0 and for NaN). */",
        "    static long step_at(double t) {",
        f"        const double s = (t - T0) / DT + {STEP_SLACK!r};",
        "        if (!(s >= 0.0)) return 0;",
        "        if (s >= static_cast<double>(N)) return N;",
        "        return static_cast<long>(std::floor(s));",
        "    }",
        "",
        "    /* The law at step k (clamped into [0, N]) for the state x (x[i], every configuration). */",
        "    template <class State>",
        "    static std::array<double, NU> at_step(long k, const State &x) {",
        "        const long kx = k < 0 ? 0 : (k > N ? N : k);",
        "        const long ku = kx > N - 1 ? N - 1 : kx;",
        "        std::array<double, NX> e{};",
        "        for (int i = 0; i < NX; i++) {",
        "            double d = x[i] - X_REF[kx * NX + i];",
        "            const double period = PERIOD[i];",
        "            if (period > 0.0) d = remainder_of(d + period / 2.0, period) - period / 2.0;",
        "            e[i] = d;",
        "        }",
        "        std::array<double, NU> u{};",
        "        for (int a = 0; a < NU; a++) {",
        "            double acc = 0.0;",
        "            for (int i = 0; i < NX; i++) acc += GAINS[(ku * NU + a) * NX + i] * e[i];",
        "            double v = U_REF[ku * NU + a] - acc;",
        "            v = v < U_LO[a] ? U_LO[a] : v;",
        "            u[a] = v > U_HI[a] ? U_HI[a] : v;",
        "        }",
        "        return u;",
        "    }",
        "",
        "    /* The law at time t for the state x. */",
        "    template <class State>",
        "    static std::array<double, NU> track(double t, const State &x) { return at_step(step_at(t), x); }",
        "",
        "  private:",
        "    /* NumPy's float remainder: the divisor's sign (the wrap of the law's Python). */",
        "    static double remainder_of(double a, double b) {",
        "        double mod = std::fmod(a, b);",
        "        if (mod != 0.0) {",
        "            if ((b < 0.0) != (mod < 0.0)) mod += b;",
        "        } else {",
        "            mod = std::copysign(0.0, b);",
        "        }",
        "        return mod;",
        "    }",
        "};",
        "",
        "}  // namespace dcml_tracking",
        "",
        f"#endif  // {guard}",
        "",
    ]
    return {f"{stem}_tracking.hpp": "\n".join(out)}
