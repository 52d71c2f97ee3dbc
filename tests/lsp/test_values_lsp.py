"""Defaults, limits and `periodic` through the server, for every client profile: completion after a
declared name and in a limit, hover, semantic tokens, rename across limits, and the quick fix that
marks an angle periodic (DCML707) or unmarks a limit written as a wrap (DCML709)."""

from __future__ import annotations

import pytest
from dcml.language.services.highlight import TokenType
from lsprotocol import types

from .conftest import apply_edits, codes, open_doc, workspace_edits

pytestmark = pytest.mark.asyncio(loop_scope="session")

VALUES = """BEGIN Cart
ACTION : v in [-vmax, vmax], w;
PARAM : L = 2 * pi, r = 0.05 in [0.01, 0.2];
CONST : vmax = 3;
CONFIG : x, theta periodic, phi in [-1, 1];
d(x) = v * cos(theta) / L * r;
d(theta) = w;
d(phi) = v;
END;
"""

ANGLE = """BEGIN Uni
ACTION : v in [-1, 1], w;
CONFIG : x, y, theta;
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = w;
END;
"""


async def complete(client, doc, offset: int) -> list[types.CompletionItem]:
    result = await client.text_document_completion_async(
        types.CompletionParams(text_document=doc.id, position=doc.at(offset))
    )
    return list(result.items) if result is not None else []


def snippets(client) -> bool:
    return bool(client.capabilities.text_document.completion.completion_item.snippet_support)


async def test_completion_after_a_declared_name(client):
    text = VALUES.replace("CONFIG : x, theta periodic,", "CONFIG : x, theta ,")
    doc = open_doc(client, text, "values-after-name")
    items = await complete(client, doc, doc.find("theta ,") + len("theta "))
    assert [i.label for i in items] == ["periodic", "in ["]
    interval = items[1]
    if snippets(client):
        assert interval.insert_text_format == types.InsertTextFormat.Snippet
        assert interval.text_edit.new_text == "in [${1:lo}, ${2:hi}]"
    else:
        assert interval.insert_text_format == types.InsertTextFormat.PlainText
        assert interval.text_edit.new_text == "in ["
    assert interval.kind == types.CompletionItemKind.Keyword
    doc.close()


async def test_completion_of_a_half_typed_clause_replaces_the_prefix(client):
    doc = open_doc(client, VALUES.replace("r = 0.05 in", "r = 0.05 i"), "values-prefix")
    at = doc.find("0.05 i") + len("0.05 i")
    items = await complete(client, doc, at)
    (interval,) = [i for i in items if i.label == "in ["]
    assert doc.text_of(interval.text_edit.range) == "i" and interval.filter_text == "in"
    assert [i.label for i in items] == ["in ["]  # after a default: only the limits may follow
    doc.close()


async def test_completion_in_a_limit_offers_constants_and_functions_only(client):
    doc = open_doc(client, VALUES, "values-limit")
    items = await complete(client, doc, doc.find("0.01, ") + len("0.01, "))
    names = {i.label for i in items}
    assert {"vmax", "pi", "e", "sqrt"} <= names
    assert not {"v", "w", "L", "r", "x", "theta", "d(x)"} & names
    doc.close()


async def test_hover_shows_default_limits_and_periodic(client):
    doc = open_doc(client, VALUES, "values-hover")

    async def hover(needle: str) -> str:
        found = await client.text_document_hover_async(
            types.HoverParams(text_document=doc.id, position=doc.pos(needle))
        )
        return found.contents.value

    assert "default `2 * pi` = 6.283185307" in await hover("L =")
    assert "limits `[-vmax, vmax]` = [-3, 3]" in await hover("v in")
    assert "periodic: wraps into [-π, π)" in await hover("theta periodic")
    assert "`L` = 6.283185307, `r` = 0.05" in await hover("Cart")
    doc.close()


async def test_semantic_tokens_of_declarations(client):
    if client.capabilities.text_document.semantic_tokens is None:
        pytest.skip("this client does not take semantic tokens")
    text = "BEGIN K\nACTION : in in [-1, 1];\nCONFIG : periodic periodic;\nd(periodic) = in;\nEND;\n"
    doc = open_doc(client, text, "values-tokens")
    assert await doc.diagnostics() == []
    result = await client.text_document_semantic_tokens_full_async(types.SemanticTokensParams(text_document=doc.id))
    data = list(result.data)
    lines = text.split("\n")
    line = col = 0
    found = []
    for i in range(0, len(data), 5):
        dl, dc, length, kind, _ = data[i : i + 5]
        line, col = line + dl, (col + dc if dl == 0 else dc)
        word = lines[line][col : col + length]  # ASCII: every encoding counts the same
        if word in ("in", "periodic"):
            found.append((line, col, TokenType(kind)))
    assert found == [
        (1, 9, TokenType.ACTION),
        (1, 12, TokenType.KEYWORD),
        (2, 9, TokenType.CONFIGURATION),
        (2, 18, TokenType.KEYWORD),
        (3, 2, TokenType.CONFIGURATION),
        (3, 14, TokenType.ACTION),
    ]
    doc.close()


