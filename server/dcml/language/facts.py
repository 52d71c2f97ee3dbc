"""Per-model facts: what the layers derive from a checked model, computed once per model text.

A model goes through stages (as Langium's documents go through theirs): "parsed" and "checked" are
done by `Analyzer`, which keeps them per document by model text; the table of every later stage,
and of the layer that registers it, is in docs/architecture.md ("A model's lifecycle"), which
`tests/test_docs_truth.py` keeps equal to the stages registered here.

The stages after "checked" live here, in ONE cache shared by every layer (code generation, numeric
evaluation, analysis, the language server). Its key is the model's text (`Model.text`: from the
start of its line, what precedes it there blanked), not its identity or place: a model moved by an
edit elsewhere in the document keeps its facts, an edited model gets new ones, and two equal models
(in two documents, or the same file checked twice) share them. The cache is an LRU of `MAX_MODELS`
model texts, each holding the stages computed for it, and it is thread-safe: the language server
computes on worker threads, and two threads asking for the same stage of the same text wait for one
computation. A failed computation is not kept (every caller sees the exception; the next asks again).

The core registers nothing heavy and imports nothing beyond the standard library: each layer
registers its stages when it is imported (`register(name, compute)`), so asking for "lowered" needs
`dcml.symbolic.stages` imported first. For slow stages on the server, `peek` says whether a stage is
ready without computing it (`DcmlServer.fact` schedules it on a worker and answers `PENDING`).
"""

from __future__ import annotations

import threading
from collections import Counter, OrderedDict
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any, Final

from .model import Model

#: How many model texts the cache holds (each with all its stages); the least recently used goes.
MAX_MODELS: Final = 256


class _Pending:
    """The answer of `peek` for a stage not computed yet (compare with `is PENDING`)."""

    def __repr__(self) -> str:
        return "PENDING"


PENDING: Final = _Pending()


class UnknownStage(KeyError):
    """A stage nobody registered (its layer's module was not imported)."""


class StageConflict(ValueError):
    """A second function registered under a stage's name."""


def _name(compute: Callable) -> str:
    return f"{getattr(compute, '__module__', '?')}.{getattr(compute, '__qualname__', repr(compute))}"


class Facts:
    """The stages registered by the layers, and an LRU of their results by model text."""

    def __init__(self, max_models: int = MAX_MODELS) -> None:
        self.max_models = max_models
        self._stages: dict[str, Callable[[Model], Any]] = {}
        self._entries: OrderedDict[str, dict[str, Any]] = OrderedDict()
        #: (text, stage) → the future of the computation running now, and the thread running it
        self._running: dict[tuple[str, str], tuple[Future, int]] = {}
        self._lock = threading.Lock()
        #: stage → how many times it was computed (for tests and benchmarks, as `Analyzer.reused`)
        self.computed: Counter[str] = Counter()

    # -- stages -----------------------------------------------------------------------------
    def register(self, stage: str, compute: Callable[[Model], Any]) -> str:
        """Make `stage` computable: `compute(model)` derives it from a checked model (and may ask
        for other stages). A stage has one function: registering the same one again does nothing
        (a module imported twice), another one for the same name is refused (`StageConflict`),
        since two layers would otherwise replace each other's results silently."""
        with self._lock:
            known = self._stages.get(stage)
            if known is not None and known is not compute:
                raise StageConflict(
                    f"stage {stage!r} is already registered by {_name(known)}; {_name(compute)} cannot register it "
                    "again: give the new stage a name of its own"
                )
            self._stages[stage] = compute
        return stage

    def registered(self, stage: str) -> bool:
        return stage in self._stages

    # -- results ----------------------------------------------------------------------------
    def peek(self, model: Model, stage: str) -> Any:
        """The stage's result if it is ready, else `PENDING` (never computes)."""
        self._compute_of(stage)
        if not model.text:
            return PENDING
        with self._lock:
            entry = self._entries.get(model.text)
            if entry is None or stage not in entry:
                return PENDING
            self._entries.move_to_end(model.text)
            return entry[stage]

    def get(self, model: Model, stage: str) -> Any:
        """The stage's result, computed on this thread if nobody has (or is computing) it."""
        compute = self._compute_of(stage)
        text = model.text
        if not text:  # a model built without its text (not by `Analyzer`): nothing to key it by
            with self._lock:
                self.computed[stage] += 1
            return compute(model)
        key = (text, stage)
        with self._lock:
            entry = self._entries.get(text)
            if entry is not None and stage in entry:
                self._entries.move_to_end(text)
                return entry[stage]
            running = self._running.get(key)
            if running is None:
                future: Future = Future()
                self._running[key] = (future, threading.get_ident())
            elif running[1] == threading.get_ident():
                raise RuntimeError(f"stage {stage!r} needs itself for model `{model.name}`")
        if running is not None:  # another thread computes it: wait for that one
            return running[0].result()
        try:
            value = compute(model)
        except BaseException as exc:
            with self._lock:
                del self._running[key]
            future.set_exception(exc)
            raise
        with self._lock:
            del self._running[key]
            self.computed[stage] += 1
            self._entries.setdefault(text, {})[stage] = value
            self._entries.move_to_end(text)
            while len(self._entries) > self.max_models:
                self._entries.popitem(last=False)
        future.set_result(value)
        return value

    def discard(self, text: str, stage: str | None = None) -> None:
        """Forget a stage (or every stage) of the model with this text: an editor's model replaced
        by an edit, that nobody will ask for again. A computation running for it still completes."""
        with self._lock:
            entry = self._entries.get(text)
            if entry is not None and stage is not None:
                entry.pop(stage, None)
            if entry is not None and (stage is None or not entry):
                del self._entries[text]

    def __len__(self) -> int:
        """How many model texts are held."""
        return len(self._entries)

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()
            self.computed.clear()

    def _compute_of(self, stage: str) -> Callable[[Model], Any]:
        try:
            return self._stages[stage]
        except KeyError:
            raise UnknownStage(f"no stage {stage!r} is registered (import the layer that provides it)") from None


#: The one cache of the process.
FACTS: Final = Facts()
register = FACTS.register
get = FACTS.get
peek = FACTS.peek

__all__ = ["FACTS", "MAX_MODELS", "PENDING", "Facts", "StageConflict", "UnknownStage", "get", "peek", "register"]
