"""The TextMate grammar (grammar/dcml.tmLanguage.json) is the generator's output, built from the core's
tables; it highlights every keyword, function and constant the core knows."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest
from dcml.language import textmate
from dcml.language.builtins import CONSTANTS, DERIVATIVE, FUNCTIONS, KEYWORDS
from dcml.language.grammar import grammar_text
from test_editors_support import REPO

GRAMMAR = REPO / "grammar" / "dcml.tmLanguage.json"


def patterns(node) -> list[str]:
    """Every `match`/`begin` regular expression in a grammar."""
    found = []
    if isinstance(node, dict):
        for key, value in node.items():
            if key in ("match", "begin", "end") and isinstance(value, str):
                found.append(value)
            else:
                found.extend(patterns(value))
    elif isinstance(node, list):
        for value in node:
            found.extend(patterns(value))
    return found


def alternatives(grammar: dict, rule: str) -> set[str]:
    """The words of a `(a|b|c)` rule of the repository."""
    match = grammar["repository"][rule]["match"]
    words = re.search(r"\((\w+(?:\|\w+)*)\)", match)
    assert words, match
    return set(words.group(1).split("|"))


def test_committed_grammar_is_the_generators_output():
    assert GRAMMAR.read_text(encoding="utf-8") == textmate.render(), (
        "grammar/dcml.tmLanguage.json is stale: run `python -m dcml.language.textmate > grammar/dcml.tmLanguage.json`"
    )


def test_generator_runs_as_a_module():
    out = subprocess.run(
        [sys.executable, "-m", "dcml.language.textmate"], capture_output=True, text=True, check=True, cwd=REPO
    )
    assert out.stdout == GRAMMAR.read_text(encoding="utf-8")


def test_every_keyword_function_and_constant_is_in_the_grammar():
    grammar = json.loads(GRAMMAR.read_text(encoding="utf-8"))
    sections = alternatives(grammar, "sections")
    assert sections | {"BEGIN", "END"} == set(KEYWORDS)
    assert alternatives(grammar, "functions") == set(FUNCTIONS)
    assert alternatives(grammar, "constants") == set(CONSTANTS)
    text = GRAMMAR.read_text(encoding="utf-8")
    for word in (*KEYWORDS, *FUNCTIONS, *CONSTANTS):
        assert re.search(rf"[(|]{word}[|)]", text), word
    assert f"({DERIVATIVE})" in grammar["repository"]["derivative"]["match"]


def test_alternations_put_longer_words_first():
    """`atan2` before `atan`: an alternation must not stop at a prefix."""
    grammar = json.loads(GRAMMAR.read_text(encoding="utf-8"))
    for rule in ("sections", "functions", "constants"):
        words = re.search(r"\(([\w|]+)\)", grammar["repository"][rule]["match"]).group(1).split("|")
        for i, word in enumerate(words):
            assert not any(other.startswith(word) and other != word for other in words[i + 1 :]), (rule, word)


def test_name_and_number_patterns_are_the_lark_terminals():
    lark = grammar_text()
    name, number = textmate.terminal_pattern("NAME"), textmate.terminal_pattern("NUMBER")
    assert f"NAME: /{name}/" in lark and f"NUMBER: /{number}/" in lark
    grammar = json.loads(GRAMMAR.read_text(encoding="utf-8"))
    assert grammar["repository"]["names"]["match"] == name
    assert grammar["repository"]["numbers"]["match"].endswith(number)
    for sample in ("2", "0.5", ".5", "1e-3", "2.5E+4"):
        assert re.fullmatch(number, sample), sample
    with pytest.raises(LookupError):
        textmate.terminal_pattern("NOPE", "NAME: /x/\n")


def test_every_pattern_compiles_and_matches_what_it_should():
    """Python's `re` accepts these Oniguruma patterns too (no possessive or Oniguruma-only syntax)."""
    grammar = textmate.build()
    for pattern in patterns(grammar):
        re.compile(pattern)
    repo = grammar["repository"]

    def scope(rule: str, text: str) -> str | None:
        found = re.search(repo[rule]["match"], text)
        return found.group(found.lastindex or 0) if found else None

    assert scope("functions", "x = atan2(y, x)") == "atan2"
    assert scope("functions", "sin_x = cosine") is None
    assert scope("sections", "VARIABLE = CONFIGS") is None
    assert scope("derivative", "d (theta) = omega") == "d"
    assert scope("derivative", "d = 1") is None
    assert re.search(repo["numbers"]["match"], "x1") is None
    begin = re.search(repo["model"]["patterns"][0]["match"], "BEGIN Unicycle")
    assert begin.group(1, 2) == ("BEGIN", "Unicycle")


def test_scope_name_and_file_type():
    grammar = textmate.build()
    assert grammar["scopeName"] == "source.dcml"
    assert grammar["fileTypes"] == ["dcml"]


def test_declaration_keywords_are_the_grammars_contextual_keywords():
    """`in` and `periodic` come from the grammar's `%declare` (what the parser retypes), and are
    keywords only inside a list of a section that declares names."""
    from dcml.language.builtins import SECTIONS
    from dcml.language.grammar import driver

    assert set(textmate.contextual_keywords()) == set(driver().contextual) == {"in", "periodic"}
    assert textmate.contextual_keywords("%declare IN PERIODIC\n%declare FOO\n") == ("in", "periodic", "foo")
    grammar = json.loads(GRAMMAR.read_text(encoding="utf-8"))
    repo = grammar["repository"]
    assert alternatives(grammar, "declaration-keywords") == set(driver().contextual)
    begin = re.search(r"\((\w+(?:\|\w+)*)\)", repo["declarations"]["begin"]).group(1).split("|")
    assert set(begin) == {k for k, s in SECTIONS.items() if s.kind is not None}
    end = re.search(r"\(\?:(\w+(?:\|\w+)*)\)", repo["declarations"]["end"]).group(1).split("|")
    assert set(end) == set(KEYWORDS)
    assert {"include": "#declaration-keywords"} in repo["declarations"]["patterns"]
    assert repo["body"]["patterns"].index({"include": "#declarations"}) < repo["body"]["patterns"].index(
        {"include": "#sections"}
    )


@pytest.mark.parametrize(
    ("text", "found"),
    [
        ("theta periodic", "periodic"),
        ("v in [-1, 1]", "in"),
        ("L = 2 * pi in [", "in"),
        ("psi periodic in [0, 2 * pi)", "periodic"),
        ("L = f(2) in [", "in"),
        ("L = 2. in [", "in"),
        ("in, periodic", None),  # listed names
        (": periodic", None),
        ("= 2 * periodic", None),
        ("inside periodical", None),
    ],
)
def test_declaration_keywords_follow_a_name_a_number_or_a_bracket(text, found):
    pattern = textmate.build()["repository"]["declaration-keywords"]["match"]
    match = re.search(pattern, text)
    assert (match.group(1) if match else None) == found
