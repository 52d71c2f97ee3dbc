"""Parsing one model's text into a `ModelSyntax`, recovering from errors.

Fast path: one LALR parse of the model that builds nodes directly. Only when that fails does the
recovery path run: the model is lexed (stray characters skipped), cut into statements at `;` and at
section keywords, and each statement is parsed on its own, so that one broken equation costs one
diagnostic and every intact statement still reaches the model. Missing `;` is repaired in place.
"""

from __future__ import annotations

import re
from dataclasses import replace

from lark import Token

from .builder import MAX_DEPTH, NestingTooDeep
from .builtins import KEYWORDS, SECTION_KEYWORDS, SECTION_ORDER, SECTIONS, Kind
from .diagnostics import Diagnostic
from .grammar import driver, lexer
from .lalr import ParseError
from .lexhints import hash_comments, merge_words
from .positions import Span, token_span
from .quoting import quote
from .statements import LIST_PUNCTUATION
from .statements import split as split_statements
from .suggest import closest
from .syntax import Decl, Equation, Item, ModelSyntax, Section

_MAX_STRAY_REPORTS = 20  # per model: past that, one diagnostic sums up the rest
_OPERATORS = ("PLUS", "MINUS", "STAR", "SLASH", "CARET")
_CALLEES = ("NAME", "DERIV")

#: Terminal names of the grammar, in words.
_WORDS = {
    "SEMI": "`;`",
    "COLON": "`:`",
    "COMMA": "`,`",
    "EQUAL": "`=`",
    "DOT": "`.`",
    "LPAR": "`(`",
    "RPAR": "`)`",
    "LSQB": "`[`",
    "RSQB": "`]`",
    "IN": "`in`",
    "PERIODIC": "`periodic`",
    "PLUS": "`+`",
    "MINUS": "`-`",
    "STAR": "`*`",
    "SLASH": "`/`",
    "CARET": "`^`",
    "NAME": "a name",
    "NUMBER": "a number",
    "DERIV": "`d(`",
    "$END": "the end of the statement",
    **{k: f"`{k}`" for k in KEYWORDS},
}
_WORD_ORDER = list(_WORDS)


def expected_words(expected: set[str] | frozenset[str]) -> str:
    names = [e for e in expected if e in _WORDS] or sorted(expected)
    words: list[str] = []
    if all(op in names for op in _OPERATORS):
        names = [n for n in names if n not in _OPERATORS]
        words.append("an operator")
    names.sort(key=lambda n: _WORD_ORDER.index(n) if n in _WORDS else len(_WORDS))
    words += [_WORDS.get(n, n) for n in names]
    if len(words) <= 1:
        return "".join(words) or "something else"
    return ", ".join(words[:-1]) + " or " + words[-1]


def describe_token(tok: Token) -> str:
    if tok.type == "NAME":
        return f"name `{tok}`"
    if tok.type == "NUMBER":
        return f"number `{tok}`"
    if tok.type in KEYWORDS:
        return f"keyword `{tok}`"
    return f"`{tok}`"


def parse_model(text: str) -> tuple[ModelSyntax | None, list[Diagnostic]]:
    """Parse the text of one model (its doc comment, `BEGIN` … `END;`)."""
    comments: list[Token] | None = [] if "/**" in text else None  # only doc comments matter here
    tokens, stray = lexer().tokenize(text, comments)
    model = None
    if not stray:
        try:
            model = driver().parse(tokens, "model")
            diagnostics: list[Diagnostic] = []
        except (ParseError, NestingTooDeep):
            pass
    if model is None:
        model, diagnostics = _Recovery(text, tokens, stray).run()
    if model is not None and comments:
        model = _attach_docs(model, text, comments)
    return model, diagnostics


# -- doc comments ---------------------------------------------------------------------------


def clean_doc(body: str) -> str:
    lines = [re.sub(r"^\s*\*? ?", "", line) for line in body.strip().splitlines()]
    return "\n".join(lines).strip()


