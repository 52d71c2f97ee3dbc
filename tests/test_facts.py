"""The per-model facts (`dcml.language.facts`): one cache of the stages after "checked", keyed by
the model's text, bounded, thread-safe, shared by code generation and numeric evaluation, and
computed off the language server's event loop."""

from __future__ import annotations

import asyncio
import sys
import threading
from pathlib import Path

import dcml
import dcml.numeric
import pytest
import pytest_lsp
from dcml.language import Analyzer, analyze, facts
from dcml.language.facts import FACTS, MAX_MODELS, PENDING, Facts, StageConflict, UnknownStage
from dcml.symbolic import system
from lsprotocol import types
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities

ROOT = Path(__file__).resolve().parents[1]
BART = (ROOT / "examples" / "listing4-bart.dcml").read_text(encoding="utf-8")

TWO = """BEGIN Glide
ACTION : v;
CONFIG : x, y;
d(x) = v;
d(y) = v * x;
END;

BEGIN Turn
ACTION : w;
PARAM : k;
CONFIG : theta;
d(theta) = k * w;
END;
"""


@pytest.fixture
def lowerings(monkeypatch, tmp_path) -> list[str]:
    """The names of the models lowered (each call of the symbolic layer's `lower`), from an empty cache
    (and an empty store of generated code on disk: `dcml.generated_store`)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    FACTS.clear()
    calls: list[str] = []
    real = system.lower

    def counting(model):
        calls.append(model.name)
        return real(model)

    monkeypatch.setattr(system, "lower", counting)
    yield calls
    FACTS.clear()


def test_one_lowering_per_model_text_shared_by_codegen_and_numeric(lowerings):
    document = analyze(TWO)
    dcml.generate(document, "c")
    dcml.generate(document, "python")
    glide = dcml.numeric.compile(document.model("Glide"))
    assert glide.f([1.0, 2.0], [3.0]).tolist() == [3.0, 3.0]
    # the same text checked again elsewhere (another analysis, another document) is the same model
    again = analyze("// another file\n" + TWO).model("Turn")
    dcml.numeric.compile(again, {"k": 2.0})
    dcml.generate(again.text, "java")
    assert sorted(lowerings) == ["Glide", "Turn"]


def test_an_edit_elsewhere_in_the_document_does_not_recompute(lowerings):
    analyzer = Analyzer()
    first = analyzer.analyze(TWO)
    dcml.generate(first, "cpp")
    dcml.numeric.compile(first.model("Turn"), {"k": 1.0})
    classes = FACTS.computed["python-class"]
    # lines added above both models move them; the edit inside Glide changes Glide only
    edited = analyzer.analyze("// moved\n\n" + TWO.replace("d(y) = v * x;", "d(y) = 2 * v * x;"))
    assert edited.model("Turn").origin != first.model("Turn").origin
    dcml.generate(edited, "cpp")
    turn = dcml.numeric.compile(edited.model("Turn"), {"k": 1.0})
    assert FACTS.computed["python-class"] == classes
    assert lowerings == ["Glide", "Turn", "Glide"]
    assert turn.f([0.0], [2.0]).tolist() == [2.0]


def test_a_changed_model_is_recomputed_with_its_new_text(lowerings):
    analyzer = Analyzer()
    before = dcml.numeric.compile(analyzer.analyze(TWO).model("Turn"), {"k": 3.0})
    after = dcml.numeric.compile(analyzer.analyze(TWO.replace("k * w", "k * w + 1")).model("Turn"), {"k": 3.0})
    assert before.f([0.0], [1.0]).tolist() == [3.0]
    assert after.f([0.0], [1.0]).tolist() == [4.0]
    assert lowerings == ["Turn", "Turn"]


def models(count: int) -> list:
    return list(analyze("\n".join(f"BEGIN M{i}\nCONFIG : x;\nd(x) = {i};\nEND;" for i in range(count))).models)


def test_the_cache_is_bounded_and_keeps_the_recently_used():
    cache = Facts(max_models=4)
    seen: list[str] = []
    cache.register("name", lambda model: seen.append(model.name) or model.name)
    many = models(12)
    for model in many:
        assert cache.get(model, "name") == model.name
        cache.get(many[0], "name")  # kept in use: never the least recently used
    assert len(cache) == 4
    assert seen == [m.name for m in many]  # M0 computed once, though asked 13 times
    cache.get(many[1], "name")  # evicted long ago: computed again
    assert seen[-1] == "M1" and len(cache) == 4
    assert FACTS.max_models == MAX_MODELS > 4


def test_concurrent_requests_compute_a_stage_once():
    cache = Facts()
    threads = 8
    start = threading.Barrier(threads)
    entered, finish = threading.Event(), threading.Event()
    computed: list[str] = []

    def slow(model):
        computed.append(model.name)
        entered.set()
        finish.wait(10)  # the other threads ask while this one computes
        return object()

    cache.register("slow", slow)
    model = models(1)[0]
    results: list[object] = []

    def ask():
        start.wait(10)
        results.append(cache.get(model, "slow"))

    workers = [threading.Thread(target=ask) for _ in range(threads)]
    for t in workers:
        t.start()
    assert entered.wait(10)
    finish.set()
    for t in workers:
        t.join(10)
    assert computed == ["M0"]
    assert len(results) == threads and len({id(r) for r in results}) == 1


def test_concurrent_code_generation_lowers_each_model_once(lowerings):
    document = analyze(TWO)
    errors: list[BaseException] = []
    start = threading.Barrier(6)

    def generate(target: str) -> None:
        start.wait(10)
        try:
            dcml.generate(document, target)
        except BaseException as e:  # reported below
            errors.append(e)

    workers = [threading.Thread(target=generate, args=(t,)) for t in ("c", "cpp", "java", "python", "c", "cpp")]
    for t in workers:
        t.start()
    for t in workers:
        t.join(120)
    assert errors == []
    assert sorted(lowerings) == ["Glide", "Turn"]


def test_a_failed_stage_is_not_kept_and_a_stage_must_be_registered():
    cache = Facts()
    attempts: list[int] = []

    def flaky(model):
        attempts.append(1)
        if len(attempts) == 1:
            raise ValueError("first time")
        return "fine"

    cache.register("flaky", flaky)
    model = models(1)[0]
    with pytest.raises(ValueError):
        cache.get(model, "flaky")
    assert cache.peek(model, "flaky") is PENDING
    assert cache.get(model, "flaky") == "fine"
    assert cache.peek(model, "flaky") == "fine"
    with pytest.raises(UnknownStage, match="no stage 'nothing' is registered"):
        cache.get(model, "nothing")


def test_a_stage_is_registered_by_one_function_only():
    cache = Facts()

    def first(model):
        return "first"

    assert cache.register("once", first) == "once"
    assert cache.register("once", first) == "once"  # the same function again (a module imported twice): fine
    with pytest.raises(StageConflict, match=r"stage 'once' is already registered by .*first; .* cannot register it"):
        cache.register("once", lambda model: "second")
    assert cache.get(models(1)[0], "once") == "first"  # the first registration stands
    import dcml.symbolic.stages  # noqa: F401  (registers "lowered" in the process's cache)

    with pytest.raises(StageConflict):  # a layer cannot replace another layer's stage either
        facts.register("lowered", lambda model: None)
    assert FACTS.registered("lowered")


def test_a_stage_that_needs_itself_is_an_error_not_a_deadlock():
    cache = Facts()
    cache.register("loop", lambda model: cache.get(model, "loop"))
    with pytest.raises(RuntimeError, match="needs itself"):
        cache.get(models(1)[0], "loop")


def test_the_highlighted_stage_gives_the_same_tokens_as_a_cache_of_ones_own():
    from dcml.language.services import highlight

    document = analyze(BART + "\n" + TWO)
    mine: dict = {}
    assert highlight.semantic_tokens(document) == highlight.semantic_tokens(document, cache=mine) != []
    assert facts.peek(document.model("Bart"), highlight.HIGHLIGHTED) != {}


# -- the language server: a slow stage computes on a worker while hover is answered ----------------

SLOW_SERVER = """
import sys, threading
from dcml.language import facts
from dcml.lsp.server import create_server

