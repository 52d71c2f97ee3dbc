"""`dcml fmt`: the canonical layout of a DCML document, modelled on the paper's listings.

Layout:

- ``BEGIN Name`` on its own line, then the sections in the paper's order (PACKAGE, ACTION, PARAM,
  CONST, CONFIG, VAR; a section written out of order moves, with its comments), then the equations
  in their original relative order, one statement per line, then ``END;``. No indentation inside
  a model; exactly one blank line between models; a single blank line inside a model where the
  user had one or more between statements, none right after ``BEGIN`` or before ``END;``.
- Single spaces around ``=``, ``:`` and the binary operators ``+ - * / ^``, ``, `` between list
  items and arguments; nothing inside parentheses, after a function name or ``d``, around the
  ``.`` of a package name, or after a sign (``-x``, ``a * -b``). Parentheses and numbers are
  kept exactly as written.
- Every comment is kept in its place relative to the tokens. Own-line comments before a statement
  stay on their own lines before it; comments after a statement's last token on the same line
  stay there (two spaces before the first one); line comments written directly below such a
  trailing ``//`` comment, at its column, stay aligned below it. Comments inside a statement stay
  at their token position with single spaces around them (two before ``//``). A model's
  ``/** doc */`` goes right above its ``BEGIN``. Block comments keep their text byte for byte;
  line comments lose trailing white space only.
- A statement is written on one line, except that a statement with a comment inside keeps the
  user's line breaks (and always breaks after a ``//`` comment) so that every comment stays next
  to the tokens it describes; a list's continuation lines line up under its first name (after
  ``ACTION : ``), an equation's are indented by four spaces.
- Line endings: ``\\n``, or ``\\r\\n`` (or ``\\r``) when every line of the input ends in it. The
  text ends with exactly one line ending.

A document with syntax errors is refused (`FormatError`): its layout cannot be known without
risking the user's text. Semantic errors do not matter to the layout.
"""

from __future__ import annotations

import heapq
from collections import Counter
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field

from lark import Token

from .builtins import SECTION_KEYWORDS, section_rank
from .diagnostics import DcmlError, Diagnostic
from .grammar import lexer
from .lines import ending, normalise
from .parser import parse_model
from .splitter import split
from .statements import Cutter

INDENT = "    "

_COMMENTS = frozenset({"LINE_COMMENT", "BLOCK_COMMENT"})
_OPERATORS = frozenset({"PLUS", "MINUS", "STAR", "SLASH", "CARET"})
#: After one of these, `+` or `-` is a sign rather than a binary operator.
_SIGN_CONTEXT = _OPERATORS | {"EQUAL", "LPAR", "LSQB", "COMMA"}
_NO_SPACE_BEFORE = frozenset({"RPAR", "RSQB", "COMMA", "SEMI", "DOT"})
_NO_SPACE_AFTER = frozenset({"LPAR", "LSQB", "DOT"})
#: `f(` and `d(`: no space before the parenthesis.
_CALLEES = frozenset({"NAME", "DERIV"})


class FormatError(DcmlError):
    """The document has syntax errors, so it is not formatted; `diagnostics` holds them."""


def format_text(text: str) -> str:
    """The document in canonical layout. Raises `FormatError` when it has syntax errors."""
    errors = syntax_errors(text)
    if errors:
        raise FormatError(errors)
    eol = ending(text)
    text = normalise(text).replace("\r\n", "\n") if eol == "\r\n" else normalise(text)
    # Model by model: the lexemes of one model at a time are in memory, not the whole document's.
    pieces: list[str] = []
    for index, part in enumerate(_group(_lex(text))):
        if isinstance(part, _Model):
            lines = _model_lines(part, index)
            lexemes = _model_lexemes(part)
        else:  # the trivia after the last model
            lines = []
            _trivia(_strip(part, end=True), lines)
            lexemes = [x for x in part if x is not None]
        piece = "\n".join(lines) + "\n" if lines else ""
        _verify(lexemes, piece)
        pieces.append(piece)
    formatted = "".join(pieces)
    return formatted.replace("\n", eol) if eol != "\n" else formatted


def syntax_errors(text: str) -> list[Diagnostic]:
    """What the model splitter and the parser report: every error that means the text does not
    parse (the DCML1xx codes, and the few structure or name codes that only error recovery
    emits, like an empty list). An empty list means that every model parsed cleanly."""
    text = normalise(text)
    chunks, diagnostics = split(text)
    if not chunks:
        from .document import analyze  # no model at all: the document's own diagnostic says so

        return analyze(text).errors
    for chunk in chunks:
        _, found = parse_model(chunk.text(text))
        diagnostics.extend(d.shifted(chunk.line, chunk.line_start) for d in found)
    return sorted((d for d in diagnostics if d.is_error), key=lambda d: (d.span.offset, d.code))


