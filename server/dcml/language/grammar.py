"""Finding `grammar/dcml.lark` and building the one lark parser from it."""

from __future__ import annotations

from functools import cache
from pathlib import Path

GRAMMAR_NAME = "dcml.lark"
START_SYMBOLS = ["document", "model", "statement", "header", "end"]


def grammar_path() -> Path:
    """The grammar file: inside the installed package (wheel), else at the repository's top level."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parent / "grammar" / GRAMMAR_NAME, here.parents[2] / "grammar" / GRAMMAR_NAME):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(
        f"the DCML grammar {GRAMMAR_NAME} is missing: looked in {here.parent / 'grammar'} and "
        f"{here.parents[2] / 'grammar'}; reinstall the dcml package"
    )


def grammar_text() -> str:
    return grammar_path().read_text(encoding="utf-8")


def core_options() -> dict:
    """The lark options of the core parser (see `lark_parser`)."""
    from .builder import Builder
    from .lexer import DcmlLexer

    return dict(parser="lalr", start=START_SYMBOLS, maybe_placeholders=True, lexer=DcmlLexer, transformer=Builder())


@cache
def lark_parser(tree: bool = False):
    """The LALR parser. With ``tree=False`` it builds syntax nodes directly while parsing (no
    intermediate lark Tree), which is what the language core uses; its table comes from a per-user
    cache (see `tablecache`). ``tree=True`` gives plain lark Trees with positions (tests and the
    benchmark baseline)."""
    if tree:
        import lark

        return lark.Lark(
            grammar_text(),
            parser="lalr",
            start=START_SYMBOLS,
            maybe_placeholders=True,
            lexer="basic",
            propagate_positions=True,
        )
    from .tablecache import cached_lark

    return cached_lark(grammar_text(), **core_options())


@cache
def driver():
    """The LALR driver over the core parser's table (see `lalr`)."""
    from .lalr import LalrDriver

    return LalrDriver(lark_parser())


@cache
def lexer():
    """The core's lexer on its own (error recovery and the formatter tokenize with it)."""
    from .lexer import DcmlLexer

    return DcmlLexer(lark_parser().lexer_conf)