release = threading.Event()

def slow(model):  # a stage as slow as we like: done when the test says so
    release.wait(60)
    return f"{model.name} analysed"

facts.register("test-slow", slow)
server = create_server()

ready = []

@server.command("test.fact")
def fact(ls, uri, *notify):
    document = ls.document(uri).analysis()
    value = ls.fact(document.models[0], "test-slow", ready.append if notify else None)
    return "pending" if value is facts.PENDING else value

@server.command("test.ready")
def ready_results(ls, *args):
    return ready

@server.command("test.release")
def release_stage(ls, *args):
    release.set()

server.start_io()
sys.exit(server.exit_code)
"""


@pytest_lsp.fixture(config=ClientServerConfig(server_command=[sys.executable, "-c", SLOW_SERVER]))
async def slow_client(lsp_client: LanguageClient, tmp_path):
    await lsp_client.initialize_session(
        types.InitializeParams(capabilities=client_capabilities("visual-studio-code"), root_uri=tmp_path.as_uri())
    )
    yield
    await lsp_client.shutdown_session()


@pytest.mark.asyncio
async def test_the_server_computes_a_slow_stage_off_its_event_loop(slow_client: LanguageClient, tmp_path):
    uri = (tmp_path / "bart.dcml").as_uri()
    slow_client.text_document_did_open(
        types.DidOpenTextDocumentParams(text_document=types.TextDocumentItem(uri, "dcml", 1, BART))
    )

    async def command(name: str, *arguments):
        return await slow_client.workspace_execute_command_async(
            types.ExecuteCommandParams(command=name, arguments=list(arguments))
        )

    async def fact():
        return await command("test.fact", uri)

    assert await command("test.fact", uri, True) == "pending"  # scheduled on a worker, which now waits
    assert await fact() == "pending"  # asked again: still pending, and not scheduled twice, so
    # the other worker thread still takes the long work of requests
    tokens = await slow_client.text_document_semantic_tokens_full_async(
        types.SemanticTokensParams(text_document=types.TextDocumentIdentifier(uri))
    )
    assert len(tokens.data) > 100
    line = BART.splitlines().index(next(li for li in BART.splitlines() if "k * sin" in li))
    hover = await slow_client.text_document_hover_async(
        types.HoverParams(
            text_document=types.TextDocumentIdentifier(uri),
            position=types.Position(line, BART.splitlines()[line].index("k * sin")),
        )
    )
    assert "**variable** `k`" in hover.contents.value  # answered while the stage is pending
    assert await fact() == "pending"
    assert await command("test.ready") == []
    await command("test.release")
    for _ in range(200):  # the worker finishes once released
        if (answer := await fact()) != "pending":
            break
        await asyncio.sleep(0.05)
    assert answer == "Bart analysed"
    assert await command("test.ready") == ["Bart analysed"]  # the first caller's on_ready, on the loop
