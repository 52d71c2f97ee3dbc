"""Quick fixes as plain text edits (absolute offsets), one list per diagnostic.

Edits keep the user's layout: a new section goes on its own line after the section that precedes it
in the paper's order, a removed statement takes its line with it when nothing else is on it, and
reordering moves each section together with the comments above it. Removing a name removes only
the comments that are its own (see `remove_declaration`); every other comment stays, verbatim.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass

from ..builtins import SECTION_ORDER, SECTIONS, Kind
from ..codes import UNUSED_CODES
from ..diagnostics import Diagnostic
from ..document import Document
from ..lines import LineIndex
from ..model import Model
from ..parser import clean_doc
from ..positions import Span
from ..syntax import Decl, Equation, Item, Section
from .describe import undeclared_uses
from .editor_lexer import T, Token, code_tokens, tokens


@dataclass(frozen=True)
class Edit:
    start: int
    end: int
    text: str


@dataclass(frozen=True)
class Fix:
    title: str
    edits: tuple[Edit, ...]
    diagnostic: Diagnostic | None = None
    preferred: bool = False


def fixes(document: Document, start: int, end: int) -> list[Fix]:
    """The fixes for every diagnostic that touches [start, end]."""
    found: list[Fix] = []
    for diag in document.diagnostics:
        if diag.span.end_offset >= start and diag.span.offset <= end:
            found.extend(fixes_for(document, diag))
    return found


def fixes_for(document: Document, diag: Diagnostic) -> list[Fix]:
    """The fixes for `diag`, in the document's own line break (`Document.ending`): a new line is
    written with it, and in a CR-only text, which the core reads with `\n`s, the pieces of the text
    a fix moves or keeps get their `\r`s back."""
    found = _fixes_for(document, diag)
    if document.ending != "\r":
        return found
    return [
        dataclasses.replace(
            fix, edits=tuple(dataclasses.replace(e, text=e.text.replace("\n", "\r")) for e in fix.edits)
        )
        for fix in found
    ]


def _fixes_for(document: Document, diag: Diagnostic) -> list[Fix]:
    model = document.model_at(diag.span.offset)
    text, eol = document.text, document.ending
    code, data = diag.code, diag.data
    found: list[Fix] = []
    if code in ("DCML302", "DCML306") and data.get("suggestion"):
        edit = Edit(diag.span.offset, diag.span.end_offset, data["suggestion"])
        found.append(Fix(f"Change to `{data['suggestion']}`", (edit,), diag, preferred=True))
    if code == "DCML104":
        found.append(Fix("Insert `;`", (Edit(diag.span.end_offset, diag.span.end_offset, ";"),), diag, True))
    if code == "DCML103":
        if "model" in data:
            edit = Edit(diag.span.end_offset, diag.span.end_offset, f"{eol}END;")
        else:
            start = _line_start(text, diag.span.offset)
            edit = Edit(start, start, f"END;{eol}{eol}")
        found.append(Fix("Insert `END;`", (edit,), diag, True))
    if model is None:
        return found
    if code == "DCML302" and data.get("name"):
        kinds = undeclared_uses(model, text).get(data["name"], frozenset(Kind))
        for kind in Kind:
            if kind in kinds:
                found.append(declare(document, model, data["name"], kind, diag))
    elif code in UNUSED_CODES and data.get("name") in model.symbols:
        found.append(remove_declaration(document, model, model.symbols[data["name"]], diag))
    elif code == "DCML405" and data.get("name"):
        found.append(add_equation(document, model, data["name"], True, diag))
        found.append(add_equation(document, model, data["name"], False, diag))
    elif code == "DCML407" and data.get("name"):
        found.append(add_equation(document, model, data["name"], False, diag))
    elif code == "DCML207":
        fix = reorder_sections(document, model, diag)
        if fix is not None:
            found.append(fix)
    elif code == "DCML707" and data.get("name") in model.symbols:
        decl = model.symbols[data["name"]]
        if not decl.periodic:
            found.append(mark_periodic(document, model, decl, diag))
    elif code == "DCML709" and data.get("name") in model.symbols:
        fix = remove_periodic(document, model, model.symbols[data["name"]], diag)
        if fix is not None:
            found.append(fix)
    elif code == "DCML206":
        section = _item_at(model, diag.span.offset)
        if isinstance(section, Section):
            span = model.absolute(section.span)
            edit = _remove_statement(text, span.offset, span.end_offset)
            found.append(Fix(f"Remove the empty {section.keyword} section", (edit,), diag))
    return found


# -- declare -------------------------------------------------------------------------------------


def declare(document: Document, model: Model, name: str, kind: Kind, diag: Diagnostic | None = None) -> Fix:
    text = document.text
    entry = f"{name} = 0" if kind is Kind.CONST else name
    title = f"Declare `{name}` as {kind.noun} ({kind.value})"
    section = next((i for i in model.syntax.items if isinstance(i, Section) and i.keyword == kind.value), None)
    if section is not None:
        span = model.absolute(section.span)
        if text[span.end_offset - 1 : span.end_offset] == ";":
            pos = span.end_offset - 1
            while pos > span.offset and text[pos - 1] in " \t":
                pos -= 1
            sep = ", " if section.decls else " "
            return Fix(title, (Edit(pos, pos, sep + entry),), diag)
        if section.decls:
            pos = _entry_end(text, model, section.decls[-1])
            return Fix(title, (Edit(pos, pos, ", " + entry),), diag)
    # after the last section that comes before this one in the paper's order (else after the header)
    rank = SECTIONS[kind.value].rank
    before = [i for i in model.syntax.items if isinstance(i, Section) and i.rank < rank]
    anchor = max(before, key=lambda i: (i.rank, i.span.offset), default=None)
    pos, indent = _after(document, model, anchor)
    return Fix(title, (Edit(pos, pos, f"{document.ending}{indent}{kind.value} : {entry};"),), diag)


# -- remove ----------------------------------------------------------------------------------------


def remove_declaration(document: Document, model: Model, decl: Decl, diag: Diagnostic | None = None) -> Fix:
    """Remove an unused name, and a variable's equation with it.

    Comments are kept, verbatim and in place, unless they clearly belong to what goes: the name's
    doc comment (`/** … */` right before it), comments inside a removed entry or statement, and
    the comments after it on its line when nothing else of the model stands on that line
    (`v, // speed` one name per line). A comment after `;` that several names share stays. Removing
    the last name of a list puts the `;` where the comma before it was, so that a comment after
    the previous name stays after the statement. A line left empty by the removal goes too."""
    text = document.text
    section = next(
        i for i in model.syntax.items if isinstance(i, Section) and any(d.span == decl.span for d in i.decls)
    )
    whole = model.absolute(model.span)
    removal = _Removal(text, list(tokens(text, whole.offset, whole.end_offset)), whole.end_offset)
    if len(section.decls) == 1:
        removal.statement(model.absolute(section.span))
    else:
        removal.entry(model, section, decl)
    if decl.kind is Kind.VAR:
        for eq in model.equations:
            if eq.target == decl.name:
                removal.statement(model.absolute(eq.span))
    title = f"Remove unused {decl.kind.noun} `{decl.name}`"
    if decl.kind is Kind.VAR and any(eq.target == decl.name for eq in model.equations):
        title += " and its equation"
    return Fix(title, removal.edits(), diag, preferred=True)


_GONE = "\0"  # marks where a removed token stood, while the white space around it is decided


class _Removal:
    """Tokens (comments included) to remove or replace, turned into edits that keep the layout."""

    def __init__(self, text: str, toks: list[Token], end: int) -> None:
        self.text, self.toks, self.end = text, toks, end
        self.gone: set[int] = set()
        self.replaced: dict[int, str] = {}
        self.line = LineIndex(text).line

    def index(self, offset: int) -> int:
        return next(i for i, t in enumerate(self.toks) if t.start == offset)

    def entry(self, model: Model, section: Section, decl: Decl) -> None:
        """One name of a list, its doc comment and one comma (or the `;` moves onto the comma)."""
        decls = section.decls
        span = model.absolute(section.span)
        own = {d.span: self._entry(model, d) for d in decls}
        first, last = own[decl.span]
        k = next(k for k, d in enumerate(decls) if d.span == decl.span)
        docs = {self._doc(f) for f, _ in own.values()} - {None}
        self.gone.update(range(first, last + 1))
        if (doc := self._doc(first)) is not None:
            self.gone.add(doc)
        punctuation = {
            i for i, t in enumerate(self.toks) if span.offset <= t.start < span.end_offset and t.type is T.PUNCT
        }
        punctuation.add(self.index(model.absolute(section.keyword_span).offset))
        if k < len(decls) - 1:
            self.gone.add(self._next_code(last))
        else:
            comma = self._next_code(own[decls[k - 1].span][1])
            semicolon = self._next_code(last)
            if self.toks[semicolon].text == ";" and span.offset <= self.toks[semicolon].start < span.end_offset:
                self.replaced[comma] = ";"
                self.gone.add(semicolon)
            else:
                self.gone.add(comma)
        self._trailing(last, set(range(first, last + 1)) | punctuation, docs)

    def statement(self, span: Span) -> None:
        """A whole statement, with the comments inside it."""
        inside = {i for i, t in enumerate(self.toks) if span.offset <= t.start < span.end_offset}
        if not inside:
            return
        self.gone.update(inside)
        self._trailing(max(inside), inside, set())

    def _trailing(self, last: int, allowed: set[int], keep: set[int | None]) -> None:
        """The comments after token `last` on its line, when that line holds no other code."""
        line = self.line(self.toks[last].end)
        on_line = [i for i, t in enumerate(self.toks) if self.line(t.start) == line]
        if any(self.toks[i].type is not T.COMMENT and i not in allowed for i in on_line):
            return
        self.gone.update(i for i in on_line if i > last and self.toks[i].type is T.COMMENT and i not in keep)

    def _entry(self, model: Model, decl: Decl) -> tuple[int, int]:
        """First and last token of a list entry (a constant's value included)."""
        first = self.index(model.absolute(decl.span).offset)
        end = _entry_end(self.text, model, decl)
        last = max(i for i in range(first, len(self.toks)) if self.toks[i].end <= end)
        return first, last

    def _doc(self, first: int) -> int | None:
        """The doc comment right before a name, as the parser attaches it (an empty one documents nothing)."""
        if first == 0:
            return None
        before = self.toks[first - 1]
        body = before.text[3:-2] if before.text.startswith("/**") and before.text != "/**/" else ""
        return first - 1 if before.type is T.COMMENT and clean_doc(body) else None

    def _next_code(self, i: int) -> int:
        return next(j for j in range(i + 1, len(self.toks)) if self.toks[j].type is not T.COMMENT)

    def edits(self) -> tuple[Edit, ...]:
        found: list[Edit] = []
        kept = [i for i in range(len(self.toks)) if i not in self.gone]
        for a, b in itertools.pairwise([*kept, None]):
            if a in self.replaced:
                found.append(Edit(self.toks[a].start, self.toks[a].end, self.replaced[a]))
            gone = self.toks[a + 1 : b] if b is not None else self.toks[a + 1 :]
            if gone:
                end = self.toks[b].start if b is not None else max(self.end, gone[-1].end)
                left = self.replaced.get(a, self.toks[a].text)
                right = self.toks[b].text if b is not None else ""
                joined = bool(left and right) and _word(left[-1]) and _word(right[0])
                found.append(Edit(self.toks[a].end, end, self._gap(self.toks[a].end, end, gone, joined)))
        merged: list[Edit] = []
        for edit in found:
            if merged and merged[-1].end == edit.start:
                merged[-1] = Edit(merged[-1].start, edit.end, merged[-1].text + edit.text)
            else:
                merged.append(edit)
        return tuple(merged)

    def _gap(self, start: int, end: int, gone: list[Token], joined: bool) -> str:
        """The white space left between two kept tokens once `gone` (between them) is removed: on
        one line, the space before the first removed token (else the one after the last); across
        lines, the lines that held only removed tokens disappear, the others stay."""
        pieces, pos = [], start
        for t in gone:
            pieces.append(self.text[pos : t.start])
            pos = t.end
        pieces.append(self.text[pos:end])
        marked = _GONE.join(pieces)
        if "\n" not in marked:
            gap = pieces[0] or pieces[-1]
            return gap or (" " if joined else "")
        head, *middle, tail = marked.split("\n")
        if _GONE in head:  # the rest of the kept token's line: no trailing blanks
            head = "\r" if head.endswith("\r") else ""
        lines, dropped = [head], False
        for line in middle:
            if _GONE in line:
                dropped = True
            elif not (dropped and not line.strip() and len(lines) > 1 and not lines[-1].strip()):
                lines.append(line)  # (a blank line on both sides of removed lines is kept once)
                dropped = False
        return "\n".join([*lines, tail.split(_GONE, 1)[0]])


def _word(ch: str) -> bool:
    return ch.isalnum() or ch == "_"


def _entry_end(text: str, model: Model, decl: Decl) -> int:
    """Where a list entry ends: after a constant's value, a default, `periodic` or the limits."""
    end = model.absolute(decl.span).end_offset
    if decl.bounds is not None:
        return model.absolute(decl.bounds.span).end_offset
    if decl.periodic_span is not None:
        return model.absolute(decl.periodic_span).end_offset
    if decl.default is not None:
        return model.absolute(decl.default.span).end_offset
    if decl.kind is not Kind.CONST:
        return end
    for tok in code_tokens(text, end, min(len(text), end + 200)):
        if tok.text in ("=", "+", "-"):
            continue
        return tok.end if tok.type is T.NUMBER else end
    return end


def mark_periodic(document: Document, model: Model, decl: Decl, diag: Diagnostic | None = None) -> Fix:
    """`theta` -> `theta periodic`: the word goes after the name (and a default, were there one),
    before any limits, the order of a declaration."""
    at = model.absolute(decl.default.span if decl.default is not None else decl.span).end_offset
    return Fix(f"Mark `{decl.name}` periodic", (Edit(at, at, " periodic"),), diag, preferred=True)


def remove_periodic(document: Document, model: Model, decl: Decl, diag: Diagnostic | None = None) -> Fix | None:
    """`phi periodic in [-0.6, 0.6)` -> `phi in [-0.6, 0.6]`: the range becomes a closed limit (a
    half-open interval is only a periodic name's, DCML708)."""
    if decl.periodic_span is None:
        return None
    text = document.text
    word = model.absolute(decl.periodic_span)
    if text[word.offset : word.end_offset] != "periodic":
        return None
    start = word.offset
    while start > 0 and text[start - 1] in " \t":
        start -= 1
    edits = [Edit(start, word.end_offset, "")]
    if decl.bounds is not None and decl.bounds.upper_open:
        close = model.absolute(decl.bounds.span).end_offset - 1
        if text[close : close + 1] == ")":
            edits.append(Edit(close, close + 1, "]"))
    return Fix(f"Remove `periodic`: limit `{decl.name}` instead of wrapping it", tuple(edits), diag, preferred=True)


# -- equations -------------------------------------------------------------------------------------


def add_equation(document: Document, model: Model, name: str, derivative: bool, diag: Diagnostic | None = None) -> Fix:
    items = _items(model)
    equations = [i for i in items if isinstance(i, Equation)]
    anchor = equations[-1] if equations else (items[-1] if items else None)
    pos, indent = _after(document, model, anchor)
    label = f"d({name})" if derivative else name
    what = "a differential" if derivative else "an algebraic"
    if model.symbols.get(name) is not None and model.symbols[name].kind is Kind.VAR:
        title = f"Add the equation `{label} = …;`"
    else:
        title = f"Add {what} equation `{label} = …;`"
    return Fix(title, (Edit(pos, pos, f"{document.ending}{indent}{label} = 0;"),), diag, preferred=derivative)


# -- reorder ---------------------------------------------------------------------------------------


def reorder_sections(document: Document, model: Model, diag: Diagnostic | None = None) -> Fix | None:
    """Sections in the paper's order, then the equations; each item moves with the comments above it."""
    text = document.text
    items = _items(model)
    ordered = sorted(items, key=lambda item: item.rank)
    if ordered == items:
        return None
    start = _after_point(text, model.absolute(model.syntax.name_span).end_offset)
    chunks: dict[int, str] = {}
    previous = start
    for item in items:
        end = _after_point(text, model.absolute(item.span).end_offset)
        chunk = text[previous:end]
        chunks[id(item)] = chunk if chunk[:1].isspace() else " " + chunk
        previous = end
    new = "".join(chunks[id(item)] for item in ordered)
    return Fix(
        "Reorder sections (" + ", ".join(SECTION_ORDER) + ", then equations)", (Edit(start, previous, new),), diag
    )


# -- text helpers ----------------------------------------------------------------------------------


def _items(model: Model) -> list[Item]:
    return sorted(model.syntax.items, key=lambda i: i.span.offset)


def _item_at(model: Model, offset: int) -> Item | None:
    for item in model.syntax.items:
        if model.absolute(item.span).contains(offset):
            return item
    return None


def _line_start(text: str, pos: int) -> int:
    return text.rfind("\n", 0, pos) + 1


def _line_end(text: str, pos: int) -> int:
    """The end of the line holding `pos`: before its line break (the `\r` of a `\r\n` too)."""
    end = text.find("\n", pos)
    if end < 0:
        return len(text)
    return end - 1 if end > pos and text[end - 1] == "\r" else end


def _blank_or_comment(rest: str) -> bool:
    rest = rest.strip()
    return not rest or rest.startswith("//") or (rest.startswith("/*") and rest.endswith("*/"))


def _after_point(text: str, end: int) -> int:
    """Where to insert after something ending at `end`: the end of its line when only a comment follows."""
    line_end = _line_end(text, end)
    return line_end if _blank_or_comment(text[end:line_end]) else end


def _indent(text: str, pos: int) -> str:
    start = _line_start(text, pos)
    line = text[start:pos]
    return line[: len(line) - len(line.lstrip())]


def _after(document: Document, model: Model, anchor: Item | None) -> tuple[int, str]:
    """Insertion point and indentation for a new line after `anchor` (after the header if None)."""
    text = document.text
    if anchor is not None:
        span = model.absolute(anchor.span)
        return _after_point(text, span.end_offset), _indent(text, span.offset)
    items = _items(model)
    indent = _indent(text, model.absolute(items[0].span).offset) if items else ""
    return _after_point(text, model.absolute(model.syntax.name_span).end_offset), indent


def _remove_statement(text: str, start: int, end: int) -> Edit:
    """Remove [start, end), and its whole line when nothing else stands on it."""
    line_start, line_end = _line_start(text, start), _line_end(text, end)
    if not text[line_start:start].strip() and not text[end:line_end].strip():
        after = text.find("\n", line_end)  # the line break goes too
        return Edit(line_start, len(text) if after < 0 else after + 1, "")
    return Edit(start, end, "")
