"""`dcml fmt [--check] [--diff] FILE|DIR…`: rewrite DCML files in canonical layout.

Without flags, every file that changes is rewritten in place, atomically (a temporary file in the
same folder replaces it, with the same mode, owner and group). Nothing the user wrote is lost: a
file edited while fmt runs, a file with several hard links and a file whose owner cannot be kept
are left as they are, with a message (exit 2); only regular files are rewritten (a pipe or a device
is refused without being opened). `--check` and `--diff` write nothing and fail
when a file would change. `-` reads standard input and writes the formatted text to standard
output. Files are read as UTF-8 and written as UTF-8 without a byte-order mark. A file with syntax
errors, or that is not valid UTF-8, is never rewritten; its errors are printed instead.

Standard output carries only text meant for other programs (the formatted text of `-`, the diff);
progress lines, the summary and errors go to standard error, so `dcml fmt - <in >out` and
`dcml fmt --diff … | patch -p0` work.

Exit status: 0 done (or nothing to change), 1 a file would change (`--check`, `--diff`) or has
syntax errors, 2 usage or I/O error.
"""

from __future__ import annotations

import argparse
import difflib
import errno
import os
import re
import stat
from collections import Counter
from enum import Enum

from .. import atomic
from ..language import Diagnostic, decode
from ..language.formatter import FormatError, format_text
from .input_files import STDIN, Identity, Source, UsageError, expand, read
from .streams import require_stdout, say, write_out

_WRITABLE = stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH


class Outcome(Enum):
    UNCHANGED = "unchanged"
    CHANGED = "changed"
    INVALID = "invalid"  # syntax errors: left as it is
    FAILED = "failed"  # could not be read or written


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "paths", nargs="+", metavar="FILE|DIR", help="files, directories (searched for *.dcml) or - for stdin"
    )
    parser.add_argument(
        "--check", action="store_true", help="write nothing; exit 1 if a file is not in canonical layout"
    )
    parser.add_argument(
        "--diff", action="store_true", help="print a unified diff of the changes instead of writing them; exit 1 if any"
    )
    parser.epilog = (
        "Exit status: 0 done, 1 a file would change (--check, --diff) or has syntax errors, 2 usage or I/O error."
    )


def run(args: argparse.Namespace) -> int:
    unreadable: list[str] = []

    def problem(message: str) -> None:  # reported at once; the other files are still formatted
        unreadable.append(message)
        _error(message)

    try:
        if args.diff or (STDIN in args.paths and not args.check):  # output is expected
            require_stdout()
        paths = expand(args.paths, problem)
    except UsageError as e:
        _error(str(e))
        return 2
    if not paths and not unreadable:
        _error(f"no .dcml files found in {', '.join(args.paths)}")
        return 2
    dry = args.check or args.diff
    outcomes = Counter(_format_file(path, check=args.check, diff=args.diff) for path in paths)
    outcomes[Outcome.FAILED] += len(unreadable)
    say(_summary(outcomes, dry))
    if outcomes[Outcome.FAILED]:
        return 2
    return 1 if outcomes[Outcome.INVALID] or (dry and outcomes[Outcome.CHANGED]) else 0


def _format_file(path: str, check: bool, diff: bool) -> Outcome:
    try:
        source = read(path, regular_only=path != STDIN)
    except UsageError as e:
        _error(str(e))
        return Outcome.FAILED
    text, problems = decode(source.data)
    try:
        if problems:  # undecodable bytes would be lost by a rewrite
            raise FormatError(problems, source.path)
        formatted = format_text(text)
    except FormatError as e:
        _print_errors(source.path, e.diagnostics)
        return Outcome.INVALID
    # Compare bytes: dropping a byte-order mark is a change too.
    changed = formatted.encode("utf-8") != source.data
    if diff and changed:
        # The old side as the file has it, byte-order mark included, so that `patch` applies it.
        write_out(unified_diff(source.data.decode("utf-8"), formatted, source.path))
    elif path == STDIN and not check and not diff:
        write_out(formatted)
    if not changed:
        return Outcome.UNCHANGED
    if check or diff:
        say(f"would reformat {source.path}")
    elif path != STDIN:
        try:
            write_atomically(path, formatted, source)
        except NotRewritten as e:
            _error(f"{path}: not rewritten: {e}")
            return Outcome.FAILED
        except OSError as e:
            _error(f"{path}: cannot write: {e.strerror or e}")
            return Outcome.FAILED
        say(f"reformatted {source.path}")
    return Outcome.CHANGED


