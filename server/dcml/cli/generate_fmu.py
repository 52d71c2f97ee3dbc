"""`dcml generate --target fmu [--fmi 3|2] [--kind me|cs|both] FILE... [--model NAME] [-o DIR] [--force]`:
each model as `DIR/<Model>.fmu` (`dcml.fmu`). Every FMU is built in memory first: nothing is written
unless every model exports and no two would write one file. A model that cannot be exported is named
with the reason, at its name; an existing file that is not an FMU dcml wrote is kept unless --force.

Exit status: 0 written, 1 a document has errors, a model cannot be exported or a file is in the way,
2 usage or I/O error, or the code generators are not installed."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..extras import missing_extra
from .checked_input import checked_paths, read_checked
from .input_files import UsageError, cannot_write

KINDS = {"me": ("me",), "cs": ("cs",), "both": ("me", "cs")}


def run(args: argparse.Namespace, fail) -> int:
    """The fmu target of `dcml generate` (`fail(message, status)` prints its error line)."""
    try:
        from .. import fmu
        from ..symbolic import SymbolicError  # noqa: F401 - imports SymPy: fail here, not midway
    except ImportError:
        return fail(missing_extra("FMU export", "fmu"), 2)
    if args.adapters:
        return fail("--with adds files to a code target; the fmu target has no adapter", 2)
    if args.scenario is not None:
        return fail("--scenario gives the OMPL adapter its limits: use it with --target cpp --with ompl", 2)
    try:
        paths = checked_paths(args)
    except UsageError as e:
        return fail(str(e), 2)
    built: dict[str, tuple[bytes, str]] = {}  # file name → (FMU, source shown)
    failed = False
    for path in paths:
        try:
            checked = read_checked(path, args.model)
        except UsageError as e:
            return fail(str(e), 2)
        if checked is None:
            failed = True
            continue
        source = checked.source
        models = [m for m in checked.document.models if args.model in (None, m.name)]
        if not models:
            print(f"{source.path}: error: the document has no model to export", file=sys.stderr)
            failed = True
        for model in models:
            try:
                exported = fmu.export(model, fmi=args.fmi, kinds=KINDS[args.kind])
            except fmu.ExportError as e:
                span = model.absolute(model.syntax.name_span)
                print(
                    f"{source.path}:{span.line + 1}:{span.column + 1}: error: cannot export an FMU: {e}",
                    file=sys.stderr,
                )
                failed = True
                continue
            other = built.setdefault(exported.name, (exported.data, source.path))
            if other[0] != exported.data:
                where = Path(args.output, exported.name)
                return fail(
                    f"{other[1]} and {source.path} would both write {where}; rename one model "
                    "(or export them into different folders)",
                    1,
                )
    if failed:
        return 1
    written = []
    for name, (data, _) in sorted(built.items()):
        try:
            written.append(fmu.write(data, Path(args.output, name), force=args.force))
        except fmu.WriteRefused as e:
            return fail(str(e), 1)
        except OSError as e:
            return fail(cannot_write(e, args.output), 2)
    for path in written:
        print(path)
    return 0
