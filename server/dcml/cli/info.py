"""`dcml info FILE`: dimensions, declarations and equation structure of each model."""

from __future__ import annotations

import argparse
import io

from ..language import Analyzer, Model
from .files import UsageError, read
from .report import FileReport, write
from .streams import require_stdout, say, write_out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", metavar="FILE", help="a .dcml file, or - for stdin")
    parser.add_argument("--model", help="only this model")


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
        lines.append(f"  y[{i}] = {c.name}: {how}")
    for label, decls in (("actions", model.actions), ("parameters", model.params)):
        if decls:
            lines.append(f"  {label}: " + ", ".join(f"{d.name}[{i}]" for i, d in enumerate(decls)))
    if model.constants:
        lines.append("  constants: " + ", ".join(f"{d.name} = {d.value_text}" for d in model.constants))
    if model.order:
        lines.append("  evaluation order: " + ", ".join(eq.label for eq in model.order))
    return "\n".join(lines)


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
    write_out("\n\n".join(describe(m) for m in models) + "\n")
    return 0
