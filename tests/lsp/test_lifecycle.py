"""Start-up, capabilities, position encodings, the command line."""

from __future__ import annotations

import pytest
from dcml.motion_contract import COMMANDS as MOTION_COMMANDS
from lsprotocol import types

from .conftest import BART, open_doc

pytestmark = pytest.mark.asyncio(loop_scope="session")

EXPECTED_ENCODING = {"visual-studio-code": "utf-16", "neovim": "utf-8", "emacs": "utf-32"}


async def test_negotiates_the_position_encoding(client):
    assert client.encoding == EXPECTED_ENCODING[client.profile]


async def test_capabilities(client):
    caps = client.server_capabilities
    assert caps.text_document_sync.change == types.TextDocumentSyncKind.Incremental
    assert caps.text_document_sync.open_close and caps.text_document_sync.save
    legend = caps.semantic_tokens_provider.legend
    assert list(legend.token_types) == [
        "action", "parameter", "constant", "configuration", "variable", "function", "keyword", "number", "comment",
    ]  # fmt: skip
    assert caps.semantic_tokens_provider.full.delta and caps.semantic_tokens_provider.range
    assert "(" in caps.completion_provider.trigger_characters
    assert list(caps.signature_help_provider.trigger_characters) == ["(", ","]
    if client.capabilities.text_document.rename.prepare_support:
        assert caps.rename_provider.prepare_provider
    else:  # RenameOptions may only be sent to clients that support prepareRename (Emacs 29's eglot does not)
        assert caps.rename_provider is True
    assert caps.hover_provider and caps.definition_provider and caps.references_provider
    assert caps.document_highlight_provider and caps.document_symbol_provider and caps.workspace_symbol_provider
    assert caps.folding_range_provider and caps.document_formatting_provider and caps.inlay_hint_provider
    assert list(caps.code_action_provider.code_action_kinds) == [types.CodeActionKind.QuickFix]
    assert caps.code_lens_provider is not None and caps.diagnostic_provider.identifier == "dcml"
    assert set(caps.execute_command_provider.commands) == {"dcml.generate", "dcml.preview", *MOTION_COMMANDS}


async def test_bart_opens_clean(client):
    doc = open_doc(client, BART, "bart")
    assert await doc.diagnostics() == []
    doc.close()
