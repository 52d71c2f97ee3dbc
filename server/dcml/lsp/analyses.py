"""Each model's control analysis for the model hover and the verdict lens, computed off the event
loop: in a child process (`analysis_process`), or, as a fallback, on the server's stages thread (the
"analysed" stage of `dcml.language.facts`, registered by the analysis layer).

Once a document's diagnostics are published and the typing pauses, its new models without errors
are asked for (once per model text), and hovering a model asks for its own at once; when one is
ready, the client is asked to refresh its code lenses (if it can be). Results are looked up by
model text, so an edited model never shows its old text's result: it is "analysing…" until its
own is ready, and the analysis of the text it replaced is cancelled (in the child: dropped if
queued, the child killed if it is busy with it; see `analysis_process`).

The child is the normal place: SymPy is pure Python, and on a thread of the server it would hold
the interpreter lock that hover, completion and diagnostics need. The thread is used when no child
process can be started (`analysis_process.CannotStart`: said in the log), or when `IN_PROCESS` is
set (a test's in-process stage). Without SymPy, nothing is said about analysis at all."""

from __future__ import annotations

import asyncio
import functools
import importlib.util
from collections import Counter, OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Final

from ..language import facts
from ..language.facts import PENDING
from ..language.model import Model
from .analysis_process import AnalysisProcess, CannotStart, Failed, Lost, Unavailable

if TYPE_CHECKING:
    from ..language.document import Document
    from .server import DcmlServer

STAGE: Final = "analysed"
#: Models of one document analysed after its first diagnostics; the others when hovered, or when
#: an edit changes them (a 10,000-line document would otherwise keep a core busy for minutes).
EAGER: Final = 32
#: Seconds without new diagnostics for a document (the typing paused) before its new models are
#: analysed: every keystroke's text would otherwise be analysed, and kept in the cache of facts.
QUIET: Final = 0.3
#: Failed analyses remembered (by model text), so a failing model is not analysed on every hover.
MAX_FAILED: Final = 256
#: Quiet time before asking the client to refresh its code lenses: one refresh for a burst of results.
REFRESH_DELAY: Final = 0.05
#: Times a model's analysis may lose its process (the child died during it) before it counts as failed.
MAX_LOST: Final = 2
#: Analyse on the server's stages thread, not in a child process (the fallback, forced).
IN_PROCESS: bool = False


@dataclass(frozen=True)
class Analysed:
    """A model's control analysis as the child sends it: its JSON (see `ControlAnalysis.to_json`),
    with the parts the hover and the lens show."""

    summary: str
    constraints: tuple[str, ...]
    notes: tuple[str, ...]
    data: dict[str, Any]

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Analysed:
        return cls(str(data["summary"]), tuple(data.get("constraints", ())), tuple(data.get("notes", ())), data)


def eligible(model: Model) -> bool:
    """A model worth analysing: checked without errors (and with its text, the cache's key)."""
    return bool(model.text) and not any(d.is_error for d in model.diagnostics)


def _load_layer() -> str | None:
    """Import the analysis layer (on the stages' thread: SymPy takes a second to import); the
    reason it is not available, or None."""
    try:
        from .. import analysis  # noqa: F401  (registers the "analysed" stage)
    except ImportError as exc:
        return str(exc) or type(exc).__name__
    return None if facts.FACTS.registered(STAGE) else "dcml.analysis registered no 'analysed' stage"


def _sympy_installed() -> bool:
    """Whether SymPy can be imported, found without importing it (that takes a second)."""
    try:
        return importlib.util.find_spec("sympy") is not None
    except (ImportError, ValueError):  # a stand-in in sys.modules (None: "not installed")
        return False


