"""Big files: checking and formatting take memory in proportion to the text, a small multiple of it
(they once took some 60 times the file's size: 2.9 GB for 50 MB), and give the same answers as the
whole-document analysis."""

from __future__ import annotations

import gc
import tracemalloc

import pytest
from dcml.language import Analyzer, analyze
from dcml.language.document import check_bytes
from dcml.language.formatter import format_text
from dcml_test_helpers import corpus

#: Generous: the fix brought both near 4 times the text; before it, 17 (check) and 38 (format).
MAX_RATIO = 8


def document(size: int) -> str:
    """The examples' models, renamed, repeated until the text has about `size` characters; a
    comment between models now and then, as people write them."""
    models = [text.rstrip("\n") + "\n" for name, text in sorted(corpus().items()) if "BEGIN" in text]
    parts: list[str] = []
    total, i = 0, 0
    while total < size:
        text = models[i % len(models)]
        name = text.split("BEGIN ", 1)[1].split(None, 1)[0]
        text = text.replace(f"BEGIN {name}", f"BEGIN {name}_{i}", 1)
        if i % 7 == 0:
            text = f"// block {i}\n" + text
        parts.append(text + "\n")
        total += len(parts[-1])
        i += 1
    return "".join(parts)


def peak_ratio(work, text: str) -> float:
    gc.collect()
    tracemalloc.start()
    try:
        work()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return peak / len(text)


@pytest.fixture(scope="module")
def big() -> str:
    analyze("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n")  # the parser is built before tracing
    return document(300_000)


def test_checking_a_big_file_takes_a_small_multiple_of_its_size(big: str) -> None:
    data = big.encode("utf-8")
    ratio = peak_ratio(lambda: check_bytes(data), big)
    assert ratio <= MAX_RATIO, f"peak memory {ratio:.1f} × the text"


def test_formatting_a_big_file_takes_a_small_multiple_of_its_size(big: str) -> None:
    ratio = peak_ratio(lambda: format_text(big), big)
    assert ratio <= MAX_RATIO, f"peak memory {ratio:.1f} × the text"


def test_check_bytes_says_what_the_analysis_says() -> None:
    text = document(30_000)
    broken = text.replace("d(x) =", "d(x) = q +", 3).replace("END;", "END", 1) + "junk\n" + text[:2000]
    for sample in (text, broken, "", "// nothing\n", "\ufeffBEGIN M\n\xff"):
        data = sample.encode("utf-8", errors="surrogateescape") if isinstance(sample, str) else sample
        assert check_bytes(data) == Analyzer().analyze_bytes(data).diagnostics
    assert check_bytes(b"BEGIN M\n\xff\nEND;\n") == Analyzer().analyze_bytes(b"BEGIN M\n\xff\nEND;\n").diagnostics


def test_formatting_a_big_file_formats_each_model_as_alone() -> None:
    text = document(60_000)
    formatted = format_text(text)
    assert format_text(formatted) == formatted
    assert analyze(formatted).diagnostics == analyze(text).diagnostics or [
        (d.code, d.message) for d in analyze(formatted).diagnostics
    ] == [(d.code, d.message) for d in analyze(text).diagnostics]