# -- lexing ---------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class _Lexeme:
    """A token or a comment, with what the layout needs to know of the white space before it."""

    kind: str  # the grammar's terminal name: NAME, SEMI, …, LINE_COMMENT or BLOCK_COMMENT
    text: str
    breaks: int  # line breaks between the previous lexeme and this one
    column: int  # of a line comment in the source, in code points (0 for the others)

    @property
    def is_comment(self) -> bool:
        return self.kind in _COMMENTS


def _is_doc(lexeme: _Lexeme) -> bool:
    """A `/** … */` comment; right before `BEGIN` or a declared name it documents it (as the
    splitter and parser see it: `/**/` is an empty plain comment)."""
    return lexeme.kind == "BLOCK_COMMENT" and lexeme.text.startswith("/**") and lexeme.text != "/**/"


def _tokens(text: str) -> list[Token]:
    """Tokens and comments in text order (the core's lexer; white space is left out)."""
    comments: list[Token] = []
    tokens, stray = lexer().tokenize(text, comments)
    assert not stray, "a document that parsed has no stray characters"
    return list(heapq.merge(tokens, comments, key=lambda t: t.start_pos)) if comments else tokens


def _segments(text: str) -> Iterator[tuple[int, int]]:
    """The text cut at the start and end of each model: no token or comment spans a cut."""
    at = 0
    for chunk in split(text)[0]:
        yield at, chunk.start
        yield chunk.start, chunk.end
        at = chunk.end
    yield at, len(text)


def _text(tok: Token) -> str:
    return tok.value.rstrip(" \t\r\f\v") if tok.type == "LINE_COMMENT" else tok.value


def _lex(text: str) -> Iterator[_Lexeme]:
    """The lexemes of `text`, lexed a model (or the gap between two) at a time."""
    end = 0
    for a, b in _segments(text):
        if a == b:
            continue
        for tok in _tokens(text[a:b]):
            start = a + tok.start_pos
            breaks = text.count("\n", end, start) if start > end else 0
            # Only a line comment's column matters (aligned continuation lines).
            column = start - (text.rfind("\n", 0, start) + 1) if tok.type == "LINE_COMMENT" else 0
            yield _Lexeme(tok.type, _text(tok), breaks, column)
            end = a + tok.end_pos


# -- grouping into statements and models ----------------------------------------------------

#: In a list of trivia, a blank line.
BLANK = None
Trivia = list[_Lexeme | None]


@dataclass(slots=True)
class _Statement:
    """`BEGIN Name`, a section, an equation or `END;`, with the comments that belong to it."""

    body: list[_Lexeme]  # starts and ends with a token; comments inside are kept in place
    leading: Trivia = field(default_factory=list)  # own-line comments and blank lines before it
    trailing: list[_Lexeme] = field(default_factory=list)  # after its last token, on that line
    continued: list[_Lexeme] = field(default_factory=list)  # `//` lines aligned below the trailing one

    @property
    def head(self) -> str:
        return self.body[0].kind

    @property
    def rank(self) -> int:
        return section_rank(self.head)


@dataclass(slots=True)
class _Model:
    begin: _Statement
    items: list[_Statement]
    end: _Statement


def _group(lexemes: Iterable[_Lexeme]) -> Iterator[_Model | Trivia]:
    """The models, each as soon as the comments after its `END;` are shared out, then the trivia
    after the last one. Statements are cut as `statements` says (the document parsed cleanly, so
    each ends with its `;` or is `BEGIN Name`); comments between statements are trivia."""
    take = Cutter().take
    comments: list[_Lexeme] = []  # since the previous statement ended
    body: list[_Lexeme] = []
    leading: Trivia = []
    previous: _Statement | None = None
    begin: _Statement | None = None
    items: list[_Statement] = []
    done: _Model | None = None  # complete, but its END may still get trailing comments
    for lexeme in lexemes:
        if lexeme.is_comment and not body:
            comments.append(lexeme)
            continue
        if not body:
            leading = _share(previous, comments, lexeme)
            comments = []
            if done is not None:
                yield done
                done = None
        body.append(lexeme)
        if lexeme.is_comment:
            continue
        cut, ends = take(lexeme.kind)
        assert not cut, "a clean parse ends every statement"
        if ends:
            statement = previous = _Statement(body, leading)
            body = []
            if statement.head == "BEGIN":
                begin, items = statement, []
            elif statement.head == "END":
                assert begin is not None, "a clean parse has BEGIN before END"
                done = _Model(begin, items, statement)
            else:
                if not items:  # a blank line right after BEGIN is dropped, not moved with a reordered section
                    statement.leading = _strip(statement.leading, start=True)
                items.append(statement)
    tail = _share(previous, comments, None)
    if done is not None:
        yield done
    yield tail


