"""The editor services and the position conversions, in process (no server): edge cases that are
tedious to reach through a client."""

from __future__ import annotations

import pytest
from dcml.language import analyze
from dcml.language.services import context, fixes, highlight, navigation, outline
from dcml.language.services.editor_lexer import T, comment_at, tokens, word_at
from dcml.lsp.code_actions import minimal_edits
from dcml.lsp.positions import LineMap
from dcml.lsp.tokens import diff, encode
from hypothesis import given
from hypothesis import strategies as st
from lsprotocol import types

from .conftest import BART, units


def apply(text: str, fix: fixes.Fix) -> str:
    for edit in sorted(fix.edits, key=lambda e: e.start, reverse=True):
        text = text[: edit.start] + edit.text + text[edit.end :]
    return text


# -- positions -------------------------------------------------------------------------------------


@pytest.mark.parametrize("encoding", ["utf-8", "utf-16", "utf-32"])
def test_line_map_round_trip(encoding):
    text = "a🚗b\r\nθ\rx\n\n𝛑 = 1;\u2028// \x0c end"
    lines = LineMap(text, encoding)
    assert lines.line_count == 5  # \r\n, \r and \n break lines; U+2028 and form feed do not
    for offset in range(len(text) + 1):
        if text[offset - 1 : offset + 1] == "\r\n":
            continue  # inside a line break: not a position
        pos = lines.position(offset)
        assert lines.offset(pos) == offset
    assert lines.position(2) == types.Position(line=0, character=units("a🚗", encoding))
    assert lines.offset(types.Position(line=0, character=999)) == 3  # clamped to the line's end
    assert lines.offset(types.Position(line=99, character=0)) == len(text)


@given(st.text(alphabet=st.sampled_from("ab\n\r🚗θ é\t"), max_size=40), st.sampled_from(["utf-8", "utf-16", "utf-32"]))
def test_line_map_never_fails(text, encoding):
    lines = LineMap(text, encoding)
    for offset in range(len(text) + 1):
        pos = lines.position(offset)
        assert 0 <= lines.offset(pos) <= len(text)


def test_lone_surrogates_are_counted_not_fatal():
    lines = LineMap("x\ud800y", "utf-8")
    assert lines.position(3).character == 5


def test_minimal_edits_keep_crlf_whole():
    lines = LineMap("a\r\nb", "utf-16")
    (edit,) = minimal_edits(lines, "a\r\nb", "a\nb")
    assert lines.offsets(edit.range) == (1, 3) and edit.new_text == "\n"


def test_semantic_token_encoding_splits_lines_and_diffs():
    text = "/* θ\n🚗 */ x"
    lines = LineMap(text, "utf-16")
    data = encode(lines, [(0, 9, 8, 0), (10, 1, 3, 0)])
    assert data == [0, 0, 4, 8, 0, 1, 0, 5, 8, 0, 0, 6, 1, 3, 0]
    assert encode(lines, [(0, 9, 8, 0)], multiline=True) == [0, 0, 10, 8, 0]
    (edit,) = diff([1, 2, 3, 4, 5], [1, 2, 9, 4, 5])
    assert (edit.start, edit.delete_count, list(edit.data)) == (2, 1, [9])
    assert diff([1, 2], [1, 2]) == []


# -- lexing ----------------------------------------------------------------------------------------


def test_tolerant_tokens():
    text = "x = 1.5e3 @ d(y) /* open"
    kinds = [(t.type, t.text) for t in tokens(text)]
    assert kinds == [
        (T.NAME, "x"), (T.PUNCT, "="), (T.NUMBER, "1.5e3"), (T.OTHER, "@"),
        (T.NAME, "d"), (T.PUNCT, "("), (T.NAME, "y"), (T.PUNCT, ")"), (T.COMMENT, "/* open"),
    ]  # fmt: skip
    assert comment_at(text, 0, len(text)) and not comment_at(text, 0, 5)
    assert comment_at("// c\nx", 0, 4) and not comment_at("// c\nx", 0, 5)
    assert word_at("ab cd", 2) == (0, 2) and word_at("ab cd", 3) == (3, 5) and word_at("1 + ", 3) is None


# -- context -----------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("text", "place"),
    [
        ("", context.Place.TOP),
        ("BEGIN X\n", context.Place.STATEMENT),
        ("BEGIN ", context.Place.NOTHING),
        ("BEGIN X\nACTION ", context.Place.NOTHING),
        ("BEGIN X\nACTION : ", context.Place.DECLARATION),
        ("BEGIN X\nACTION : v, ", context.Place.DECLARATION),
        ("BEGIN X\nCONST : g = ", context.Place.NOTHING),
        ("BEGIN X\nPACKAGE : ", context.Place.NOTHING),
        ("BEGIN X\nd(", context.Place.DERIVATIVE_TARGET),
        ("BEGIN X\nd(x) = ", context.Place.EXPRESSION),
        ("BEGIN X\nd(x) = d(", context.Place.DERIVATIVE),
        ("BEGIN X\nd(x) = v ", context.Place.NOTHING),
        ("BEGIN X\nd(x) = (v + ", context.Place.EXPRESSION),
        ("BEGIN X\nACTION : v\nCONFIG : ", context.Place.DECLARATION),  # a missing `;`
        ("BEGIN X\nEND;\n", context.Place.TOP),
        ("BEGIN X\nEND", context.Place.STATEMENT),  # typing `END`: `END;` is offered
        ("BEGIN X\nEND ", context.Place.NOTHING),
    ],
)
def test_places(text, place):
    assert context.context_at(analyze(text), len(text)).place is place