def _attach_docs(model: ModelSyntax, text: str, comments: list[Token]) -> ModelSyntax:
    """A `/** … */` right before `BEGIN` documents the model; right before a declared name, that name."""
    docs: dict[int, str] = {}
    for comment in comments:
        value = comment.value
        if value.startswith("/**") and value != "/**/":
            end = comment.end_pos
            while end < len(text) and text[end].isspace():
                end += 1
            doc = clean_doc(value[3:-2])
            if doc:  # an empty `/***/` documents nothing
                docs[end] = doc
    if not docs:
        return model
    items: list[Item] = []
    for item in model.items:
        if isinstance(item, Section) and any(d.span.offset in docs for d in item.decls):
            decls = tuple(replace(d, doc=docs.get(d.span.offset, d.doc)) for d in item.decls)
            item = replace(item, decls=decls)
        items.append(item)
    return replace(model, items=tuple(items), doc=docs.get(model.begin_span.offset, model.doc))


# -- error recovery -------------------------------------------------------------------------


class _Recovery:
    def __init__(self, text: str, tokens: list[Token], stray: list[tuple[int, int, int]]) -> None:
        self.text = text
        self.tokens = tokens
        self.stray = stray
        self.diagnostics: list[Diagnostic] = []

    def error(self, code: str, message: str, span: Span, **data) -> None:
        self.diagnostics.append(Diagnostic.make(code, message, span, **data))

    def run(self) -> tuple[ModelSyntax | None, list[Diagnostic]]:
        tokens = self.lex()
        if not tokens or tokens[0].type != "BEGIN":
            return None, self.diagnostics
        begin = tokens[0]
        begin_span = token_span(begin)
        if len(tokens) > 1 and tokens[1].type == "NAME":
            name, name_span, rest = str(tokens[1]), token_span(tokens[1]), tokens[2:]
        else:
            after = tokens[1] if len(tokens) > 1 else None
            found = f", found {describe_token(after)}" if after is not None else ""
            self.error("DCML101", f"expected the model's name after `BEGIN`{found}; write `BEGIN Name`", begin_span)
            name, name_span, rest = "", begin_span, tokens[1:]
        items: list[Item] = []
        end_span: Span | None = None
        statements = self.split(rest)
        for index, statement in enumerate(statements):
            head = statement[0]
            if head.type == "NAME" and head.value.upper() == "END" and len(statement) <= 2:
                self.error("DCML101", "keywords are upper case: write `END;` to close the model", token_span(head))
                statement = [_retyped(head, "END", "END"), *statement[1:]]
                head = statement[0]
            if head.type == "END":
                end_span = self.end(statement, name)
                if index + 1 < len(statements):
                    junk = token_span(statements[index + 1][0]).to(token_span(statements[-1][-1]))
                    self.error("DCML101", f"unexpected text after the `END;` of model `{name}`", junk)
                break
            if head.type == "BEGIN":  # a nested BEGIN: the splitter only allows it after a broken END
                self.error(
                    "DCML103", f"missing `END;` before this `BEGIN`: model `{name}` is not closed", token_span(head)
                )
                break
            items.extend(self.statement(statement))
        last = token_span(tokens[-1])
        if end_span is None and not any(d.code == "DCML103" for d in self.diagnostics):
            at = Span(last.end_line, last.end_column, last.end_offset, last.end_line, last.end_column, last.end_offset)
            self.error("DCML103", f"missing `END;` at the end of model `{name}`", at, model=name)
        span = begin_span.to(end_span or last)
        return ModelSyntax(name, name_span, span, begin_span, None, tuple(items), end_span), self.diagnostics

    def lex(self) -> list[Token]:
        """The tokens, after reporting each run of characters that no token starts with (a `#`
        comment and a non-ASCII name get their own message and hide nothing else)."""
        self.tokens, self.stray, hashes = hash_comments(self.text, self.tokens, self.stray)
        for pos, line, column in hashes:
            self.error(
                "DCML105",
                "stray character `#`: comments in DCML start with `//` (or are written `/* … */`); "
                "write `//` instead of `#`",
                Span(line - 1, column - 1, pos, line - 1, column, pos + 1),
            )
        self.tokens, self.stray, words = merge_words(self.text, self.tokens, self.stray)
        reported: set[str] = set()
        for word in words:
            if word.token.value in reported:
                continue
            reported.add(word.token.value)
            instead = f"; write e.g. `{word.suggestion}`" if word.suggestion else ""
            self.error(
                "DCML110",
                f"{quote(word.token.value)} is not a valid name: names are made of ASCII letters, digits and `_`"
                + instead,
                token_span(word.token),
                name=word.token.value,
                suggestion=word.suggestion,
            )
        runs: list[list[int]] = []  # [first offset, line, column, length]
        for pos, line, column in self.stray:
            if runs and runs[-1][0] + runs[-1][3] == pos and runs[-1][1] == line:
                runs[-1][3] += 1
            else:
                runs.append([pos, line, column, 1])
        if len(runs) > _MAX_STRAY_REPORTS:
            rest = runs[_MAX_STRAY_REPORTS:]
            first, last = rest[0], rest[-1]
            self.error(
                "DCML105",
                f"{len(rest)} more runs of stray characters in this model; is this a DCML file?",
                Span(first[1] - 1, first[2] - 1, first[0], last[1] - 1, last[2] - 1 + last[3], last[0] + last[3]),
            )
            runs = runs[:_MAX_STRAY_REPORTS]
        for pos, line, column, length in runs:
            chars = self.text[pos : pos + length]
            shown = quote(chars, 20)
            noun = "character" if length == 1 else "characters"
            self.error(
                "DCML105",
                f"stray {noun} {shown}: no DCML token starts with {'it' if length == 1 else 'them'}; delete "
                f"{'it' if length == 1 else 'them'}",
                Span(line - 1, column - 1, pos, line - 1, column - 1 + length, pos + length),
            )
        return self.tokens

    @staticmethod
    def split(tokens: list[Token]) -> list[list[Token]]:
        """The statements, as `statements.split` cuts them (a missing `;` before a keyword too)."""
        done, last = split_statements(tokens, _terminal)
        return [*done, last] if last else done

    def end(self, statement: list[Token], name: str) -> Span:
        end_span = token_span(statement[0])
        if len(statement) >= 2 and statement[1].type == "SEMI":
            end_span = end_span.to(token_span(statement[1]))
            extra = statement[2:]
        else:
            self.error("DCML104", f"expected `;` after `END` of model `{name}`", end_span)
            extra = statement[1:]
        if extra:
            self.error(
                "DCML101",
                f"unexpected text after the `END;` of model `{name}`",
                token_span(extra[0]).to(token_span(extra[-1])),
            )
        return end_span

    def statement(self, tokens: list[Token]) -> list[Item]:
        """Parse one statement; repair a missing `;` and go on with the rest of the tokens."""
        items: list[Item] = []
        while tokens:
            if (
                len(tokens) >= 2
                and tokens[0].type in SECTION_KEYWORDS
                and tokens[1].type == "COLON"
                and (len(tokens) == 2 or tokens[2].type == "SEMI")
            ):
                self.error(
                    "DCML206",
                    f"the {tokens[0]} list is empty: declare at least one name, or remove the section",
                    token_span(tokens[0]).to(token_span(tokens[-1])),
                    section=str(tokens[0]),
                )
                items.append(
                    Section(
                        str(tokens[0]),
                        token_span(tokens[0]).to(token_span(tokens[-1])),
                        token_span(tokens[0]),
                        (),
                        None,
                        True,
                    )
                )
                return items
            item, rest = self.parse_prefix(tokens)
            if item is not None:
                items.append(item)
            tokens = rest
        return items

    def parse_prefix(self, tokens: list[Token]) -> tuple[Item | None, list[Token]]:
        """Parse a statement from the start of `tokens`; return it and the tokens left over."""
        try:
            return driver().parse(tokens, "statement"), []
        except NestingTooDeep as e:
            return self.too_deep(tokens, e.span), []
        except ParseError as e:
            error = e
        repaired = self.first_error(tokens, error.index)
        if repaired is not None:
            return self.parse_prefix(repaired)
        found = self.value_error(tokens, error.index)
        if found is not None:
            return found
        index, expected = error.index, set(error.expected)
        if index < len(tokens):
            tok = tokens[index]
            if "SEMI" in expected and index > 0 and tok.type in ("NAME", "DERIV"):
                following = tokens[index + 1] if index + 1 < len(tokens) else None
                # `PARAM : L = 1 r = 2;` lacks a `,`: after a default, `r =` is the next declaration
                new_statement = tok.type == "DERIV" or (
                    following is not None
                    and following.type == "EQUAL"
                    and not any(t.type == "EQUAL" for t in _declaration(tokens, index)[0])
                )
                if tokens[0].type in SECTION_KEYWORDS and not new_statement and "COMMA" in expected:
                    # `ACTION : u w;` — a missing comma, not a missing `;`
                    self.error(
                        "DCML101",
                        f"missing `,` between `{tokens[index - 1]}` and `{tok}` in the {tokens[0]} list",
                        token_span(tok),
                    )
                    comma = Token.new_borrow_pos("COMMA", ",", tokens[index - 1])
                    return self.parse_prefix([*tokens[:index], comma, *tokens[index:]])
                item = self.repaired(tokens[:index])
                if item is not None:
                    return item, tokens[index:]
            self.unexpected(tokens, tok, expected)
            return self.salvage(tokens), []
        if "SEMI" in expected:
            item = self.repaired(tokens)
            if item is not None:
                return item, []
        what = self.context(tokens) or "this statement"
        self.error(
            "DCML101",
            f"{what[0].upper() + what[1:]} is incomplete: expected {expected_words(expected)} after "
            f"{describe_token(tokens[-1])}",
            token_span(tokens[-1]),
        )
        return self.salvage(tokens), []

    def first_error(self, tokens: list[Token], index: int) -> list[Token] | None:
        """The mistakes a newcomer makes first, each reported with the fix: the statement's tokens
        repaired as the message says, to parse again; None when it is none of them."""
        head = tokens[0]
        if head.type == "NAME" and len(tokens) > 1 and tokens[1].type == "COLON":  # `PARAMS : L;`
            keyword = head.value.upper()
            if keyword not in SECTION_KEYWORDS:
                keyword = closest(head.value, SECTION_ORDER) or ""
            if keyword:
                hint = (
                    f"keywords are upper case: write `{keyword}`"
                    if keyword == head.value.upper()
                    else f"`{head}` is not a section keyword; did you mean `{keyword}`?"
                )
                self.error("DCML101", hint, token_span(head))
                return [_retyped(head, keyword, keyword), *tokens[1:]]
        if head.type in SECTION_KEYWORDS and len(tokens) > 2 and tokens[1].type == "EQUAL":  # `ACTION = v, w;`
            fixed = [head, _retyped(tokens[1], "COLON", ":"), *tokens[2:]]
            self.error(
                "DCML101",
                f"a section lists its names after `:`, not `=`: write {quote(_joined(fixed), 60)}",
                token_span(tokens[1]),
            )
            return fixed
        if index >= len(tokens):
            return None
        tok, before = tokens[index], tokens[index - 1] if index else None
        if tok.type == "STAR" and before is not None and before.type == "STAR" and before.end_pos == tok.start_pos:
            example = f"{self.operand(tokens, index - 2, -1)} ^ {self.operand(tokens, index + 1, 1)}"
            self.error(
                "DCML101",
                f"`**` is not an operator in DCML: write powers with `^`, as in `{example}`",
                token_span(before).to(token_span(tok)),
            )
            return [*tokens[: index - 1], _retyped(before, "CARET", "^"), *tokens[index + 1 :]]
        if (
            head.type in SECTION_KEYWORDS
            and tok.type == "SEMI"
            and before is not None
            and before.type == "COMMA"
            and not _declaration(tokens, index)[1]  # not the `,` of limits: `in [1,;`
        ):
            last = f" after `{tokens[index - 2]}`" if index >= 2 else ""
            self.error(
                "DCML101",
                f"the {head} list ends with a name, not `,`: remove the `,`{last} or add the missing name",
                token_span(before),
            )
            return [*tokens[: index - 1], *tokens[index:]]
        return None

    def value_error(self, tokens: list[Token], index: int) -> tuple[Item | None, list[Token]] | None:
        """A mistake in a declaration's default, `periodic` or limits, reported with the form to
        write; the statement salvaged (and the tokens of a next statement the mistake ran into).
        None when the error is not in that part of a declaration."""
        head = tokens[0]
        if head.type not in SECTION_KEYWORDS or SECTIONS[head.type].kind is None:
            return None
        part, depth = _declaration(tokens, index)
        if not part or part[0].type not in ("NAME", "DERIV"):
            return None
        name = part[0].value
        tok = tokens[index] if index < len(tokens) else None
        next_statement = tok is not None and (
            tok.type == "DERIV"
            or (tok.type == "NAME" and index + 1 < len(tokens) and tokens[index + 1].type == "EQUAL" and depth == 0)
        )
        ends = tok is None or tok.type == "SEMI" or next_statement or (tok.type == "COMMA" and depth == 0)
        limits = next((i for i, t in enumerate(part) if i and _keyword(part, i, "in")), None)
        form = f"`{name} periodic in [lower, upper)`" if head.type == "CONFIG" else f"`{name} in [lower, upper]`"
        if limits is not None:
            written = part[limits:]
            closed = depth == 0 and written[-1].type in ("RSQB", "RPAR")
            if closed and tok is not None and tok.type == "NAME" and tok.value not in ("in", "periodic"):
                return None  # `v in [0, 1] w`: a missing `,`, repaired as in any list
            if len(written) == 1 and (tok is None or tok.type != "LSQB"):
                message = f"expected `[` after `in`: write the limits of `{name}` as {form}, or remove `in`"
                span = token_span(written[0])
            elif ends:
                message = f"the limits of `{name}` are incomplete: write them as {form}"
                span = token_span(written[0]).to(token_span(written[-1]))
            elif depth == 0 and tok is not None and (tok.type == "EQUAL" or tok.value in ("in", "periodic")):
                message = f"{describe_token(tok)} after the limits of `{name}`: {_ORDER}"
                span = token_span(tok)
            else:
                message = f"unexpected {describe_token(tok)} in the limits of `{name}`: write them as {form}"
                span = token_span(tok)
        elif part[-1].type == "EQUAL" and ends:
            message = f"expected the default value of `{name}` after `=`: write e.g. `{name} = 1.0`, or remove the `=`"
            span = token_span(part[-1])
        elif tok is not None and depth == 0 and tok.type == "EQUAL" and len(part) > 1:
            message = f"`=` in the wrong place in the declaration of `{name}`: {_ORDER}"
            span = token_span(tok)
        else:
            return None
        self.error("DCML101", message, span)
        if next_statement:
            return self.salvage(tokens[:index]), tokens[index:]
        return self.salvage(tokens), []

    def operand(self, tokens: list[Token], at: int, step: int) -> str:
        """The text of the operand that ends (step -1) or starts (step 1) at `tokens[at]`: a token,
        a parenthesised group or a call; `x` when there is none."""
        if not 0 <= at < len(tokens) or tokens[at].type in ("SEMI", "EQUAL"):
            return "x"
        open_, close = ("RPAR", "LPAR") if step < 0 else ("LPAR", "RPAR")
        end = at
        if tokens[at].type == open_:
            depth = 0
            while 0 <= end < len(tokens):
                depth += {open_: 1, close: -1}.get(tokens[end].type, 0)
                if depth == 0:
                    break
                end += step
            end = max(0, min(end, len(tokens) - 1))
            if step < 0 and end > 0 and tokens[end - 1].type in _CALLEES:
                end -= 1
        elif step > 0 and tokens[at].type in ("MINUS", "PLUS") and at + 1 < len(tokens):
            end = at + 1
        first, last = (tokens[end], tokens[at]) if step < 0 else (tokens[at], tokens[end])
        return self.text[first.start_pos : last.end_pos]

    def repaired(self, tokens: list[Token]) -> Item | None:
        """Parse `tokens` as a statement with the missing `;` added; report the `;`."""
        semi = Token.new_borrow_pos("SEMI", ";", tokens[-1])
        try:
            item = driver().parse([*tokens, semi], "statement")
        except (ParseError, NestingTooDeep):
            return None
        last = token_span(tokens[-1])
        at = Span(last.end_line, last.end_column, last.end_offset, last.end_line, last.end_column, last.end_offset)
        self.error("DCML104", f"expected `;` after {self.context(tokens)}", at)
        return item

    @staticmethod
    def context(tokens: list[Token]) -> str:
        head = tokens[0]
        if head.type in SECTION_KEYWORDS:
            return f"the {head} list"
        target = _equation_target(tokens)
        if target is not None:
            return f"the equation for `{'d(' + target[0] + ')' if target[1] else target[0]}`"
        return ""

    def unexpected(self, tokens: list[Token], tok: Token, expected: set[str]) -> None:
        span = token_span(tok)
        if tokens[0].type in SECTION_KEYWORDS and "NAME" in expected and (tok.type in KEYWORDS or tok.type == "DERIV"):
            self.error(
                "DCML305", f"`{tok}` is a reserved word and cannot be used as a name; rename it", span, name=str(tok)
            )
            return
        if tokens[0].type in SECTION_KEYWORDS:
            expected.discard("DERIV")  # accepted in a list only to report `d` as reserved
        where = self.context(tokens)
        where = f" in {where}" if where else ""
        self.error("DCML101", f"unexpected {describe_token(tok)}{where}; expected {expected_words(expected)}", span)

    def too_deep(self, tokens: list[Token], span: Span) -> Item | None:
        self.error(
            "DCML107",
            f"expression nested too deeply (more than {MAX_DEPTH} levels of parentheses, calls and operators "
            "inside operators); split it into VAR temporaries",
            span,
        )
        return self.salvage(tokens)

    @staticmethod
    def salvage(tokens: list[Token]) -> Item | None:
        """What a broken statement still tells: its declared names (each with what parses of its
        default and limits), or its equation's target."""
        head = tokens[0]
        span = token_span(head).to(token_span(tokens[-1]))
        if head.type in SECTION_KEYWORDS:
            kind = SECTIONS[head.type].kind
            if kind is None:  # PACKAGE declares no names
                return Section(head.type, span, token_span(head), (), None, True)
            decls: list[Decl] = []
            has_colon = len(tokens) > 1 and tokens[1].type == "COLON"  # `ACTION u;` lacks `:`
            colon = tokens[1] if has_colon else Token.new_borrow_pos("COLON", ":", head)
            for chunk in _chunks(tokens[2 if has_colon else 1 :]):
                first = chunk[0]
                if first.type != "NAME":
                    continue
                parsed = _salvage_declaration(head, colon, chunk)
                if parsed is not None:
                    decls.append(parsed)
                elif kind is not Kind.CONST or (len(chunk) > 1 and chunk[1].type == "EQUAL"):
                    decls.append(Decl(str(first), token_span(first), kind))
            return Section(head.type, span, token_span(head), tuple(decls), None, True)
        target = _equation_target(tokens)
        if target is not None:
            name, derivative, name_tok = target
            return Equation(span, name, token_span(name_tok), derivative, None)
        return None


