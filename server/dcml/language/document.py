"""Whole documents: split into models, parse and check each, reuse unchanged ones.

`Analyzer.analyze` is the entry point for the front ends (`check_bytes`, for `dcml-check`, which
needs only the diagnostics, analyses each model and drops it). It keeps the checked model of every
model text it has seen in the previous call, so re-analysing a document after an edit only parses
and checks the models whose text changed; the others are moved to their new origin. What the
layers derive from a checked model is kept once per model text by `facts`.

A text is read once through `lines.normalise` (a lone `\\r` is a line break, as in the editor):
`Document.text` is that text, with the offsets of the text given; `Document.ending` the line
break the text given had (`lines.ending`), for edits that write new lines.
"""

from __future__ import annotations

import gc
from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property

from .checker import check
from .diagnostics import Diagnostic
from .lines import LineIndex, ending, normalise
from .model import Model, Occurrence, Origin
from .parser import parse_model
from .positions import Span
from .splitter import Chunk, resplit, split


@dataclass(frozen=True)
class Document:
    text: str
    models: tuple[Model, ...]
    diagnostics: tuple[Diagnostic, ...]
    #: the line break of the text as given (`lines.ending`): `\r` for a CR-only text, whose
    #: `text` reads each as `\n`
    ending: str = "\n"

    @property
    def has_errors(self) -> bool:
        return any(d.is_error for d in self.diagnostics)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.is_error]

    def model(self, name: str | None = None) -> Model:
        """The model called `name`, or the only model when `name` is None."""
        if name is None:
            if len(self.models) != 1:
                names = ", ".join(m.name for m in self.models)
                raise KeyError(f"the document has {len(self.models)} models ({names}): name one")
            return self.models[0]
        for m in self.models:
            if m.name == name:
                return m
        raise KeyError(f"no model `{name}` in the document; it has: {', '.join(m.name for m in self.models)}")

    @cached_property
    def _model_starts(self) -> list[int]:
        return [m.absolute(m.span).offset for m in self.models]

    def model_at(self, offset: int) -> Model | None:
        """The model whose text contains `offset` (absolute)."""
        i = bisect_right(self._model_starts, offset) - 1
        if i >= 0 and self.models[i].contains(offset):
            return self.models[i]
        return None

    def occurrence_at(self, offset: int) -> tuple[Model, Occurrence] | None:
        model = self.model_at(offset)
        if model is None:
            return None
        occ = model.occurrence_at(offset)
        return None if occ is None else (model, occ)


@dataclass(frozen=True, slots=True)
class _Analysed:
    model: Model | None
    diagnostics: tuple[Diagnostic, ...]  # relative to the model's origin


class Analyzer:
    """Analyses documents, reusing the work of the previous call for unchanged models."""

    def __init__(self) -> None:
        self._cache: dict[str, _Analysed] = {}
        self._split: tuple[str, list[Chunk], list[Diagnostic]] | None = None  # the last text's split
        #: id(chunk) of the last split → (text key, analysis, placed model, placed diagnostics)
        self._placed: dict[int, tuple[str, _Analysed, Model | None, tuple[Diagnostic, ...]]] = {}
        self.reused = 0  # models taken from the cache in the last call (for tests and benchmarks)

    def analyze_bytes(self, data: bytes) -> Document:
        """Analyse a file's bytes: decoded as UTF-8 (see `decode`); an invalid byte gives one
        DCML109, and its replacement character no second "stray character" report."""
        text, problems = decode(data)
        document = self.analyze(text)
        if not problems:
            return document
        diagnostics = _with_decoding(document.text, problems, document.diagnostics)
        return Document(document.text, document.models, diagnostics, document.ending)

    def analyze(self, text: str) -> Document:
        eol = ending(text) if "\r" in text else "\n"
        text = normalise(text)
        collecting = gc.isenabled()
        gc.disable()  # parsing allocates many small objects; the cyclic collector would double its cost
        try:
            return self._analyze(text, eol)
        finally:
            if collecting:
                gc.enable()

    def _analyze(self, text: str, eol: str) -> Document:
        if self._split is None:
            chunks, split_diagnostics = split(text)
        else:
            chunks, split_diagnostics = resplit(*self._split, text)
        self._split = (text, chunks, split_diagnostics)
        diagnostics = list(split_diagnostics)
        cut = next((d.span.offset for d in diagnostics if d.code == "DCML102"), None)
        old, new = self._cache, {}
        placed_before, placed = self._placed, {}
        models: list[Model] = []
        self.reused = 0
        for chunk in chunks:
            key = chunk.text(text) if id(chunk) not in placed_before else None
            if key is None:  # the same chunk object: resplit kept it, text and place unchanged
                key, analysed, model, shifted = placed_before[id(chunk)]
                self.reused += 1
            else:
                analysed = new.get(key) or old.get(key)
                if analysed is None:
                    analysed = _analyse_model(key)
                else:
                    self.reused += 1
                origin = Origin(chunk.line, chunk.line_start)
                shifted = _placed_diagnostics(analysed, origin, chunk.end == cut)
                model = analysed.model.moved(origin) if analysed.model is not None else None
            new[key] = analysed
            placed[id(chunk)] = (key, analysed, model, shifted)
            diagnostics.extend(shifted)
            if model is not None:
                models.append(model)
        self._placed = placed
        self._cache = new
        names = [(m.name, m.absolute(m.syntax.name_span)) for m in models]
        return Document(text, tuple(models), _finished(diagnostics, names, bool(chunks)), eol)


