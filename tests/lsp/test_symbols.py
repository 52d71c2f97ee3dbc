"""Document and workspace symbols, folding, semantic tokens, inlay hints, code lenses."""

from __future__ import annotations

import pytest
from dcml.codegen.targets import TARGETS
from lsprotocol import types

from .conftest import BART, open_doc

pytestmark = pytest.mark.asyncio(loop_scope="session")

LEGEND = ["action", "parameter", "constant", "configuration", "variable", "function", "keyword", "number", "comment"]


async def test_document_symbols(client):
    doc = open_doc(client, BART, "symbols")
    (model,) = await client.text_document_document_symbol_async(types.DocumentSymbolParams(text_document=doc.id))
    assert model.name == "Bart" and model.kind == types.SymbolKind.Class
    assert [c.name for c in model.children] == ["robotics.models", "ACTION", "PARAM", "CONFIG", "VAR", "equations"]
    config = model.children[3]
    assert [c.name for c in config.children] == [
        "x", "y", "theta", "x_front", "y_front", "phi_front", "x_rear", "y_rear", "phi_rear",
    ]  # fmt: skip
    assert config.children[3].detail == "y[3]" and config.children[3].kind == types.SymbolKind.Field
    equations = model.children[-1]
    assert [e.name for e in equations.children][:2] == ["k", "d(x_front)"]
    assert equations.children[0].detail == "tt_steer_offset / tt_wheel_half_axis"
    assert len(equations.children) == 10
    doc.close()


async def test_workspace_symbols(client):
    found = await client.workspace_symbol_async(types.WorkspaceSymbolParams(query="Bart"))
    assert any(s.name == "Bart" and s.location.uri.endswith("models/bart.dcml") for s in found)
    found = await client.workspace_symbol_async(types.WorkspaceSymbolParams(query="phifront"))
    assert {s.name for s in found} == {"phi_front"}
    assert all(s.container_name == "Bart" for s in found)
    everything = await client.workspace_symbol_async(types.WorkspaceSymbolParams(query=""))
    assert {"Bart", "tt_wheel_radius", "theta"} <= {s.name for s in everything}


async def test_folding(client):
    text = "/* a\n   long\n   comment */\n" + BART
    doc = open_doc(client, text, "folding")
    ranges = await client.text_document_folding_range_async(types.FoldingRangeParams(text_document=doc.id))
    spans = {(r.start_line, r.end_line, r.kind) for r in ranges}
    assert (0, 2, types.FoldingRangeKind.Comment) in spans
    assert (3, 3 + BART.count("\n") - 1, types.FoldingRangeKind.Region) in spans  # the model
    doc.close()


def decode(data) -> list[tuple[int, int, int, str, int]]:
    data = list(data)
    out, line, col = [], 0, 0
    for i in range(0, len(data), 5):
        dl, dc, length, kind, mods = data[i : i + 5]
        line, col = line + dl, (col + dc if dl == 0 else dc)
        out.append((line, col, length, LEGEND[kind], mods))
    return out


async def test_semantic_tokens(client):
    provider = client.capabilities.text_document.semantic_tokens
    if provider is None:
        pytest.skip("this client does not take semantic tokens")
    doc = open_doc(client, "// robot\n" + BART, "tokens")
    result = await client.text_document_semantic_tokens_full_async(types.SemanticTokensParams(text_document=doc.id))
    tokens = decode(result.data)
    kinds = {(doc.text.splitlines()[t[0]][t[1] : t[1] + t[2]], t[3]) for t in tokens}
    assert {
        ("// robot", "comment"),
        ("BEGIN", "keyword"),
        ("left_f_s", "action"),
        ("tt_wheel_radius", "parameter"),
        ("x_front", "configuration"),
        ("k", "variable"),
        ("cos", "function"),
        ("pi", "constant"),
        ("2", "number"),
        ("d", "keyword"),
    } <= kinds
    declaration = next(t for t in tokens if t[3] == "variable")
    assert declaration[4] & 1  # the declaration of k
    at = doc.find("k = ")
    doc.edit(at, at + 1, "kk")  # now `kk` is undeclared: not a variable any more
    delta = await client.text_document_semantic_tokens_full_delta_async(
        types.SemanticTokensDeltaParams(text_document=doc.id, previous_result_id=result.result_id)
    )
    assert isinstance(delta, types.SemanticTokensDelta) and len(delta.edits) == 1
    if provider.requests.range:
        ranged = await client.text_document_semantic_tokens_range_async(
            types.SemanticTokensRangeParams(text_document=doc.id, range=doc.range(0, doc.find("PARAM")))
        )
        assert {t[3] for t in decode(ranged.data)} == {"comment", "keyword", "action"}
    doc.close()


async def test_inlay_hints(client):
    doc = open_doc(client, BART, "hints")
    hints = await client.text_document_inlay_hint_async(
        types.InlayHintParams(text_document=doc.id, range=doc.range(0, len(doc.text)))
    )
    assert [h.label for h in hints] == [f"y[{i}]" for i in range(9)]
    assert hints[3].position == doc.at(doc.find("x_front") + len("x_front"))
    doc.close()


async def test_code_lens(client):
    doc = open_doc(client, BART + "\n" + BART.replace("BEGIN Bart", "BEGIN Bart2"), "lens")
    lenses = await client.text_document_code_lens_async(types.CodeLensParams(text_document=doc.id))
    lenses = [lens for lens in lenses if lens.command.command]  # the control verdict's is a label
    titles = [lens.command.title for lens in lenses]
    per_model = ["Generate…", "Show generated code"]  # one lens for every target: the line stays short
    assert titles == per_model * 2
    k = len(per_model)
    assert [lens.range.start.line for lens in lenses] == [0] * k + [BART.count("\n") + 1] * k
    first = lenses[0].command
    assert first.command == "dcml.generate"
    # the first target for a client that cannot ask; all of them for one that offers a pick (VS Code)
    assert list(first.arguments) == [{"uri": doc.uri, "target": "java", "model": "Bart", "targets": list(TARGETS)}]
    doc.replace_all(doc.text + "BEGIN Broken\nEND;\n")
    lenses = await client.text_document_code_lens_async(types.CodeLensParams(text_document=doc.id))
    assert [lens for lens in lenses if lens.command.command] == []  # no code generation with errors
    doc.close()
