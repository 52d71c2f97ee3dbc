"""Lexical mistakes a newcomer makes, recognised so that each costs one clear error, not a cascade.

Error recovery (`parser._Recovery`) asks these before it reports stray characters:

- a name with non-ASCII letters (`θ`, `vitesse_é`) becomes one NAME token, so that the model still
  parses and the name's uses resolve; the error is reported once per name, with an ASCII spelling;
- a `#` that starts what looks like a comment (`# the speed`) hides the rest of its line, as the
  `//` the user meant would.
"""

from __future__ import annotations

import re
import unicodedata
from dataclasses import dataclass

from lark import Token

from .builtins import CONSTANTS, FUNCTIONS, RESERVED

Stray = tuple[int, int, int]  # offset, 1-based line, 1-based column of a character no token starts with
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_GREEK = re.compile(r"GREEK (SMALL|CAPITAL) LETTER ([A-Z]+)")


@dataclass(frozen=True, slots=True)
class Word:
    """A name written with non-ASCII characters, now one NAME token."""

    token: Token
    suggestion: str | None


def _is_word_char(c: str) -> bool:
    return c.isalnum() or c == "_"


def hash_comments(text: str, tokens: list[Token], stray: list[Stray]) -> tuple[list[Token], list[Stray], list[Stray]]:
    """The `#` characters that start a would-be comment (followed by the end of the line, white
    space or a letter), with the tokens and stray characters after each on its line taken out."""
    hashes: list[Stray] = []
    hidden: list[tuple[int, int]] = []
    for pos, line, column in stray:
        if text[pos] != "#" or (hidden and hidden[-1][0] < pos < hidden[-1][1]):
            continue
        end = text.find("\n", pos)
        end = len(text) if end < 0 else end
        rest = text[pos + 1 : end]
        if not rest.strip() or rest[0] in " \t" or rest[0].isalpha():
            hashes.append((pos, line, column))
            hidden.append((pos, end))
    if not hashes:
        return tokens, stray, []

    def visible(offset: int) -> bool:
        return not any(a <= offset < b for a, b in hidden)

    return [t for t in tokens if visible(t.start_pos)], [s for s in stray if visible(s[0])], hashes


def merge_words(text: str, tokens: list[Token], stray: list[Stray]) -> tuple[list[Token], list[Stray], list[Word]]:
    """Each word that mixes name characters with non-ASCII letters or digits becomes one NAME token
    (a leading ASCII number stays a number); its stray characters are no longer stray."""
    words: list[tuple[int, int, int, int]] = []  # start, end, line, column
    for pos, line, column in stray:
        if (words and pos < words[-1][1]) or not _is_word_char(text[pos]):
            continue
        start = pos
        while start > 0 and _is_word_char(text[start - 1]):
            start -= 1
        while start < pos and text[start].isascii() and text[start].isdigit():
            start += 1
        end = pos + 1
        while end < len(text) and _is_word_char(text[end]):
            end += 1
        words.append((start, end, line, column - (pos - start)))
    if not words:
        return tokens, stray, []
    found: list[Word] = []
    merged: list[Token] = []
    i = 0
    for start, end, line, column in words:
        while i < len(tokens) and tokens[i].end_pos <= start:
            merged.append(tokens[i])
            i += 1
        while i < len(tokens) and tokens[i].start_pos < end:
            i += 1  # part of the word
        word = text[start:end]
        token = Token("NAME", word, start, line, column, line, column + len(word), end)
        merged.append(token)
        found.append(Word(token, ascii_name(word)))
    merged.extend(tokens[i:])
    inside = [(a, b) for a, b, _, _ in words]
    left = [s for s in stray if not any(a <= s[0] < b for a, b in inside)]
    return merged, left, found


def ascii_name(word: str) -> str | None:
    """An ASCII spelling of `word` that is a valid, free name: accents dropped (`é` → `e`), Greek
    letters spelt out (`θ` → `theta`, `Ω` → `Omega`); None when there is none."""
    out: list[str] = []
    for c in unicodedata.normalize("NFKD", word):
        if c.isascii():
            out.append(c)
        elif unicodedata.combining(c):
            continue
        else:
            greek = _GREEK.fullmatch(unicodedata.name(c, ""))
            if greek is None:
                return None
            letter = greek[2].lower()
            out.append(letter if greek[1] == "SMALL" else letter.capitalize())
    name = "".join(out)
    if not _NAME.fullmatch(name) or name in RESERVED or name in CONSTANTS or name in FUNCTIONS:
        return None
    return name