def _salvage_declaration(head: Token, colon: Token, chunk: list[Token]) -> Decl | None:
    """The longest start of one declaration's tokens that parses, cut where a part begins (`=`,
    `periodic`, `in`): `theta periodic in` still gives a periodic `theta`."""
    cuts = [len(chunk)] + [i for i in range(len(chunk) - 1, 0, -1) if chunk[i].value in ("=", "in", "periodic")]
    for cut in cuts:
        part = chunk[:cut]
        try:
            parsed = driver().parse([head, colon, *part, Token.new_borrow_pos("SEMI", ";", part[-1])], "statement")
        except (ParseError, NestingTooDeep):
            continue
        if isinstance(parsed, Section) and len(parsed.decls) == 1:
            return parsed.decls[0]
    return None


_ORDER = "a declaration is written `name = default periodic in [lower, upper]`, in that order (each part optional)"
#: After these tokens a name can stand, so `in` or `periodic` there is a name, not the keyword.
_BEFORE_A_NAME = frozenset({"EQUAL", "COMMA", "COLON", "LPAR", "LSQB", *_OPERATORS})


def _keyword(tokens: list[Token], i: int, word: str) -> bool:
    """Whether `tokens[i]` is the contextual keyword `word` (where no name can stand)."""
    tok = tokens[i]
    return tok.type == "NAME" and tok.value == word and i > 0 and tokens[i - 1].type not in _BEFORE_A_NAME


