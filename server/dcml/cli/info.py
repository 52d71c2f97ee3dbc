"""`dcml info FILE`: dimensions, declarations (with defaults, limits and angles), equation structure
and a one-line control summary (`dcml analyze` says more) of each model, as text or
(`--format json`) as data."""

from __future__ import annotations

import argparse
import io
import json
import math

from ..extras import missing_extra
from ..language import Analyzer, Model
from ..language.syntax import Decl
from .input_files import UsageError, read
from .report import FileReport, write
from .streams import require_stdout, say, write_out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", metavar="FILE", help="a .dcml file, or - for stdin")
    parser.add_argument("--model", help="only this model")
    parser.add_argument("--format", choices=("text", "json"), default="text", help="output format (default: text)")


def _number(value: float | None) -> str:
    return "?" if value is None else f"{value:.6g}"


def _values(decl: Decl) -> str:
    """` = 2.5 periodic in [0, 6.28319)`: what a declaration says of its value, folded."""
    out = ""
    if decl.default is not None:
        out += f" = {_number(decl.default_value)}"
    if decl.periodic:
        out += " periodic"
    bounds = decl.bounds
    if bounds is not None:
        close = ")" if bounds.upper_open else "]"
        out += f" in [{_number(bounds.lower_value)}, {_number(bounds.upper_value)}{close}"
    elif decl.periodic:
        out += " in [-3.14159, 3.14159)"
    return out


def describe(model: Model) -> str:
    lines = [f"model {model.name}" + (f" (package {model.package})" if model.package else "")]
    if model.doc:
        lines.append("  " + model.doc.splitlines()[0])
    configs = model.configs
    counts = (
        (len(configs), "configuration"),
        (len(model.actions), "action"),
        (len(model.params), "parameter"),
        (len(model.constants), "constant"),
        (len(model.variables), "variable"),
    )
    lines.append("  dimensions: " + ", ".join(f"{n} {noun}{'' if n == 1 else 's'}" for n, noun in counts))
    for i, c in enumerate(configs):
        eq = model.equation_for.get(c.name)
        how = "algebraic" if model.is_algebraic(c.name) else "differential" if eq else "no equation"
        lines.append(f"  y[{i}] = {c.name}{_values(c)}: {how}")
    for label, decls in (("actions", model.actions), ("parameters", model.params)):
        if decls:
            lines.append(f"  {label}: " + ", ".join(f"{d.name}[{i}]{_values(d)}" for i, d in enumerate(decls)))
    if model.constants:
        lines.append("  constants: " + ", ".join(f"{d.name} = {d.value_text}" for d in model.constants))
    if model.order:
        lines.append("  evaluation order: " + ", ".join(eq.label for eq in model.order))
    return "\n".join(lines)


#: How long `dcml info` lets the control analysis of one model run (it stays a quick look).
SUMMARY_DEADLINE = 1.0
#: The one line a core-only install prints instead of the summaries.
NO_SYMPY = missing_extra("the control summary", "analysis")


def control_summary(model: Model) -> str | None:
    """The analysis summary ("nonholonomic · controllable · rank 2 → 3 at depth 1"), None without
    SymPy. A model that cannot be lowered says why."""
    try:
        from ..analysis import AnalysisError, analyze_control
        from ..symbolic import SymbolicError
    except ImportError:
        return None
    try:
        return analyze_control(model, deadline=SUMMARY_DEADLINE).summary
    except (SymbolicError, AnalysisError) as e:
        return f"not analysed: {e}"


def _bound(value: float) -> float | None:
    """A limit for JSON, which has no infinity: null where unbounded."""
    return None if math.isinf(value) else value


def as_data(model: Model) -> dict:
    """One model for `--format json` (the schema is in the README)."""
    configs = []
    for i, (c, (lo, hi)) in enumerate(zip(model.configs, model.config_bounds, strict=True)):
        eq = model.equation_for.get(c.name)
        kind = "algebraic" if model.is_algebraic(c.name) else "differential" if eq else "none"
        configs.append(
            {"name": c.name, "index": i, "kind": kind, "bounds": [_bound(lo), _bound(hi)], "periodic": c.periodic}
        )
    actions = [
        {"name": a.name, "index": i, "bounds": [_bound(lo), _bound(hi)]}
        for i, (a, (lo, hi)) in enumerate(zip(model.actions, model.action_bounds, strict=True))
    ]
    params = []
    for i, p in enumerate(model.params):
        lo, hi = p.range or (-math.inf, math.inf)
        params.append({"name": p.name, "index": i, "default": p.default_value, "bounds": [_bound(lo), _bound(hi)]})
    return {
        "name": model.name,
        "package": model.package,
        "configs": configs,
        "actions": actions,
        "params": params,
        "constants": [{"name": c.name, "value": c.value} for c in model.constants],
        "variables": [v.name for v in model.variables],
        "order": [eq.label for eq in model.order],
        "control": control_summary(model),
    }


def run(args: argparse.Namespace) -> int:
    try:
        require_stdout()
        source = read(args.path)
    except UsageError as e:
        say(f"dcml info: error: {e}")
        return 2
    document = Analyzer().analyze_bytes(source.data)
    diagnostics = document.diagnostics
    if any(d.is_error for d in diagnostics):
        text = io.StringIO()
        write([FileReport(source.path, diagnostics)], "text", text)
        say(text.getvalue().rstrip("\n"))
        return 1
    models = [m for m in document.models if args.model in (None, m.name)]
    if not models:
        say(f"dcml info: error: no model `{args.model}` in {source.path}")
        return 2
    if args.format == "json":
        write_out(json.dumps({"models": [as_data(m) for m in models]}, indent=2) + "\n")
    else:
        blocks = []
        for m in models:
            summary = control_summary(m)
            blocks.append(describe(m) + (f"\n  control: {summary}" if summary is not None else ""))
        text = "\n\n".join(blocks)
        if summary is None:
            text += "\n\n" + NO_SYMPY
        write_out(text + "\n")
    return 0