def test_call_context():
    text = "BEGIN X\nd(x) = atan2(sin(a), (b + "
    call = context.context_at(analyze(text), len(text)).call
    assert (call.function, call.argument) == ("atan2", 1)


# -- fixes --------------------------------------------------------------------------------------------


def fix_for(text: str, code: str, title: str = "") -> fixes.Fix:
    document = analyze(text)
    diag = next(d for d in document.diagnostics if d.code == code)
    return next(f for f in fixes.fixes_for(document, diag) if title in f.title)


def test_remove_the_first_name_with_its_doc_comment():
    text = "BEGIN X\nACTION : /** spare */ w, /** speed */ v;\nCONFIG : x;\nd(x) = v;\nEND;\n"
    assert "ACTION : /** speed */ v;" in apply(text, fix_for(text, "DCML501"))


def test_remove_a_constant_with_its_value():
    text = "BEGIN X\nACTION : v;\nCONST : a = 1, g = -9.81e0, b = 2;\nCONFIG : x;\nd(x) = v * a * b;\nEND;\n"
    assert "CONST : a = 1, b = 2;" in apply(text, fix_for(text, "DCML503"))


def test_declare_creates_the_section_in_order():
    text = "BEGIN X\n  PACKAGE : a.b;\n  ACTION : v;\n  CONFIG : x;\n  d(x) = v * g;\nEND;\n"
    fixed = apply(text, fix_for(text, "DCML302", "CONST"))
    assert "  ACTION : v;\n  CONST : g = 0;\n  CONFIG : x;" in fixed
    assert analyze(fixed).diagnostics == ()
    fixed = apply(text, fix_for(text, "DCML302", "PARAM"))
    assert "  ACTION : v;\n  PARAM : g;\n" in fixed


def test_declare_in_a_derivative_is_configuration_only():
    text = "BEGIN X\nACTION : v;\nCONFIG : x;\nd(x) = v + d(z);\nEND;\n"
    document = analyze(text)
    diag = next(d for d in document.diagnostics if d.code == "DCML302")
    assert [f.title for f in fixes.fixes_for(document, diag) if f.title.startswith("Declare")] == [
        "Declare `z` as configuration variable (CONFIG)"
    ]


def test_missing_end():
    text = "BEGIN X\nACTION : v;\nCONFIG : x;\nd(x) = v;\n"
    fixed = apply(text, fix_for(text, "DCML103"))
    assert analyze(fixed).diagnostics == ()


def test_reorder_keeps_comments_with_their_sections():
    text = "BEGIN X // the robot\nCONFIG : x; // state\n/* inputs */\nACTION : v;\nd(x) = v;\nEND;\n"
    fixed = apply(text, fix_for(text, "DCML207"))
    assert fixed == "BEGIN X // the robot\n/* inputs */\nACTION : v;\nCONFIG : x; // state\nd(x) = v;\nEND;\n"


# -- navigation, outline, highlighting -------------------------------------------------------------------


def test_rename_refuses_capturing_an_undeclared_name():
    text = "BEGIN X\nACTION : v, w;\nCONFIG : x;\nd(x) = v * w + q;\nEND;\n"
    document = analyze(text)
    with pytest.raises(navigation.RenameError, match="capture"):
        navigation.rename(document, text.index("w;"), "q")
    with pytest.raises(navigation.RenameError, match="not declared"):
        navigation.prepare_rename(document, text.index("q;"))


def test_outline_of_a_broken_model():
    text = "BEGIN X\nACTION : v;\nCONFIG : x\nd(x) = v *;\n"
    (model,) = outline.outline(analyze(text))
    assert [c.name for c in model.children] == ["ACTION", "CONFIG", "equations"]


def test_semantic_tokens_of_bart_are_classified():
    found = highlight.semantic_tokens(analyze(BART))
    kinds = {highlight.TOKEN_TYPES[t[2]] for t in found}
    assert kinds == {"keyword", "action", "parameter", "configuration", "variable", "function", "constant", "number"}


def test_settings_parse_leniently():
    from dcml.lsp.settings import Settings

    s = Settings.from_json({"diagnostics": {"debounce": 25}, "targets": ["c", "rust"], "outputDirectory": " gen "})
    assert (s.debounce_ms, s.targets, s.output_directory) == (25, ("c",), "gen")
    assert Settings.from_json("nonsense") == Settings()
    assert Settings.from_json({"dcml": {"codeLens": False}}).code_lens is False


def test_the_motion_processes_setting_is_a_small_positive_number():
    from dcml.lsp.settings import MAX_MOTION_PROCESSES, Settings

    assert 1 <= Settings().motion_processes <= 2
    assert Settings.from_json({"motion": {"maxProcesses": 3}}).motion_processes == 3
    for wrong in (0, -1, MAX_MOTION_PROCESSES + 1, 1.5, True, "2", None):
        assert Settings.from_json({"motion": {"maxProcesses": wrong}}).motion_processes == Settings().motion_processes
