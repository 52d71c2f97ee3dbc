"""Synthetic documents for the benchmarks: the paper's models repeated under new names."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def seed_text(name: str) -> str:
    """An example's text (the paper's listings are kept verbatim in `examples/`)."""
    return (EXAMPLES / name).read_text(encoding="utf-8")


def bart() -> str:
    return seed_text("listing4-bart.dcml")


def large_document(lines: int = 10_000) -> str:
    """About `lines` lines of alternating BART and differential-drive models, each renamed."""
    models = [bart(), seed_text("listing1-differential-drive.dcml")]
    parts: list[str] = []
    count = 0
    i = 0
    while count < lines:
        text = (
            models[i % 2]
            .replace("BEGIN Bart", f"BEGIN Bart{i}")
            .replace("BEGIN DifferentialDrive", f"BEGIN DifferentialDrive{i}")
        )
        text = text.rstrip("\n") + "\n\n"
        parts.append(text)
        count += text.count("\n")
        i += 1
    return "".join(parts)
