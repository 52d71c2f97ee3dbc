"""Shared helpers for the test suite.

Test modules import the plain helpers with `from dcml_test_helpers import …` (an alias of this
module, registered at the end); the fixtures below are found by pytest as usual.
"""

from __future__ import annotations

import functools
import os
import re
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest
from dcml.language import Diagnostic, Document, Span, analyze, decode

REPO = Path(__file__).resolve().parents[1]
EXAMPLES = REPO / "examples"
#: The paper's two listings, kept verbatim among the examples (the project stands alone: nothing
#: outside the repository is read; `test_listings_match_the_paper` compares them with the paper's
#: clean copies only where the developers' reference folder happens to exist).
PAPER_LISTINGS = ("listing1-differential-drive.dcml", "listing4-bart.dcml")


def seed_paths() -> list[Path]:
    """The paper's listings, from `examples/`."""
    paths = [EXAMPLES / name for name in PAPER_LISTINGS]
    missing = [str(p) for p in paths if not p.is_file()]
    assert not missing, f"the paper's listings are missing from examples/: {missing}"
    return paths


def example_paths() -> list[Path]:
    paths = sorted(EXAMPLES.glob("*.dcml"))
    assert paths, f"no examples in {EXAMPLES}"
    return paths


@functools.cache
def corpus() -> dict[str, str]:
    """The text of every example (the paper's listings among them), by file name."""
    return {p.name: p.read_text(encoding="utf-8") for p in example_paths()}


@pytest.fixture(scope="session")
def bart_path() -> Path:
    return EXAMPLES / "listing4-bart.dcml"


@pytest.fixture(scope="session")
def examples_dir() -> Path:
    return EXAMPLES