def _share(previous: _Statement | None, comments: list[_Lexeme], following: _Lexeme | None) -> Trivia:
    """Give `previous` the comments on its last line (and their aligned continuation lines);
    return the rest as the trivia that leads the `following` statement."""
    taken = 0
    if previous is not None:
        while taken < len(comments) and comments[taken].breaks == 0:
            taken += 1
        next_is_begin = following is not None and following.kind == "BEGIN"
        if taken == len(comments) and taken and next_is_begin and _is_doc(comments[-1]):
            taken -= 1  # the next model's doc comment goes above its BEGIN
        previous.trailing = comments[:taken]
        if previous.trailing and previous.trailing[-1].kind == "LINE_COMMENT":
            column = previous.trailing[-1].column
            first = taken
            while (
                taken < len(comments)
                and comments[taken].kind == "LINE_COMMENT"
                and comments[taken].breaks == 1
                and comments[taken].column == column
            ):
                taken += 1
            previous.continued = comments[first:taken]
    leading: Trivia = []
    for comment in comments[taken:]:
        if comment.breaks > 1:
            leading.append(BLANK)
        leading.append(comment)
    doc_above = bool(leading) and leading[-1] is not None and _is_doc(leading[-1])
    if following is not None and following.breaks > 1 and not (following.kind == "BEGIN" and doc_above):
        leading.append(BLANK)
    return leading


# -- layout ---------------------------------------------------------------------------------


def _model_lines(model: _Model, index: int) -> list[str]:
    """The lines of a model and of the comments before it (`index` > 0: not the first model)."""
    lines: list[str] = []
    gap = _strip(model.begin.leading, start=True)
    _trivia([BLANK, *gap] if index else gap, lines)
    _statement(model.begin, lines)
    body = sorted(model.items, key=lambda s: s.rank)  # stable: equations keep their order
    for position, statement in enumerate([*body, model.end]):
        leading = _strip(statement.leading, start=position == 0, end=statement is model.end)
        _trivia(leading, lines)
        _statement(statement, lines)
    return lines


def _model_lexemes(model: _Model) -> list[_Lexeme]:
    """Every lexeme that went into a model's lines."""
    out: list[_Lexeme] = []
    for statement in (model.begin, *model.items, model.end):
        out.extend(x for x in statement.leading if x is not None)
        out += statement.body + statement.trailing + statement.continued
    return out


def _strip(trivia: Trivia, start: bool = False, end: bool = False) -> Trivia:
    """Drop blank lines at the start and/or the end of some trivia."""
    a, b = 0, len(trivia)
    while start and a < b and trivia[a] is BLANK:
        a += 1
    while end and b > a and trivia[b - 1] is BLANK:
        b -= 1
    return trivia[a:b]


def _trivia(trivia: Trivia, lines: list[str]) -> None:
    """Own-line comments at column 0; comments that shared a line in the source still do."""
    previous: _Lexeme | None = None
    for entry in trivia:
        if entry is BLANK:
            lines.append("")
        elif previous is not None and entry.breaks == 0:
            lines[-1] += " " + entry.text
        else:
            lines.append(entry.text)
        previous = entry


def _statement(statement: _Statement, lines: list[str]) -> None:
    keep_breaks = any(lexeme.is_comment for lexeme in statement.body)
    head = statement.body[0] if statement.body else None
    # A list's continuation lines line up under its first name; an equation's are indented by four.
    continuation = " " * (len(head.text) + 3) if head is not None and head.kind in SECTION_KEYWORDS else INDENT
    line = ""
    previous: _Lexeme | None = None
    last_token = ""  # kind of the last token (not comment) written
    after_sign = False  # the last token written is a sign
    for lexeme in statement.body:
        if previous is None:
            line = lexeme.text
        elif previous.kind == "LINE_COMMENT" or (keep_breaks and lexeme.breaks):
            lines.append(line)
            line = continuation + lexeme.text
        else:
            line += _space(previous, lexeme, after_sign) + lexeme.text
        previous = lexeme
        if not lexeme.is_comment:
            after_sign = lexeme.kind in ("PLUS", "MINUS") and last_token in _SIGN_CONTEXT
            last_token = lexeme.kind
    column = 0
    for index, comment in enumerate(statement.trailing):
        line += "  " if index == 0 or comment.kind == "LINE_COMMENT" else " "
        column = len(line) - (line.rfind("\n") + 1)
        line += comment.text
    for comment in statement.continued:
        lines.append(line)
        line = " " * column + comment.text
    lines.append(line)


def _space(previous: _Lexeme, lexeme: _Lexeme, after_sign: bool) -> str:
    """The white space between two lexemes written on the same line."""
    if lexeme.kind == "LINE_COMMENT":
        return "  "
    if previous.is_comment or lexeme.is_comment:
        return " "
    if lexeme.kind in _NO_SPACE_BEFORE or previous.kind in _NO_SPACE_AFTER or after_sign:
        return ""
    if lexeme.kind == "LPAR" and previous.kind in _CALLEES:
        return ""
    return " "


def _verify(lexemes: list[_Lexeme], formatted: str) -> None:
    """The formatted text must hold exactly the input's tokens and comments: a layout bug (two
    tokens glued into one, a lost comment) must never reach the user's file."""
    before = Counter((x.kind, x.text) for x in lexemes)
    after = Counter((t.type, _text(t)) for t in _tokens(formatted))
    if before != after:
        raise RuntimeError("dcml fmt: internal error: the layout changed the tokens; the text is left unformatted")