class NotRewritten(Exception):
    """A rewrite would lose something (an edit made meanwhile, a hard link, the owner): refused."""


def write_atomically(path: str, text: str, original: Source | None = None) -> None:
    """Replace the file's contents all at once: a reader (or a crash) never sees half a file.

    The temporary file lives in the same folder (`os.replace` cannot cross file systems) and takes
    the file's permissions, owner, group and extended attributes (ACLs, security labels); a symbolic
    link is followed, not replaced. Refused
    (NotRewritten), leaving the file as it is: a file that changed since `original` was read (an
    edit made while formatting; checked again just before the replace), a file with several hard
    links (a new inode would split them), and a file whose owner or group cannot be kept. A
    read-only file is refused too, as a plain write would be (renaming over it would bypass its
    permissions)."""
    target = os.path.realpath(path)
    st = os.stat(target)
    mode = stat.S_IMODE(st.st_mode)
    if not mode & _WRITABLE or not os.access(target, os.W_OK):
        raise PermissionError(errno.EACCES, "the file is read-only", path)
    if original is not None:
        _unchanged(target, original)
    if st.st_nlink > 1:
        raise NotRewritten(
            f"it has {st.st_nlink} hard links, which replacing it would split; "
            f"format a copy, or use `dcml fmt - < {path}` and write the result back yourself"
        )
    # The last check runs once more, as late as possible: after the new text is on disk.
    last_check = (lambda: _unchanged(target, original)) if original is not None else None
    xattrs = atomic.attributes(target)
    try:
        atomic.replace(target, text.encode("utf-8"), mode, (st.st_uid, st.st_gid), True, last_check, xattrs)
    except atomic.OwnerNotKept:
        raise NotRewritten(
            f"its owner and group ({st.st_uid}:{st.st_gid}) could not be kept; run dcml fmt as its owner"
        ) from None
    except atomic.AttributesNotKept as e:
        raise NotRewritten(
            f"its extended attributes ({e}) could not be kept on a new file; format a copy, or use"
            f" `dcml fmt - < {path}` and write the result back yourself"
        ) from None


def _unchanged(target: str, original: Source) -> None:
    """Refuse when the file is no longer what was formatted (compared by content and identity)."""
    try:
        now = Identity.of(os.stat(target))
        with open(target, "rb") as f:
            data = f.read(len(original.data) + 1)
    except OSError as e:
        raise NotRewritten(f"it changed while it was being formatted ({e.strerror or e}); run dcml fmt again") from None
    if now != original.identity or data != original.data:
        raise NotRewritten("it changed while it was being formatted (kept as it is now); run dcml fmt again")


def unified_diff(before: str, after: str, path: str) -> str:
    lines = difflib.unified_diff(_lines(before), _lines(after), fromfile=path, tofile=path)
    return "".join(line if line.endswith("\n") else line + "\n\\ No newline at end of file\n" for line in lines)


def _lines(text: str) -> list[str]:
    """Lines with their endings, split at `\\n` only (`str.splitlines` also splits at form feeds
    and other characters that may stand inside a comment)."""
    return re.findall(r"[^\n]*\n|[^\n]+\Z", text)


def _print_errors(path: str, diagnostics: list[Diagnostic]) -> None:
    for d in diagnostics:
        say(f"{path}:{d.span.line + 1}:{d.span.column + 1}: {d.severity.value} {d.code} {d.message}")


def _error(message: str) -> None:
    say(f"dcml fmt: error: {message}")


def _summary(outcomes: Counter[Outcome], dry: bool) -> str:
    def files(n: int) -> str:
        return f"{n} file{'' if n == 1 else 's'}"

    changed, unchanged = outcomes[Outcome.CHANGED], outcomes[Outcome.UNCHANGED]
    if dry:
        parts = [f"{files(changed)} would be reformatted", f"{files(unchanged)} already formatted"]
    else:
        parts = [f"{files(changed)} reformatted", f"{files(unchanged)} left unchanged"]
    if outcomes[Outcome.INVALID]:
        parts.append(f"{files(outcomes[Outcome.INVALID])} with syntax errors not formatted")
    if outcomes[Outcome.FAILED]:
        parts.append(f"{files(outcomes[Outcome.FAILED])} could not be read or written")
    return ", ".join(parts)
