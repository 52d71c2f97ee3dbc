"""Quick fixes, applied and re-checked: declare an undeclared name (one action per section), fix a
typo, remove an unused declaration, add a missing equation, reorder sections; and formatting."""

from __future__ import annotations

import pytest
from lsprotocol import types

from .conftest import BART, apply_edits, codes, open_doc, workspace_edits

pytestmark = pytest.mark.asyncio(loop_scope="session")

UNDECLARED = """BEGIN Uni
ACTION : v;
CONFIG : x, theta;
d(x) = v * r * cos(theta);
d(theta) = v / r;
END;
"""


async def actions_at(client, doc, offset: int, end: int | None = None) -> list[types.CodeAction]:
    diagnostics = await doc.diagnostics()
    params = types.CodeActionParams(
        text_document=doc.id,
        range=doc.range(offset, offset if end is None else end),
        context=types.CodeActionContext(diagnostics=diagnostics),
    )
    return list(await client.text_document_code_action_async(params) or [])


async def apply(client, doc, action: types.CodeAction) -> list[str]:
    """Apply the action's edit to the document and return the new diagnostics' codes."""
    doc.replace_all(apply_edits(doc.text, workspace_edits(action.edit, doc.uri), doc.encoding))
    return codes(await doc.diagnostics())


async def test_declare_in_each_possible_section(client):
    doc = open_doc(client, UNDECLARED, "declare")
    actions = await actions_at(client, doc, doc.find("r *"))
    titles = [a.title for a in actions]
    assert titles == [
        "Declare `r` as action (ACTION)",
        "Declare `r` as parameter (PARAM)",
        "Declare `r` as constant (CONST)",
        "Declare `r` as configuration variable (CONFIG)",
        "Declare `r` as variable (VAR)",
    ]
    assert all(a.kind == types.CodeActionKind.QuickFix and a.diagnostics[0].code == "DCML302" for a in actions)
    original = doc.text
    param = actions[1]
    assert await apply(client, doc, param) == []
    assert doc.text == original.replace("ACTION : v;\n", "ACTION : v;\nPARAM : r;\n")
    doc.replace_all(original)
    const = next(a for a in await actions_at(client, doc, doc.find("r *")) if "CONST" in a.title)
    assert await apply(client, doc, const) == []
    assert "CONST : r = 0;" in doc.text
    doc.replace_all(original)
    action = next(a for a in await actions_at(client, doc, doc.find("r *")) if "ACTION" in a.title)
    assert await apply(client, doc, action) == []
    assert "ACTION : v, r;" in doc.text
    doc.close()


async def test_declare_an_assigned_name_offers_config_and_var_only(client):
    text = "BEGIN Uni\nACTION : v;\nCONFIG : x;\nd(x) = v * k;\nk = 2 * v;\nEND;\n"
    doc = open_doc(client, text, "declare-target")
    actions = await actions_at(client, doc, doc.find("k = "))
    assert [a.title for a in actions] == [
        "Declare `k` as configuration variable (CONFIG)",
        "Declare `k` as variable (VAR)",
    ]
    assert await apply(client, doc, actions[1]) == []
    assert "CONFIG : x;\nVAR : k;\n" in doc.text
    doc.close()


async def test_fix_a_typo(client):
    text = BART.replace("atan2((y_front", "atam2((y_front").replace("* right_f_s", "* rigth_f_s", 1)
    doc = open_doc(client, text, "typo")
    actions = await actions_at(client, doc, doc.find("rigth_f_s") + 2)
    fix = actions[0]
    assert fix.title == "Change to `right_f_s`" and fix.is_preferred
    assert len(actions) == 6  # and the five ways to declare it
    (function,) = await actions_at(client, doc, doc.find("atam2(("))
    assert function.title == "Change to `atan2`"
    assert await apply(client, doc, fix) == ["DCML306"]
    assert await apply(client, doc, function) == []
    doc.close()


async def test_remove_unused_declarations(client):
    text = "BEGIN Uni\nACTION : v, /** spare */ w, u;\nPARAM : p;\nCONST : g = 9.81, h = -1;\nCONFIG : x;\n" \
        "VAR : t;\nd(x) = v * u + h;\nt = 2;\nEND;\n"  # fmt: skip
    doc = open_doc(client, text, "unused")
    assert codes(await doc.diagnostics()) == ["DCML501", "DCML502", "DCML503", "DCML504"]
    for name, expected in (("w", "ACTION : v, u;"), ("p", None), ("g", "CONST : h = -1;"), ("t", None)):
        (action,) = await actions_at(client, doc, doc.find(f" {name}") + 1)
        assert action.title.startswith("Remove unused") and f"`{name}`" in action.title
        await apply(client, doc, action)
        if expected:
            assert expected in doc.text
    assert doc.text == "BEGIN Uni\nACTION : v, u;\nCONST : h = -1;\nCONFIG : x;\nd(x) = v * u + h;\nEND;\n"
    assert await doc.diagnostics() == []
    doc.close()