async def test_rename_a_constant_used_in_limits(client):
    doc = open_doc(client, VALUES, "values-rename")
    edit = await client.text_document_rename_async(
        types.RenameParams(text_document=doc.id, position=doc.pos("vmax]"), new_name="v_top")
    )
    edits = workspace_edits(edit, doc.uri)
    assert len(edits) == 3
    renamed = apply_edits(doc.text, edits, doc.encoding)
    assert "ACTION : v in [-v_top, v_top], w;" in renamed and "CONST : v_top = 3;" in renamed
    doc.replace_all(renamed)
    assert await doc.diagnostics() == []
    doc.close()


async def test_quick_fix_marks_an_angle_periodic(client):
    doc = open_doc(client, ANGLE, "values-angle")
    diagnostics = await doc.diagnostics()
    assert codes(diagnostics) == ["DCML707"]
    params = types.CodeActionParams(
        text_document=doc.id,
        range=doc.range(doc.find("theta;"), doc.find("theta;")),
        context=types.CodeActionContext(diagnostics=diagnostics),
    )
    (action,) = await client.text_document_code_action_async(params)
    assert action.title == "Mark `theta` periodic" and action.is_preferred
    assert action.kind == types.CodeActionKind.QuickFix and action.diagnostics[0].code == "DCML707"
    doc.replace_all(apply_edits(doc.text, workspace_edits(action.edit, doc.uri), doc.encoding))
    assert "CONFIG : x, y, theta periodic;" in doc.text
    assert await doc.diagnostics() == []
    doc.close()


STEERING = """BEGIN Car
ACTION : v in [-1, 1], w;
CONFIG : x, phi periodic in [-0.6, 0.6);
d(x) = v * tan(phi);
d(phi) = w;
END;
"""


async def test_quick_fix_turns_a_short_periodic_range_into_a_limit(client):
    doc = open_doc(client, STEERING, "values-steering")
    diagnostics = await doc.diagnostics()
    assert codes(diagnostics) == ["DCML709"]
    (diag,) = diagnostics
    assert diag.severity == types.DiagnosticSeverity.Warning
    assert "period 1.2" in diag.message and "0.7 becomes -0.5" in diag.message
    params = types.CodeActionParams(
        text_document=doc.id,
        range=doc.range(doc.find("periodic"), doc.find("periodic")),
        context=types.CodeActionContext(diagnostics=diagnostics),
    )
    (action,) = await client.text_document_code_action_async(params)
    assert action.title == "Remove `periodic`: limit `phi` instead of wrapping it" and action.is_preferred
    assert action.kind == types.CodeActionKind.QuickFix and action.diagnostics[0].code == "DCML709"
    doc.replace_all(apply_edits(doc.text, workspace_edits(action.edit, doc.uri), doc.encoding))
    assert "CONFIG : x, phi in [-0.6, 0.6];" in doc.text
    assert await doc.diagnostics() == []
    doc.close()


BOUNDED_STEERING = """BEGIN Car
ACTION : v in [-1, 1], w;
PARAM : L = 2.7;
CONFIG : x, y, theta periodic, delta in [-0.6, 0.6];
d(x) = v * cos(theta);
d(y) = v * sin(theta);
d(theta) = v / L * tan(delta);
d(delta) = w;
END;
"""


async def test_no_periodic_quick_fix_for_a_bounded_steering_angle(client):
    """`delta in [-0.6, 0.6]` is a steering angle with limits, not a heading: no DCML707 and no
    "Mark `delta` periodic" for any editor (every profile runs this); without its limits it gets both."""

    async def actions(text: str, name: str) -> tuple[list[str], list[str]]:
        doc = open_doc(client, text, name)
        diagnostics = await doc.diagnostics()
        params = types.CodeActionParams(
            text_document=doc.id,
            range=doc.range(doc.find("delta"), doc.find("delta") + len("delta")),
            context=types.CodeActionContext(diagnostics=diagnostics),
        )
        found = await client.text_document_code_action_async(params) or []
        doc.close()
        return codes(diagnostics), [a.title for a in found]

    diagnostics, titles = await actions(BOUNDED_STEERING, "values-bounded-steering")
    assert "DCML707" not in diagnostics and not [t for t in titles if "periodic" in t], titles
    diagnostics, titles = await actions(BOUNDED_STEERING.replace(" in [-0.6, 0.6]", ""), "values-free-steering")
    assert diagnostics == ["DCML707"] and "Mark `delta` periodic" in titles, titles