def check_bytes(data: bytes) -> tuple[Diagnostic, ...]:
    """`Analyzer().analyze_bytes(data).diagnostics`, without keeping the models: each is analysed
    and dropped at once, so that memory stays a small multiple of the text (a CLI checking big
    files needs the diagnostics only)."""
    text, problems = decode(data)
    text = normalise(text)
    collecting = gc.isenabled()
    gc.disable()
    try:
        chunks, split_diagnostics = split(text)
        diagnostics = list(split_diagnostics)
        cut = next((d.span.offset for d in diagnostics if d.code == "DCML102"), None)
        names: list[tuple[str, Span]] = []
        for chunk in chunks:
            analysed = _analyse_model(chunk.text(text))
            origin = Origin(chunk.line, chunk.line_start)
            diagnostics.extend(_placed_diagnostics(analysed, origin, chunk.end == cut))
            if analysed.model is not None:
                name_span = analysed.model.syntax.name_span
                names.append((analysed.model.name, name_span.shifted(origin.line, origin.offset)))
        found = _finished(diagnostics, names, bool(chunks))
    finally:
        if collecting:
            gc.enable()
    return _with_decoding(text, problems, found) if problems else found


def _placed_diagnostics(analysed: _Analysed, origin: Origin, cut_off: bool) -> tuple[Diagnostic, ...]:
    """A model's diagnostics at its place in the document."""
    shifted = tuple(d.shifted(origin.line, origin.offset) for d in analysed.diagnostics)
    if cut_off:  # cut off by an unterminated `/*`: its missing `END;` is that comment's
        shifted = tuple(d for d in shifted if d.code != "DCML103")
    return shifted


def _finished(diagnostics: list[Diagnostic], names: list[tuple[str, Span]], has_models: bool) -> tuple[Diagnostic, ...]:
    """The document's diagnostics, with those about the document as a whole, sorted."""
    _check_model_names(names, diagnostics)
    if not has_models and not any(d.code in ("DCML102", "DCML106") for d in diagnostics):
        diagnostics.append(
            Diagnostic.make(
                "DCML108",
                "the document has no model: a DCML file holds one or more `BEGIN Name … END;` blocks",
                Span(0, 0, 0, 0, 0, 0),
            )
        )
    diagnostics.sort(key=lambda d: (d.span.offset, d.code))
    return tuple(diagnostics)


def _with_decoding(text: str, problems: list[Diagnostic], diagnostics) -> tuple[Diagnostic, ...]:
    """The decoding problems first; a replacement character gives no second "stray" report."""
    rest = tuple(
        d
        for d in diagnostics
        if not (d.code == "DCML105" and set(text[d.span.offset : d.span.end_offset]) <= {"\ufffd"})
    )
    return tuple(problems) + rest


def _analyse_model(text: str) -> _Analysed:
    syntax, syntax_diagnostics = parse_model(text)
    if syntax is None:
        return _Analysed(None, tuple(syntax_diagnostics))
    model = check(syntax, syntax_diagnostics, text)
    return _Analysed(model, model.diagnostics)


def _check_model_names(names: list[tuple[str, Span]], diagnostics: list[Diagnostic]) -> None:
    """`names`: each model's name and the absolute span of it."""
    seen: dict[str, Span] = {}
    for name, span in names:
        if not name:
            continue
        first = seen.get(name)
        if first is None:
            seen[name] = span
            continue
        diagnostics.append(
            Diagnostic.make(
                "DCML201",
                f"a model named `{name}` is already defined on line {first.line + 1}; model names are unique in a "
                "document",
                span,
                name=name,
            )
        )


def analyze(text: str) -> Document:
    """Analyse a document once (no reuse across calls)."""
    return Analyzer().analyze(text)


def decode(data: bytes) -> tuple[str, list[Diagnostic]]:
    """Decode a file's bytes as UTF-8 (a BOM is dropped); invalid bytes become U+FFFD and one
    diagnostic names the first of them."""
    try:
        return data.decode("utf-8-sig"), []
    except UnicodeDecodeError as e:
        text = data.decode("utf-8-sig", errors="replace")
        body = e.object  # the bytes after the BOM: e.start counts from there
        good = len(body[: e.start].decode("utf-8", errors="replace"))
        span = LineIndex(text).span(good, good + 1)
        return text, [
            Diagnostic.make("DCML109", f"byte 0x{body[e.start]:02x} is not valid UTF-8; save the file as UTF-8", span)
        ]
