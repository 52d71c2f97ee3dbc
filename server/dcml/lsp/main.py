"""`dcml-lsp --stdio | --tcp HOST:PORT`: start the language server.

Every problem found before the server runs (a missing `lsp` extra, a log file that cannot be
written) is one line on stderr and exit code 2. The exit code after a session is 0, or 1 when the
client sent `exit` without `shutdown`.
"""

from __future__ import annotations

import argparse
import logging
import sys
from typing import Any

from .. import __version__
from .install import missing_lsp_extra


def _address(value: str) -> tuple[str, int]:
    host, sep, port = value.rpartition(":")
    if not sep or not port.isdigit() or not 0 < int(port) < 65536:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT (e.g. 127.0.0.1:2087), not {value!r}")
    return host or "127.0.0.1", int(port)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="dcml-lsp",
        description="The DCML language server: diagnostics, completion, hover, rename, outline, formatting, "
        "quick fixes and code generation for .dcml robot models, in any LSP client.",
        epilog="Editors start it as `dcml-lsp --stdio`. Settings come from the client's `dcml` configuration section.",
    )
    p.add_argument("--version", action="store_true", help="check that the server can start, and print its version")
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--stdio", action="store_true", help="talk LSP over stdin/stdout (the default)")
    mode.add_argument("--tcp", metavar="HOST:PORT", type=_address, help="listen for one client on a TCP port")
    p.add_argument(
        "--log-level",
        choices=("error", "warning", "info", "debug"),
        default="warning",
        help="what to log to stderr or --log-file (default: warning)",
    )
    p.add_argument("--log-file", metavar="PATH", help="log to this file instead of stderr")
    return p


def build_server() -> Any | None:
    """The server, built but not started; None (after a one-line message) when the `lsp` extra is missing."""
    try:
        from .server import create_server  # pygls is imported only here

        return create_server()
    except ImportError as e:
        message = missing_lsp_extra(e)
        if message is None:
            raise
        print(message, file=sys.stderr)
        return None


def log_handler(path: str | None) -> logging.Handler | None:
    """stderr, or the log file; None (after a one-line message) when the file cannot be written."""
    if not path:
        return logging.StreamHandler()
    try:
        return logging.FileHandler(path, encoding="utf-8")
    except OSError as e:
        print(
            f"dcml-lsp: cannot write the log file {path}: {e.strerror or e}; give --log-file a writable path",
            file=sys.stderr,
        )
        return None


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.version:
        if build_server() is None:
            return 2
        print(f"dcml-lsp {__version__}")
        return 0
    handler = log_handler(args.log_file)
    if handler is None:
        return 2
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    root = logging.getLogger()
    root.addHandler(handler)
    root.setLevel(args.log_level.upper())

    server = build_server()
    if server is None:
        return 2
    if args.tcp:
        host, port = args.tcp
        print(f"dcml-lsp {__version__} listening on {host}:{port}", file=sys.stderr, flush=True)
        server.start_tcp(host, port)
    else:
        server.start_io()
    return server.exit_code
