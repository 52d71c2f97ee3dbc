"""Printing diagnostics: text (compiler style), JSON, SARIF 2.1.0 and GitHub Actions annotations."""

from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass
from typing import TextIO

from .. import __version__
from ..language import CODES, Diagnostic, Severity
from ..language.quoting import escape

FORMATS = ("text", "json", "sarif", "github")
_COLOURS = {Severity.ERROR: "\033[1;31m", Severity.WARNING: "\033[1;33m", Severity.INFO: "\033[1;36m"}
_BOLD, _RESET = "\033[1m", "\033[0m"


@dataclass(frozen=True)
class FileReport:
    path: str
    diagnostics: tuple[Diagnostic, ...]


def use_colour(choice: str, stream: TextIO) -> bool:
    if choice == "always":
        return True
    if choice == "never" or os.environ.get("NO_COLOR"):
        return False
    return stream.isatty() and os.environ.get("TERM") != "dumb"


def summary(reports: list[FileReport]) -> str:
    errors = sum(d.is_error for r in reports for d in r.diagnostics)
    warnings = sum(d.severity is Severity.WARNING for r in reports for d in r.diagnostics)
    files = len(reports)
    plural = lambda n, word: f"{n} {word}{'' if n == 1 else 's'}"  # noqa: E731
    return f"{plural(files, 'file')} checked: {plural(errors, 'error')}, {plural(warnings, 'warning')}"


def write(reports: list[FileReport], fmt: str, out: TextIO = sys.stdout, colour: bool = False) -> None:
    {"text": _text, "json": _json, "sarif": _sarif, "github": _github}[fmt](reports, out, colour)


def _text(reports: list[FileReport], out: TextIO, colour: bool) -> None:
    # A file name may hold control characters too: escaped, like the text messages quote.
    for report in reports:
        path = escape(report.path)
        for d in report.diagnostics:
            where = f"{path}:{d.span.line + 1}:{d.span.column + 1}:"
            severity = d.severity.value
            if colour:
                where = f"{_BOLD}{where}{_RESET}"
                severity = f"{_COLOURS[d.severity]}{severity}{_RESET}"
            out.write(f"{where} {severity} {d.code} {escape(d.message)}\n")
    line = summary(reports)
    out.write(f"{_BOLD}{line}{_RESET}\n" if colour else f"{line}\n")


def _record(path: str, d: Diagnostic) -> dict:
    return {
        "path": path,
        "line": d.span.line + 1,
        "column": d.span.column + 1,
        "endLine": d.span.end_line + 1,
        "endColumn": d.span.end_column + 1,
        "severity": d.severity.value,
        "code": d.code,
        "message": d.message,
    }


def _json(reports: list[FileReport], out: TextIO, colour: bool) -> None:
    records = [_record(r.path, d) for r in reports for d in r.diagnostics]
    json.dump({"diagnostics": records, "summary": summary(reports)}, out, indent=2, ensure_ascii=False)
    out.write("\n")


def _sarif(reports: list[FileReport], out: TextIO, colour: bool) -> None:
    rules = [
        {
            "id": c.code,
            "name": c.title,
            "shortDescription": {"text": c.title},
            "defaultConfiguration": {"level": _sarif_level(c.severity)},
            "properties": {"area": c.area},
        }
        for c in CODES.values()
    ]
    results = [
        {
            "ruleId": d.code,
            "level": _sarif_level(d.severity),
            "message": {"text": d.message},
            "locations": [
                {
                    "physicalLocation": {
                        "artifactLocation": {"uri": r.path.replace(os.sep, "/")},
                        "region": {
                            "startLine": d.span.line + 1,
                            "startColumn": d.span.column + 1,
                            "endLine": d.span.end_line + 1,
                            "endColumn": d.span.end_column + 1,
                        },
                    }
                }
            ],
        }
        for r in reports
        for d in r.diagnostics
    ]
    log = {
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [
            {
                "tool": {"driver": {"name": "dcml-check", "version": __version__, "rules": rules}},
                # the core's columns count code points; SARIF readers otherwise may assume UTF-16 units
                "columnKind": "unicodeCodePoints",
                "results": results,
            }
        ],
    }
    json.dump(log, out, indent=2, ensure_ascii=False)
    out.write("\n")


def _sarif_level(severity: Severity) -> str:
    return {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.INFO: "note"}[severity]


def _github(reports: list[FileReport], out: TextIO, colour: bool) -> None:
    def data(text: str) -> str:  # GitHub's escapes, then no control character for the log's terminal
        return escape(text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A"))

    def prop(text: str) -> str:
        return data(text).replace(":", "%3A").replace(",", "%2C")

    for r in reports:
        for d in r.diagnostics:
            kind = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.INFO: "notice"}[d.severity]
            out.write(
                f"::{kind} file={prop(r.path)},line={d.span.line + 1},col={d.span.column + 1},"
                f"endLine={d.span.end_line + 1},endColumn={d.span.end_column + 1},title={prop(d.code)}::"
                f"{data(d.message)}\n"
            )
    out.write(summary(reports) + "\n")
