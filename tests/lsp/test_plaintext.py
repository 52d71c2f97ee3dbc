"""A client that asks for plain text (eglot without markdown-mode: hover contentFormat
["plaintext"]) gets plain text: no `**`, backticks or code fences, and the words and code kept."""

from __future__ import annotations

import pytest
import pytest_lsp
from lsprotocol import types
from pytest_lsp import LanguageClient, client_capabilities

from .conftest import BART, CONFIG, open_doc

pytestmark = pytest.mark.asyncio(loop_scope="module")

MARKUP = ("**", "`", "```")
TEXT = BART.replace("ACTION : left_f_s", "ACTION : /** The **front left** wheel speed, `rad/s`. */ left_f_s", 1)


def capabilities(formats: list[types.MarkupKind]) -> types.ClientCapabilities:
    caps = client_capabilities("emacs")
    td = caps.text_document
    td.hover.content_format = formats
    td.signature_help = types.SignatureHelpClientCapabilities(
        signature_information=types.ClientSignatureInformationOptions(documentation_format=formats)
    )
    td.completion.completion_item.documentation_format = formats
    return caps


FORMATS = {
    "plaintext-only": [types.MarkupKind.PlainText],
    "plaintext-first": [types.MarkupKind.PlainText, types.MarkupKind.Markdown],
}


@pytest_lsp.fixture(config=CONFIG, scope="module", params=sorted(FORMATS))
async def plain(request, lsp_client: LanguageClient, workspace_dir):
    params = types.InitializeParams(
        capabilities=capabilities(FORMATS[request.param]),
        root_uri=workspace_dir.as_uri(),
        workspace_folders=[types.WorkspaceFolder(uri=workspace_dir.as_uri(), name=workspace_dir.name)],
    )
    result = await lsp_client.initialize_session(params)
    encoding = result.capabilities.position_encoding or "utf-16"
    lsp_client.encoding = str(getattr(encoding, "value", encoding))  # type: ignore[attr-defined]
    lsp_client.root = workspace_dir  # type: ignore[attr-defined]
    yield
    await lsp_client.shutdown_session()


def assert_plain(content: types.MarkupContent | str | None) -> str:
    assert content is not None
    if isinstance(content, types.MarkupContent):
        assert content.kind == types.MarkupKind.PlainText, content
        content = content.value
    for mark in MARKUP:
        assert mark not in content, content
    return content


async def hover(client, doc, needle: str, delta: int = 1, nth: int = 0) -> str:
    found = await client.text_document_hover_async(
        types.HoverParams(text_document=doc.id, position=doc.pos(needle, delta, nth))
    )
    assert found is not None
    return assert_plain(found.contents)


async def test_hover_is_plain_text(plain):
    doc = open_doc(plain, TEXT, "plain")
    text = await hover(plain, doc, "k =", 0)
    assert text.startswith("variable k · model Bart"), text
    assert "k = " in text and "declared in VAR on line" in text  # the equation, without its fence
    text = await hover(plain, doc, "left_f_s", 0, nth=1)
    assert "The front left wheel speed, rad/s." in text, text  # the doc comment, markup removed
    text = await hover(plain, doc, "Bart", 0)
    assert text.startswith("model Bart · package robotics.models") and "\n- actions u (4)" in text, text
    text = await hover(plain, doc, "PACKAGE", 0)
    assert text.startswith("PACKAGE — ") and "e.g. PACKAGE : robotics.models;" in text, text
    doc.close()


async def test_completion_documentation_is_plain_text(plain):
    doc = open_doc(plain, TEXT, "plain")
    result = await plain.text_document_completion_async(
        types.CompletionParams(text_document=doc.id, position=doc.pos("sin(phi_front)", 0))
    )
    items = {item.label: item for item in result.items}
    assert "left_f_s" in items
    assert "The front left wheel speed, rad/s." in assert_plain(items["left_f_s"].documentation)
    doc.close()


async def test_signature_help_documentation_is_plain_text(plain):
    doc = open_doc(plain, TEXT, "plain")
    found = await plain.text_document_signature_help_async(
        types.SignatureHelpParams(text_document=doc.id, position=doc.pos("cos(", len("cos(")))
    )
    (signature,) = found.signatures
    assert "Cosine of x" in assert_plain(signature.documentation)
    doc.close()