# -- running in parallel (pytest-xdist: `make test` runs `pytest -n auto --dist loadgroup`) -------------


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Under `--dist loadgroup` every test goes to whichever worker is free, except the tests of a
    module that has a fixture of its own wider than one test (a built extension, compiled harnesses,
    a language server per module): they share one group, so that fixture is built once, by one
    worker. The shared fixtures of a conftest (the editors' clients in tests/lsp) are each worker's."""
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None or item.get_closest_marker("xdist_group"):
            continue
        module = item.nodeid.split("::", 1)[0]
        shared = (d for defs in info.name2fixturedefs.values() for d in defs if d.scope != "function")
        if any(d.baseid == module for d in shared):
            item.add_marker(pytest.mark.xdist_group(module))


class _LongFirst:
    """The tests marked `slow` (a wheel, pre-commit's environments, real VS Code), then the grouped
    ones (their module's fixture is mostly a build), then the rest, each in collection order: the
    long work starts first, so that the workers finish together. Last of the reorderings (pytest's
    own groups the instances of a module or session fixture)."""

    @pytest.hookimpl(trylast=True)
    def pytest_collection_modifyitems(self, items: list[pytest.Item]) -> None:
        items.sort(key=lambda item: (not item.get_closest_marker("slow"), not item.get_closest_marker("xdist_group")))


def pytest_configure(config: pytest.Config) -> None:
    config.pluginmanager.register(_LongFirst(), "dcml-long-first")


# -- analysing text ---------------------------------------------------------------------------


def diagnose(text: str) -> list[Diagnostic]:
    """Every diagnostic of a document, in the order `analyze` reports them."""
    return list(analyze(text).diagnostics)


def diagnose_bytes(data: bytes) -> list[Diagnostic]:
    """What a file's bytes give: the decoding problems, then the document's diagnostics."""
    text, problems = decode(data)
    return problems + list(analyze(text).diagnostics)


def codes(diagnostics) -> list[str]:
    return [d.code for d in diagnostics]


def where(d: Diagnostic) -> tuple[str, int, int]:
    """Code, line and column as `dcml-check` prints them (1-based)."""
    return d.code, d.span.line + 1, d.span.column + 1


def model(name: str = "M", body: str = "d(x) = u;", sections: str = "ACTION : u;\nCONFIG : x;") -> str:
    """A small model: `BEGIN name`, the sections, the body, `END;` — each on its own line(s)."""
    return f"BEGIN {name}\n{sections}\n{body}\nEND;\n"


def position(text: str, offset: int) -> tuple[int, int]:
    """0-based line and column (in code points) of an offset; lines end at `\\n`, `\\r\\n` or `\\r`,
    as the editor (LSP) counts them. Written apart from `dcml.language.lines` on purpose."""
    starts = [0, *(m.end() for m in re.finditer(r"\r\n|\r|\n", text[:offset]))]
    if offset < len(text) and text[offset - 1 : offset + 1] == "\r\n":
        starts.pop()  # between the \r and the \n of one line break: still on the line before it
    return len(starts) - 1, offset - starts[-1]


def find(text: str, needle: str, nth: int = 0, start: int = 0) -> int:
    """Offset of the `nth` (0-based) occurrence of `needle` in `text` at or after `start`."""
    at = start - 1
    for _ in range(nth + 1):
        at = text.index(needle, at + 1)
    return at


def assert_span_consistent(text: str, span: Span, what: str = "span") -> None:
    """The span lies within the text and its lines and columns agree with its offsets."""
    assert 0 <= span.offset <= span.end_offset <= len(text), f"{what} {span} outside a text of {len(text)}"
    assert (span.line, span.column) == position(text, span.offset), f"{what} start {span} vs its offset"
    assert (span.end_line, span.end_column) == position(text, span.end_offset), f"{what} end {span} vs its offset"


def assert_document_consistent(doc: Document, given: str | None = None) -> None:
    """Every diagnostic and every model (with its declarations and equation targets) has a span
    that lies within the text and agrees with it; with `given` (the text analysed), lines and
    columns are the editor's in that text."""
    from dcml.language import CODES

    text = doc.text
    if given is not None:  # the core reads lone `\r`s as `\n`s, keeping every offset
        assert len(given) == len(text) and given.replace("\r", "\n") == text.replace("\r", "\n")
        text = given
    for d in doc.diagnostics:
        assert d.code in CODES, d
        assert d.severity == CODES[d.code].severity, d
        assert d.message, d
        assert_span_consistent(text, d.span, f"{d.code} {d.message!r}")
    for m in doc.models:
        assert_span_consistent(text, m.absolute(m.span), f"model {m.name!r}")
        for decl in m.declarations:
            span = m.absolute(decl.span)
            assert_span_consistent(text, span, f"declaration {decl.name!r}")
            assert text[span.offset : span.end_offset] == decl.name
        for eq in m.equations:
            span = m.absolute(eq.target_span)
            assert_span_consistent(text, span, f"target {eq.target!r}")
            assert text[span.offset : span.end_offset] == eq.target


def snapshot(doc: Document) -> dict:
    """What a document says, positions absolute: for comparing two analyses of one text."""
    return {
        "diagnostics": [(d.code, d.message, d.span, d.severity) for d in doc.diagnostics],
        "models": [
            {
                "name": m.name,
                "span": m.absolute(m.span),
                "declarations": [(x.name, x.kind, m.absolute(x.span), x.doc, x.value) for x in m.declarations],
                "equations": [
                    (e.label, m.absolute(e.span), m.absolute(e.target_span), e.expr is None) for e in m.equations
                ],
                "order": [e.label for e in m.order],
                "diagnostics": [(d.code, m.absolute(d.span)) for d in m.diagnostics],
                "occurrences": [(o.name, o.role, m.absolute(o.span)) for o in m.index.occurrences],
            }
            for m in doc.models
        ],
    }


# -- running commands -------------------------------------------------------------------------


def tool(name: str) -> str:
    """A console script of the environment running the tests (next to sys.executable), else on PATH."""
    here = Path(sys.executable).parent / name
    if here.is_file() and os.access(here, os.X_OK):
        return str(here)
    found = shutil.which(name)
    assert found, f"`{name}` is neither next to {sys.executable} nor on PATH; install the dev dependencies"
    return found


def clean_env(**extra: str) -> dict[str, str]:
    """The environment for a child process: no colour forcing, no git or Python path leaking in."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("GIT_") and k not in ("PYTHONPATH", "NO_COLOR")}
    env.update(extra)
    return env


# -- running the CLI as another user --------------------------------------------------------------

#: The user the permission tests run the CLI as (a real permission problem needs a real user).
NOBODY = 65534


@dataclass(frozen=True)
class NobodysPython:
    """An interpreter the user `nobody` can run, and the environment that makes it find a copy of
    dcml and lark that `nobody` can read (`python -m dcml.cli.main …` with `env`)."""

    python: str
    env: dict[str, str]


def _prefix_as(python: str, user: int | None) -> str | None:
    """What `python` takes for its installation (base prefix, version) when started as `user`."""
    become = [] if user is None else ["setpriv", f"--reuid={user}", f"--regid={user}", "--clear-groups"]
    probe = "import sys; print(sys.base_prefix, sys.version_info >= (3, 11))"
    try:
        ran = subprocess.run([*become, python, "-I", "-c", probe], capture_output=True, text=True, timeout=60)
    except OSError:
        return None
    return ran.stdout.strip() if ran.returncode == 0 and ran.stdout.strip().endswith(" True") else None


def _readable_copy(folder: Path) -> Path:
    """dcml (with its grammar) and lark copied into `folder`, readable by everyone: a clone in a
    private folder (a home of mode 0700, `mktemp -d`) and its .venv are out of another user's reach."""
    import dcml
    import lark
    from dcml.language.grammar import grammar_path

    site = folder / "site"
    ignore = shutil.ignore_patterns("__pycache__")
    shutil.copytree(Path(dcml.__file__).parent, site / "dcml", ignore=ignore)
    (site / "dcml" / "grammar").mkdir(exist_ok=True)
    shutil.copyfile(grammar_path(), site / "dcml" / "grammar" / grammar_path().name)
    shutil.copytree(Path(lark.__file__).parent, site / "lark", ignore=ignore)
    for path in [folder, *folder.rglob("*")]:
        path.chmod(0o755 if path.is_dir() else 0o644)
    return site


@pytest.fixture(scope="session")
def nobodys_python() -> Iterator[NobodysPython]:
    """For the tests that run the CLI as `nobody` (root only). The interpreter running the tests
    may sit where `nobody` cannot look (a venv in a private clone: it then starts without its
    venv, "No module named 'dcml'"), so the CLI runs from a world-readable copy of the package, by
    the first interpreter that `nobody` starts as root does (same installation, Python 3.11+).
    Skipped, with the reason, where there is none."""
    if os.geteuid() != 0 or not shutil.which("setpriv"):
        pytest.skip("running a command as another user needs root and setpriv")
    candidates = [sys.executable, os.path.realpath(sys.executable), getattr(sys, "_base_executable", "")]
    candidates += [shutil.which("python3") or "", "/usr/bin/python3", "/usr/local/bin/python3"]
    chosen = next(
        (
            c
            for c in dict.fromkeys(candidates)
            if c and os.path.isfile(c) and (prefix := _prefix_as(c, None)) and _prefix_as(c, NOBODY) == prefix
        ),
        None,
    )
    if chosen is None:
        pytest.skip(f"no Python 3.11+ that the user nobody can run as root does (tried {', '.join(candidates)})")
    folder = Path(tempfile.mkdtemp(prefix="dcml-as-nobody-"))
    try:
        site = _readable_copy(folder)
        yield NobodysPython(chosen, clean_env(PYTHONPATH=str(site), PYTHONDONTWRITEBYTECODE="1"))
    finally:
        shutil.rmtree(folder, ignore_errors=True)


# Test modules import the helpers above as `from dcml_test_helpers import …`, not `from conftest import …`:
# pytest imports every folder's conftest.py (tests/lsp/ has one) under the same name `conftest`, and the
# last one collected would win.
sys.modules.setdefault("dcml_test_helpers", sys.modules[__name__])
