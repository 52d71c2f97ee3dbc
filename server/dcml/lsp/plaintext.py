"""Markdown or plain text, as the client asks, and plain text that really is plain.

Hover, completion and signature documentation are written in Markdown (`**variable** \\`k\\``, code
fences). A client that lists `plaintext` before `markdown`, or not `markdown` at all (eglot without
markdown-mode), shows text as it comes: sending it the Markdown labelled PlainText puts `**`,
backticks and fences on screen. `plain_text` removes the markup and keeps the words, the code
and the layout (lines, list items).
"""

from __future__ import annotations

import re
from collections.abc import Sequence

from lsprotocol import types

_FENCE = re.compile(r"^[ ]{0,3}(`{3,}|~{3,})[^\n]*\n(.*?)(?:^[ ]{0,3}\1[ \t]*$\n?|\Z)", re.MULTILINE | re.DOTALL)
_CODE_SPAN = re.compile(r"(`+)(.+?)\1", re.DOTALL)
_ESCAPE = re.compile(r"\\([\\`*_{}\[\]()#+\-.!|<>~])")
# Emphasis only where it cannot be arithmetic: `2*pi*r` and `a**b` stay as they are.
_STRONG = re.compile(r"(?<![\w*\\])\*\*(?=[^\s*])(.+?)(?<=[^\s*\\])\*\*(?![\w*])")
_EMPHASIS = re.compile(r"(?<![\w*\\])\*(?=[^\s*])(.+?)(?<=[^\s*\\])\*(?![\w*])")
_HEADING = re.compile(r"^[ ]{0,3}#{1,6}[ \t]+(.*?)[ \t#]*$", re.MULTILINE)
_LINK = re.compile(r"\[([^\]\n]+)\]\(([^)\s]+)\)")
_ESCAPED = "\ue000"  # stands for an escaped character while emphasis is removed


def _inline(text: str) -> str:
    """Markup removed from text outside code spans."""
    escaped: list[str] = []

    def hide(m: re.Match[str]) -> str:
        escaped.append(m.group(1))
        return _ESCAPED

    text = _ESCAPE.sub(hide, text)
    text = _STRONG.sub(r"\1", text)
    text = _EMPHASIS.sub(r"\1", text)
    text = _LINK.sub(lambda m: m.group(1) if m.group(1) == m.group(2) else f"{m.group(1)} ({m.group(2)})", text)
    text = _HEADING.sub(r"\1", text)
    restored = iter(escaped)
    return re.sub(_ESCAPED, lambda _: next(restored), text)


def _paragraphs(text: str) -> str:
    out: list[str] = []
    at = 0
    for m in _CODE_SPAN.finditer(text):
        out.append(_inline(text[at : m.start()]))
        code = m.group(2)
        out.append(code.strip() if code.strip() else code)
        at = m.end()
    out.append(_inline(text[at:]))
    return "".join(out)


def plain_text(markdown: str) -> str:
    """The text of `markdown` without its markup: code blocks and code spans keep their contents."""
    out: list[str] = []
    at = 0
    for m in _FENCE.finditer(markdown):
        out.append(_paragraphs(markdown[at : m.start()]))
        out.append(m.group(2).rstrip("\n") + "\n")
        at = m.end()
    out.append(_paragraphs(markdown[at:]))
    return "".join(out).rstrip()


def prefers_markdown(formats: Sequence[str] | None, default: bool) -> bool:
    """Whether the client's formats, in its order of preference, put Markdown before plain text;
    `default` when it names neither."""
    for kind in formats or ():
        value = str(getattr(kind, "value", kind))
        if value == types.MarkupKind.Markdown.value:
            return True
        if value == types.MarkupKind.PlainText.value:
            return False
    return default


def markup(markdown: str, formats: Sequence[str] | None, default: bool = True) -> types.MarkupContent:
    """Markdown where the client prefers it, else the same text as real plain text."""
    if prefers_markdown(formats, default):
        return types.MarkupContent(kind=types.MarkupKind.Markdown, value=markdown)
    return types.MarkupContent(kind=types.MarkupKind.PlainText, value=plain_text(markdown))
