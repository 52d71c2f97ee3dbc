"""Quoting what a user wrote inside a message.

Messages end up on terminals (`dcml-check`), in CI logs and in editors. A model file may hold any
character, and control characters or escape sequences copied into a message would let the file
retitle, clear or recolour the user's terminal; bidirectional controls would reorder what is
shown. So every character that is not printable is written as an escape (``\\x1b``, ``\\u202e``):
the message shows exactly which invisible character is there, and nothing acts on it.
"""

from __future__ import annotations

_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def escape(text: str) -> str:
    """`text` with every non-printable character (controls, format characters such as the
    bidirectional ones, separators other than the space) written as an escape."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else _escape(c) for c in text)


def quote(text: str, limit: int = 30) -> str:
    """`text` in backquotes for a message: its first line, at most `limit` characters (longer
    text ends with …), escaped."""
    shown = text if len(text) <= limit and "\n" not in text else text[:limit].split("\n")[0] + "…"
    return f"`{escape(shown)}`"


def _escape(c: str) -> str:
    named = _NAMED.get(c)
    if named is not None:
        return named
    n = ord(c)
    return f"\\x{n:02x}" if n < 0x100 else f"\\u{n:04x}" if n < 0x10000 else f"\\U{n:08x}"