def _declaration(tokens: list[Token], index: int) -> tuple[list[Token], int]:
    """In a list statement, the tokens of the declaration that `tokens[index]` belongs to, before
    it (from its name on), and the depth of brackets and parentheses open at `tokens[index]`."""
    start, depth = 0, 0
    for i, tok in enumerate(tokens[:index]):
        kind = tok.type
        if kind in ("LPAR", "LSQB"):
            depth += 1
        elif kind in ("RPAR", "RSQB"):
            depth = max(0, depth - 1)
        elif depth == 0 and kind in LIST_PUNCTUATION:
            start = i + 1
    return tokens[start:index], depth


def _chunks(tokens: list[Token]) -> list[list[Token]]:
    """A list's declarations: its tokens cut at the `,` outside brackets and parentheses (`;` dropped)."""
    out: list[list[Token]] = [[]]
    depth = 0
    for tok in tokens:
        kind = tok.type
        if kind in ("LPAR", "LSQB"):
            depth += 1
        elif kind in ("RPAR", "RSQB"):
            depth = max(0, depth - 1)
        if depth == 0 and kind in ("COMMA", "SEMI"):
            out.append([])
        else:
            out[-1].append(tok)
    return [c for c in out if c]


def _terminal(tok: Token) -> str:
    return tok.type


def _retyped(tok: Token, kind: str, value: str | None = None) -> Token:
    """`tok` read as a token of another kind (a repair), at the same place."""
    return Token.new_borrow_pos(kind, tok.value if value is None else value, tok)


def _joined(tokens: list[Token]) -> str:
    """A list statement's tokens as text: `ACTION : v, w;`."""
    out = ""
    for tok in tokens:
        out += ("" if not out or tok.type in ("COMMA", "SEMI") else " ") + tok.value
    return out


def _equation_target(tokens: list[Token]) -> tuple[str, bool, Token] | None:
    types = [t.type for t in tokens[:5]]
    if types[:2] == ["NAME", "EQUAL"]:
        return str(tokens[0]), False, tokens[0]
    if types[:4] == ["DERIV", "LPAR", "NAME", "RPAR"]:  # `d(x)` heads an equation even when its `=` is broken
        return str(tokens[2]), True, tokens[2]
    return None