class Analyses:
    def __init__(self, server: DcmlServer) -> None:
        self.server = server
        #: "unloaded" → "loading" → "ready" or "unavailable" (no analysis layer, or no SymPy)
        self.state = "unloaded"
        #: The child process, or None on the stages' thread (`IN_PROCESS`, or no process could start).
        self.process: AnalysisProcess | None = None if IN_PROCESS else AnalysisProcess(server.log)
        self._waiting: dict[str, Model] = {}  # text → model asked for while the layer loads (thread)
        self._asked: dict[str, tuple[Model, asyncio.Future]] = {}  # text → its job in the child
        self._results: OrderedDict[str, Analysed] = OrderedDict()  # text → the child's answer
        self._lost: Counter[str] = Counter()  # text → how often its child died during it
        self._wanted: dict[str, set[str]] = {}  # uri → texts of its models at its last diagnostics
        self._seen: dict[str, set[str]] = {}  # uri → texts of its models when the typing last paused
        self._settling: dict[str, asyncio.TimerHandle] = {}  # uri → the pause that starts its analyses
        self._failed: OrderedDict[str, str] = OrderedDict()  # text → why its analysis failed
        self._refresh: asyncio.TimerHandle | None = None

    # -- lookups (on the event loop) -----------------------------------------------------------
    def of(self, model: Model, schedule: bool = True) -> Any:
        """The model's analysis if it is ready; `PENDING` while it is computed (scheduling it
        unless `schedule` is false); why it failed (a string, for the hover: `schedule` true); None
        when there is none to show (switched off, no analysis layer, a model with errors, a failed
        analysis asked for by a lens, or not scheduled and not asked to)."""
        if not self.server.settings.analysis or not eligible(model):
            return None
        if model.text in self._failed:
            return self._failed[model.text] if schedule else None  # said in the hover, not in a lens
        if self.state != "ready":
            if self.state == "unavailable":
                return None
            if schedule:
                self._waiting[model.text] = model
                self._load()
                if self.state == "ready":  # known at once (a child to ask, or a test's stage)
                    return self.of(model)
            return PENDING if model.text in self._waiting else None
        if self.process is not None:
            return self._in_child(model, schedule)
        if schedule:
            text = model.text
            ready = functools.partial(self._ready, text)
            return self.server.fact(model, STAGE, on_ready=ready, on_failed=functools.partial(self._failed_on, text))
        found = facts.peek(model, STAGE)
        if found is PENDING and not self.server.fact_scheduled(model.text, STAGE):
            return None
        return found

    def refreshable(self) -> bool:
        return bool(self.server.capability("workspace.code_lens.refresh_support", False))

    # -- the document's models (on the event loop) --------------------------------------------
    def published(self, uri: str, document: Document) -> None:
        """A document's diagnostics were published: drop what its replaced models asked for now,
        and once the typing has paused for `QUIET` seconds, analyse its new models (those whose
        text was not there when it last paused, at most `EAGER`)."""
        if not self.server.settings.analysis or self.state == "unavailable":
            return
        self._load()  # the child (or the analysis layer's import, on the stages' thread) starts now
        models = [m for m in document.models if eligible(m)]
        old = self._wanted.get(uri, set())
        self._wanted[uri] = {m.text for m in models}
        self._drop(old - self._wanted[uri])
        timer = self._settling.pop(uri, None)
        if timer is not None:
            timer.cancel()  # still typing: only the latest text is worth analysing
        self._settling[uri] = asyncio.get_running_loop().call_later(QUIET, self._settled, uri, models)

    def _settled(self, uri: str, models: list[Model]) -> None:
        self._settling.pop(uri, None)
        seen = self._seen.get(uri, set())
        self._seen[uri] = {m.text for m in models}
        for model in [m for m in models if m.text not in seen][:EAGER]:
            self.of(model)

    def shut_down(self) -> None:
        """`shutdown`: the child process ends now rather than at `exit` (a client may wait between them)."""
        if self.process is not None:
            self.process.shut_down()

    def closed(self, uri: str) -> None:
        timer = self._settling.pop(uri, None)
        if timer is not None:
            timer.cancel()
        self._seen.pop(uri, None)
        self._drop(self._wanted.pop(uri, set()))

    def _drop(self, texts: set[str]) -> None:
        wanted = set().union(*self._wanted.values()) if self._wanted else set()
        for text in texts - wanted:
            self._waiting.pop(text, None)
            self._results.pop(text, None)
            self._lost.pop(text, None)
            if self._asked.pop(text, None) is not None and self.process is not None:
                self.process.cancel(text)  # a stale analysis: dropped, or its child killed
            elif self.state == "ready" and self.process is None:
                # its facts too: each keystroke's would stay, up to the cache's bound
                self.server.drop_fact(text, STAGE)

    # -- the child process (on the event loop) ----------------------------------------------------
    def _in_child(self, model: Model, schedule: bool) -> Any:
        text = model.text
        if text in self._results:
            self._results.move_to_end(text)
            return self._results[text]
        if text in self._asked:
            return PENDING
        if not schedule:
            return None
        assert self.process is not None
        future = self.process.submit(text, model.name, text)
        self._asked[text] = model, future
        future.add_done_callback(functools.partial(self._answered, model))
        return PENDING

    def _answered(self, model: Model, future: asyncio.Future) -> None:
        text = model.text
        if self._asked.get(text, (None, None))[1] is future:
            del self._asked[text]
        if future.cancelled():
            return
        error = future.exception()
        if error is None:
            self._results[text] = Analysed.from_json(future.result())
            while len(self._results) > facts.MAX_MODELS:
                self._results.popitem(last=False)
            self._lost.pop(text, None)
            self._ready(text, self._results[text])
        elif isinstance(error, Lost):
            self._lost[text] += 1
            if self._lost[text] >= MAX_LOST:  # it kills its child: do not try again
                self._failed_on(text, error)
            else:
                self._refresh_lenses()  # asked again by its next hover, in a new child
        elif isinstance(error, Unavailable):
            if self.state != "unavailable":
                self._loaded(f"the analysis process has no analysis layer: {error}")
        elif isinstance(error, CannotStart):
            self._fall_back()
            self.of(model)
        elif isinstance(error, Failed):
            self._failed_on(text, error)
        else:
            self.server.log(f"dcml-lsp: the control analysis of a model failed unexpectedly: {error!r}")

    def _fall_back(self) -> None:
        """No child process can be run: analyse on the stages' thread from now on."""
        if self.process is None:
            return
        self.process, self._asked = None, {}
        self.state = "unloaded"
        self.server.log(
            "dcml-lsp: the control analysis runs on a thread of the server instead (slower typing meanwhile)"
        )

    # -- results (on the event loop) -------------------------------------------------------------
    def _ready(self, text: str, result: Any) -> None:
        if any(text in texts for texts in self._wanted.values()):
            self._refresh_lenses()

    def _failed_on(self, text: str, error: BaseException) -> None:
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        self._failed[text] = reason
        while len(self._failed) > MAX_FAILED:
            self._failed.popitem(last=False)
        self.server.log(f"dcml-lsp: the control analysis of a model failed: {reason}")
        self._refresh_lenses()  # its "analysing…" goes

    def _refresh_lenses(self) -> None:
        if self._refresh is not None or not self.server.settings.code_lens or not self.refreshable():
            return

        def send() -> None:
            self._refresh = None
            self.server.workspace_code_lens_refresh(None)

        self._refresh = asyncio.get_running_loop().call_later(REFRESH_DELAY, send)

    # -- the analysis layer ------------------------------------------------------------------------
    def _load(self) -> None:
        if self.state != "unloaded":
            return
        if self.process is None and facts.FACTS.registered(STAGE):
            self._loaded(None)
            return
        if not _sympy_installed():  # known at once: no "analysing…" that comes to nothing
            self._loaded("SymPy is not installed")
            return
        if self.process is not None:
            self.process.warm()  # its start-up (SymPy) runs while the user reads the diagnostics
            self._loaded(None)
            return
        self.state = "loading"
        future = self.server.stage_worker.submit(_load_layer)
        future.add_done_callback(self._on_load)

    def _on_load(self, future: asyncio.Future) -> None:
        if future.cancelled():
            self.state = "unloaded"
            return
        error = future.exception()
        self._loaded(repr(error) if error is not None else future.result())

    def _loaded(self, why: str | None) -> None:
        """The layer is loaded (`why` is None) or is not available, and why."""
        waiting, self._waiting = self._waiting, {}
        if why is not None:
            self.state = "unavailable"
            self.server.log(f"dcml-lsp: no control analysis in hovers and lenses ({why})")
            self._refresh_lenses()  # the "analysing…" lenses go
            return
        self.state = "ready"
        for model in waiting.values():
            self.of(model)
