"""`NAME=VALUE` words of the command line (`dcml simulate -p/--x0/-u`, `dcml analyze --at`): read
one way, with one set of messages naming the option, the word and the fix."""

from __future__ import annotations

import math

from .input_files import UsageError


def pairs(items: list[str], option: str, example: str = "x=0 y=0") -> list[tuple[str, str]]:
    """NAME=VALUE words as (name, text), in order (a later one wins)."""
    found = []
    for item in items:
        name, sep, value = item.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise UsageError(
                f"{option}: `{item}` is not NAME=VALUE (write e.g. {option} {example}; FILE goes before the options)"
            )
        found.append((name, value))
    return found


def number(text: str, option: str, name: str) -> float:
    """The finite number `text` gives for `name` (UsageError otherwise)."""
    try:
        value = float(text)
    except ValueError:
        raise UsageError(f"{option} {name}={text}: `{text}` is not a number") from None
    if not math.isfinite(value):
        raise UsageError(f"{option} {name}={text}: give a finite number")
    return value


def numbers(items: list[str], option: str, example: str = "x=0 y=0") -> dict[str, float]:
    """NAME=VALUE words of numbers, by name (a later one wins)."""
    return {name: number(text, option, name) for name, text in pairs(items, option, example)}
