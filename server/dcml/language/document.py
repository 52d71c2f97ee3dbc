"""Whole documents: split into models, parse and check each, reuse unchanged ones.

`Analyzer.analyze` is the entry point for every front end. It keeps the checked model of every
model text it has seen in the previous call, so re-analysing a document after an edit only parses
and checks the models whose text changed; the others are moved to their new origin.
"""

from __future__ import annotations

import gc
from bisect import bisect_right
from dataclasses import dataclass
from functools import cached_property

from .checker import check
from .diagnostics import Diagnostic
from .model import Model, Occurrence, Origin
from .parser import parse_model
from .positions import Span
from .splitter import Chunk, resplit, split


@dataclass(frozen=True)
class Document:
    text: str
    models: tuple[Model, ...]
    diagnostics: tuple[Diagnostic, ...]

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
        rest = tuple(
            d
            for d in document.diagnostics
            if not (d.code == "DCML105" and set(text[d.span.offset : d.span.end_offset]) <= {"\ufffd"})
        )
        return Document(text, document.models, tuple(problems) + rest)

    def analyze(self, text: str) -> Document:
        collecting = gc.isenabled()
        gc.disable()  # parsing allocates many small objects; the cyclic collector would double its cost
        try:
            return self._analyze(text)
        finally:
            if collecting:
                gc.enable()

    def _analyze(self, text: str) -> Document:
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
                shifted = tuple(d.shifted(origin.line, origin.offset) for d in analysed.diagnostics)
                if chunk.end == cut:  # cut off by an unterminated `/*`: its missing `END;` is that comment's
                    shifted = tuple(d for d in shifted if d.code != "DCML103")
                model = analysed.model.moved(origin) if analysed.model is not None else None
            new[key] = analysed
            placed[id(chunk)] = (key, analysed, model, shifted)
            diagnostics.extend(shifted)
            if model is not None:
                models.append(model)
        self._placed = placed
        self._cache = new
        _check_model_names(models, diagnostics)
        if not chunks and not any(d.code in ("DCML102", "DCML106") for d in diagnostics):
            diagnostics.append(
                Diagnostic.make(
                    "DCML108",
                    "the document has no model: a DCML file holds one or more `BEGIN Name … END;` blocks",
                    Span(0, 0, 0, 0, 0, 0),
                )
            )
        diagnostics.sort(key=lambda d: (d.span.offset, d.code))
        return Document(text, tuple(models), tuple(diagnostics))


def _analyse_model(text: str) -> _Analysed:
    syntax, syntax_diagnostics = parse_model(text)
    if syntax is None:
        return _Analysed(None, tuple(syntax_diagnostics))
    model = check(syntax, syntax_diagnostics, text)
    return _Analysed(model, model.diagnostics)


def _check_model_names(models: list[Model], diagnostics: list[Diagnostic]) -> None:
    seen: dict[str, Model] = {}
    for model in models:
        if not model.name:
            continue
        first = seen.get(model.name)
        if first is None:
            seen[model.name] = model
            continue
        line = first.absolute(first.syntax.name_span).line + 1
        diagnostics.append(
            Diagnostic.make(
                "DCML201",
                f"a model named `{model.name}` is already defined on line {line}; model names are unique in a document",
                model.absolute(model.syntax.name_span),
                name=model.name,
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
        good = body[: e.start].decode("utf-8", errors="replace")
        line = good.count("\n")
        column = len(good) - (good.rfind("\n") + 1)
        span = Span(line, column, len(good), line, column + 1, len(good) + 1)
        return text, [
            Diagnostic.make("DCML109", f"byte 0x{body[e.start]:02x} is not valid UTF-8; save the file as UTF-8", span)
        ]
