"""`dcml` — one command, several jobs. Each subcommand lives in its own module, imported only when
it runs, so `dcml check` starts as fast as `dcml-check`."""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

from .. import __version__
from ..codegen.targets import ALL_TARGETS
from .streams import interrupted, run_guarded

#: "Java, Python, C, C++ or CasADi", from the one table of targets (nothing heavy is imported).
_LANGUAGES = ", ".join(t.title for t in ALL_TARGETS[:-1]) + f" or {ALL_TARGETS[-1].title}"

#: subcommand → (module under dcml.cli, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "check": ("check", "check DCML files and report diagnostics (like dcml-check)"),
    "fmt": ("fmt", "rewrite DCML files in canonical layout"),
    "info": ("info", "describe the models of a DCML file"),
    "generate": ("generate", f"generate {_LANGUAGES} code (with Jacobians) from a DCML file"),
    "simulate": ("simulate", "simulate a model from a scenario or options; summary, CSV and plot"),
    "analyze": ("analyze", "control analysis: affine split, drift, Lie-bracket rank, constraints, linearization"),
    "plan": ("plan", "plan a motion with OMPL from a scenario's [plan] table; summary, check, CSV and plot"),
    "track": ("track", "track a plan or a schedule with a time-varying LQR ([track]); closed loop, CSV and plot"),
    "sweep": ("sweep", "run a grid or random sample of simulations or plans on Dask; a table of results"),
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    try:  # importing a command's module takes a while: Ctrl-C there is an interruption too
        parser, modules = _parser(_command_word(argv))
        args = parser.parse_args(argv)
        if args.command not in modules:  # argparse read another word as the command: give it everything
            parser, modules = _parser(*COMMANDS)
            args = parser.parse_args(argv)
    except KeyboardInterrupt:
        return interrupted("dcml")
    return run_guarded(f"dcml {args.command}", lambda: modules[args.command].run(args))


def _parser(*load: str | None) -> tuple[argparse.ArgumentParser, dict[str, ModuleType]]:
    """The command line's parser, with the arguments of the subcommands in `load` only (the only
    modules imported: each subcommand lists its own arguments)."""
    parser = argparse.ArgumentParser(prog="dcml", description="DCML: motion models of mobile robots.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    modules = {}
    for name, (module_name, help_text) in COMMANDS.items():
        command = sub.add_parser(name, help=help_text, description=help_text)
        if name in load:
            modules[name] = importlib.import_module(f"dcml.cli.{module_name}")
            modules[name].add_arguments(command)
    return parser, modules


def _command_word(argv: list[str]) -> str | None:
    """The subcommand argparse will run: the first word that is not an option (the top level has
    only options without values: -h, --help, --version)."""
    return next((word for word in argv if not word.startswith("-")), None)


if __name__ == "__main__":
    sys.exit(main())
