"""`dcml` — one command, several jobs. Each subcommand lives in its own module, imported only when
it runs, so `dcml check` starts as fast as `dcml-check`."""

from __future__ import annotations

import argparse
import importlib
import sys

from .. import __version__
from .streams import run_guarded

#: subcommand → (module under dcml.cli, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "check": ("check", "check DCML files and report diagnostics (like dcml-check)"),
    "fmt": ("fmt", "rewrite DCML files in canonical layout"),
    "info": ("info", "describe the models of a DCML file"),
    "generate": ("generate", "generate Java, Python, C or C++ code (with Jacobians) from a DCML file"),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="dcml", description="DCML: motion models of mobile robots.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    modules = {}
    for name, (module_name, help_text) in COMMANDS.items():
        module = importlib.import_module(f"dcml.cli.{module_name}")
        modules[name] = module
        module.add_arguments(sub.add_parser(name, help=help_text, description=help_text))
    args = parser.parse_args(argv)
    return run_guarded(f"dcml {args.command}", lambda: modules[args.command].run(args))


if __name__ == "__main__":
    sys.exit(main())
