"""`dcml-check FILE|DIR…` (and `dcml check`): report diagnostics for pre-commit and CI.

Exit status: 0 clean, 1 errors found (or warnings, with --strict), 2 usage or I/O error: a file or
folder that cannot be read is reported (path and reason), the others are still checked, and the
status is 2; so is an unwritable standard output.
"""

from __future__ import annotations

import argparse
import io
import sys

from .. import __version__
from ..language.document import check_bytes
from .input_files import UsageError, expand, read
from .report import FORMATS, FileReport, use_colour, write
from .streams import require_stdout, run_guarded, say, write_out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "paths", nargs="+", metavar="FILE|DIR", help="files, directories (searched for *.dcml) or - for stdin"
    )
    parser.add_argument("--format", choices=FORMATS, default="text", help="output format (default: text)")
    parser.add_argument("--strict", action="store_true", help="fail on warnings too")
    parser.add_argument(
        "--color",
        choices=("auto", "always", "never"),
        default="auto",
        help="colour the text output (default: auto, only on a terminal)",
    )


def run(args: argparse.Namespace) -> int:
    problems: list[str] = []

    def problem(message: str) -> None:  # reported at once; the other files are still checked
        problems.append(message)
        say(f"dcml-check: error: {message}")

    try:
        require_stdout()
        paths = expand(args.paths, problem)
    except UsageError as e:
        say(f"dcml-check: error: {e}")
        return 2
    if not paths and not problems:
        say(f"dcml-check: error: no .dcml files found in {', '.join(args.paths)}")
        return 2
    reports = []
    for path in paths:
        try:
            source = read(path)
        except UsageError as e:
            problem(str(e))
            continue
        reports.append(FileReport(source.path, check_bytes(source.data)))  # models dropped: big files
    text = io.StringIO()
    write(reports, args.format, text, use_colour(args.color, sys.stdout))
    write_out(text.getvalue())
    if problems:  # an unread file or folder: the result is incomplete
        return 2
    diagnostics = [d for r in reports for d in r.diagnostics]
    failed = any(d.is_error for d in diagnostics) or (args.strict and diagnostics)
    return 1 if failed else 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="dcml-check",
        description="Check DCML robot models. Prints path:line:col: severity CODE message.",
        epilog="Exit status: 0 clean, 1 errors found (warnings too with --strict), 2 usage or I/O error.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    add_arguments(parser)
    args = parser.parse_args(argv)
    return run_guarded("dcml-check", lambda: run(args))


if __name__ == "__main__":
    sys.exit(main())
