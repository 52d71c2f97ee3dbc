"""The files `dcml generate` (every target, the FMU one too) is given, read and checked: one place
for the paths' rules, the decoding, the analysis and the report of a document with errors."""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass

from ..language import Analyzer, decode
from ..language.document import Document
from .input_files import STDIN, Source, UsageError, expand, read
from .report import FileReport, write


@dataclass(frozen=True)
class Checked:
    source: Source
    document: Document


def checked_paths(args: argparse.Namespace) -> list[str]:
    """The files `args.paths` names (folders expanded); UsageError when there are none, standard
    input is named twice, or --model is given with more than one FILE."""
    paths = expand(args.paths)
    if not paths:  # only folders, without a model file below them
        raise UsageError(f"no .dcml files found in {', '.join(args.paths)}")
    if paths.count(STDIN) > 1:
        raise UsageError("standard input (-) can be given only once")
    if args.model is not None and len(paths) != 1:
        raise UsageError("--model takes one FILE")
    return paths


def read_checked(path: str, model: str | None = None) -> Checked | None:
    """The file read, decoded and analyzed; None when it has errors (reported on standard error).
    UsageError when it cannot be read or has no model named `model`."""
    source = read(path)
    text, problems = decode(source.data)
    document = Analyzer().analyze(text)
    diagnostics = tuple(problems) + document.diagnostics
    if any(d.is_error for d in diagnostics):
        write([FileReport(source.path, diagnostics)], "text", sys.stderr)
        return None
    if model is not None and model not in {m.name for m in document.models}:
        names = ", ".join(m.name for m in document.models)
        raise UsageError(f"no model `{model}` in {source.path}; it has: {names}")
    return Checked(source, document)