async def test_add_missing_equations(client):
    text = "BEGIN Uni\nACTION : v;\nCONFIG : x, y;\nVAR : k;\nd(x) = v * k;\nEND;\n"
    doc = open_doc(client, text, "missing")
    assert codes(await doc.diagnostics()) == ["DCML405", "DCML407"]
    actions = await actions_at(client, doc, doc.find("y;"))
    assert [a.title for a in actions] == [
        "Add a differential equation `d(y) = …;`",
        "Add an algebraic equation `y = …;`",
    ]
    await apply(client, doc, actions[0])
    (action,) = await actions_at(client, doc, doc.find("k;"))
    assert await apply(client, doc, action) == []
    assert doc.text.endswith("d(x) = v * k;\nd(y) = 0;\nk = 0;\nEND;\n")
    doc.close()


async def test_reorder_sections(client):
    text = "BEGIN Uni\n// the state\nCONFIG : x;\nd(x) = v * r;\nACTION : v; // input\nPARAM : r;\nEND;\n"
    doc = open_doc(client, text, "reorder")
    (diag,) = await doc.diagnostics()
    assert diag.code == "DCML207"
    (action,) = await actions_at(client, doc, doc.find("ACTION"))
    assert action.title.startswith("Reorder sections")
    assert await apply(client, doc, action) == []
    assert doc.text == "BEGIN Uni\nACTION : v; // input\nPARAM : r;\n// the state\nCONFIG : x;\nd(x) = v * r;\nEND;\n"
    doc.close()


async def test_insert_missing_semicolon(client):
    doc = open_doc(client, BART.replace("VAR : k;", "VAR : k"), "semicolon")
    (diag,) = await doc.diagnostics()
    assert diag.code == "DCML104"
    (action,) = await actions_at(client, doc, doc.find("VAR : k") + 7)
    assert action.title == "Insert `;`"
    assert await apply(client, doc, action) == []
    doc.close()


async def test_no_actions_where_nothing_is_wrong(client):
    doc = open_doc(client, BART, "noactions")
    assert await actions_at(client, doc, 0, len(BART)) == []
    doc.close()


async def test_formatting(client):
    try:
        from dcml.language.formatter import format_text
    except ImportError:
        pytest.skip("the formatter is not available")
    messy = "BEGIN  Uni\nCONFIG:x;\n  ACTION : v ;\nd( x )=v*2 ;\nEND ;\n"
    doc = open_doc(client, messy, "format")
    edits = await client.text_document_formatting_async(
        types.DocumentFormattingParams(
            text_document=doc.id, options=types.FormattingOptions(tab_size=4, insert_spaces=True)
        )
    )
    assert apply_edits(doc.text, edits, doc.encoding) == format_text(messy)
    broken = open_doc(client, "BEGIN Uni\nACTION : ;;(\n", "format-broken")
    assert not await client.text_document_formatting_async(
        types.DocumentFormattingParams(
            text_document=broken.id, options=types.FormattingOptions(tab_size=4, insert_spaces=True)
        )
    )
    doc.close()
    broken.close()


@pytest.mark.parametrize("eol", ["\r", "\r\n"], ids=["cr", "crlf"])
async def test_a_fix_keeps_the_documents_line_breaks(client, eol):
    """A CR-only or CRLF document gets its own line break from a fix that adds or removes lines."""
    lines = ["BEGIN Uni", "ACTION : v,", "    w;", "CONFIG : x, y;", "d(x) = v;", "END;", ""]
    doc = open_doc(client, eol.join(lines), f"eol-{len(eol)}")
    (remove,) = await actions_at(client, doc, doc.find(" w;") + 1)
    assert await apply(client, doc, remove) == ["DCML405"]
    assert doc.text == eol.join(["BEGIN Uni", "ACTION : v;", "CONFIG : x, y;", "d(x) = v;", "END;", ""])
    add = next(a for a in await actions_at(client, doc, doc.find("y;")) if "differential" in a.title)
    assert await apply(client, doc, add) == []
    assert doc.text == eol.join(["BEGIN Uni", "ACTION : v;", "CONFIG : x, y;", "d(x) = v;", "d(y) = 0;", "END;", ""])
    doc.close()
