"""Settings through workspace/configuration and workspace/didChangeConfiguration; a server
without a workspace folder."""

from __future__ import annotations

import asyncio

import pytest
import pytest_lsp
from lsprotocol import types
from pygls.exceptions import JsonRpcException
from pytest_lsp import ClientServerConfig, LanguageClient, client_capabilities

from .conftest import BART, SERVER, make_client, open_doc

pytestmark = pytest.mark.asyncio(loop_scope="module")


@pytest_lsp.fixture(config=ClientServerConfig(server_command=SERVER, client_factory=make_client), scope="module")
async def configured(lsp_client: LanguageClient):
    lsp_client.set_configuration({"inlayHints": {"enabled": False}, "targets": ["python", "c"]}, section="dcml")
    params = types.InitializeParams(  # no workspace folder
        capabilities=client_capabilities("visual-studio-code"), initialization_options={"targets": ["java"]}
    )
    result = await lsp_client.initialize_session(params)
    lsp_client.encoding = "utf-16"
    lsp_client.pull = False
    lsp_client.root = None
    lsp_client.profile = "visual-studio-code"
    assert result.capabilities.position_encoding == types.PositionEncodingKind.Utf16
    yield
    await lsp_client.shutdown_session()


async def hints(client, doc) -> list[types.InlayHint]:
    return list(
        await client.text_document_inlay_hint_async(
            types.InlayHintParams(text_document=doc.id, range=doc.range(0, len(doc.text)))
        )
    )


async def lens_titles(client, doc) -> list[str]:
    """The titles of the lenses that run a command (the control verdict's is a label: see
    test_analysis_lsp.py)."""
    lenses = await client.text_document_code_lens_async(types.CodeLensParams(text_document=doc.id))
    return [lens.command.title for lens in lenses if lens.command.command]


async def eventually(check, timeout: float = 10) -> None:
    deadline = asyncio.get_running_loop().time() + timeout
    while not await check():
        assert asyncio.get_running_loop().time() < deadline, "the setting never took effect"
        await asyncio.sleep(0.02)


def _doc(client, tmp_path):
    client.root = tmp_path
    return open_doc(client, BART, "settings")


async def test_configuration_is_read_and_refreshed(configured, tmp_path):
    client = configured
    doc = _doc(client, tmp_path)
    await doc.diagnostics()

    async def disabled() -> bool:
        return await hints(client, doc) == []

    await eventually(disabled)  # workspace/configuration answered after `initialized`
    assert await lens_titles(client, doc) == ["Generate…", "Show generated code"]  # python or c

    client.set_configuration({"inlayHints": {"enabled": True}, "codeLens": {"enabled": False}}, section="dcml")
    client.workspace_did_change_configuration(types.DidChangeConfigurationParams(settings=None))

    async def enabled() -> bool:
        return len(await hints(client, doc)) == 9

    await eventually(enabled)  # pulled again on didChangeConfiguration
    assert await lens_titles(client, doc) == []
    assert client.refreshes >= 1  # VS Code refreshes its code lenses when asked

    client.workspace_did_change_configuration(
        types.DidChangeConfigurationParams(settings={"dcml": {"inlayHints": {"enabled": False}, "targets": ["cpp"]}})
    )  # pushed settings are taken as they are
    await eventually(disabled)
    assert await lens_titles(client, doc) == ["Generate C++", "Show generated code"]

    client.workspace_did_change_configuration(
        types.DidChangeConfigurationParams(settings={"dcml": {"inlayHints": "yes", "targets": 7, "debounce": -3}})
    )  # wrong values fall back to the defaults, or to the initialization options
    await eventually(enabled)
    assert await lens_titles(client, doc) == ["Generate Java", "Show generated code"]
    doc.close()


async def test_generate_needs_a_workspace_folder(configured, tmp_path):
    client = configured
    doc = _doc(client, tmp_path)
    with pytest.raises(JsonRpcException, match="none is open"):
        await client.workspace_execute_command_async(
            types.ExecuteCommandParams(command="dcml.generate", arguments=[{"uri": doc.uri, "target": "python"}])
        )
    doc.close()
