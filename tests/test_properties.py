"""Property-based tests: `analyze` never raises, whatever the input, and every position it
reports lies within the text and agrees with it."""

from __future__ import annotations

import re

from dcml.language import analyze, decode
from dcml_test_helpers import assert_document_consistent, corpus, position
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])

CORPUS = corpus()

#: Pieces of DCML (and of things that break it) for insertions.
TOKENS = [
    "BEGIN",
    "END",
    "END;",
    "BEGIN M",
    ";",
    ",",
    ":",
    "=",
    "(",
    ")",
    "d(",
    "d",
    "+",
    "-",
    "*",
    "/",
    "^",
    "//",
    "/*",
    "*/",
    "/**",
    "/** doc */",
    "PACKAGE",
    "ACTION",
    "PARAM",
    "CONST",
    "CONFIG",
    "VAR",
    "x",
    "theta",
    "pi",
    "e",
    "sin",
    "atan2",
    "0",
    "1e-3",
    ".5",
    "2.5E+4",
    "1e",
    # values, limits and angles (contextual `in` / `periodic`, brackets)
    " in ",
    " periodic",
    "[",
    "]",
    " in [-1, 1]",
    " periodic in [0, 2 * pi)",
    " = 2.5",
    "in",
    "periodic",
    "\n",
    "\r\n",
    "\r",
    "\t",
    " ",
    "\x00",
    "\x0c",
    "\u2028",
    "\ufeff",
    "é",
    "θ",
    "😀",
    "\ufffd",
    "#",
    "@",
    "$",
    "`",
    "\\",
    '"',
]

text_strategy = st.text(alphabet=st.characters(codec=None), max_size=400)
dcml_like = st.lists(st.sampled_from(TOKENS) | st.text(max_size=3), max_size=80).map("".join)


def check(text: str) -> None:
    doc = analyze(text)
    assert_document_consistent(doc, text)


@SETTINGS
@given(text_strategy)
def test_random_text(text: str) -> None:
    check(text)


@SETTINGS
@given(dcml_like)
def test_random_token_soup(text: str) -> None:
    check(text)


@SETTINGS
@given(st.binary(max_size=400))
def test_random_bytes(data: bytes) -> None:
    text, problems = decode(data)
    for d in problems:
        assert d.code == "DCML109"
        assert 0 <= d.span.offset < d.span.end_offset <= len(text)
        assert text[d.span.offset] == "\ufffd"
    check(text)


@SETTINGS
@given(st.binary(max_size=60), st.sampled_from(sorted(CORPUS)), st.integers(min_value=0))
def test_random_bytes_inside_a_listing(junk: bytes, name: str, where: int) -> None:
    data = CORPUS[name].encode("utf-8")
    at = where % (len(data) + 1)
    text, problems = decode(b"\xef\xbb\xbf" * (where % 2) + data[:at] + junk + data[at:])
    for d in problems:
        assert (d.span.line, d.span.column) == position(text, d.span.offset)
        assert text[d.span.offset] == "\ufffd"
    check(text)


# -- mutations of valid documents ---------------------------------------------------------------

_TOKEN_RE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|\d+(?:\.\d*)?(?:[eE][+-]?\d+)?|//|/\*|\*/|\S")


@st.composite
def mutated(draw) -> str:
    text = CORPUS[draw(st.sampled_from(sorted(CORPUS)))]
    for _ in range(draw(st.integers(min_value=1, max_value=6))):
        op = draw(
            st.sampled_from(["delete", "insert", "replace", "duplicate", "swap-lines", "delete-token", "dup-token"])
        )
        n = len(text)
        at = draw(st.integers(min_value=0, max_value=n))
        if op == "delete":
            text = text[:at] + text[at + draw(st.integers(min_value=1, max_value=40)) :]
        elif op == "insert":
            piece = draw(st.sampled_from(TOKENS) | st.text(max_size=4))
            text = text[:at] + piece + text[at:]
        elif op == "replace" and n:
            at = min(at, n - 1)
            text = text[:at] + draw(st.characters(codec=None)) + text[at + 1 :]
        elif op == "duplicate":
            size = draw(st.integers(min_value=1, max_value=200))
            text = text[:at] + text[at : at + size] + text[at:]
        elif op == "swap-lines":
            lines = text.split("\n")
            i = draw(st.integers(min_value=0, max_value=len(lines) - 1))
            j = draw(st.integers(min_value=0, max_value=len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
            text = "\n".join(lines)
        else:
            tokens = list(_TOKEN_RE.finditer(text))
            if tokens:
                m = tokens[draw(st.integers(min_value=0, max_value=len(tokens) - 1))]
                repeat = m.group() if op == "dup-token" else ""
                text = text[: m.start()] + repeat + text[m.start() :] if repeat else text[: m.start()] + text[m.end() :]
    return text


@SETTINGS
@given(mutated())
def test_mutated_listings_and_examples(text: str) -> None:
    check(text)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.sampled_from(sorted(CORPUS)), min_size=2, max_size=4), st.data())
def test_concatenated_documents_with_a_cut(names: list[str], data) -> None:
    """Several listings in one file, one of them cut short anywhere: the ones before it stay intact
    (those after it may be swallowed, e.g. by an unterminated comment or a list ending in `,`)."""
    texts = [CORPUS[n] for n in names]
    victim = data.draw(st.integers(min_value=0, max_value=len(texts) - 1))
    texts[victim] = texts[victim][: data.draw(st.integers(min_value=0, max_value=len(texts[victim])))]
    text = "\n".join(texts)
    doc = analyze(text)
    assert_document_consistent(doc)
    before = [m.name for t in texts[:victim] for m in analyze(t).models]
    assert [m.name for m in doc.models[: len(before)]] == before
    assert not any(m.has_errors for m in doc.models[: len(before)])
