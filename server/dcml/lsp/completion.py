"""Completion and signature help."""

from __future__ import annotations

from lsprotocol import types

from ..language.services import completion as service
from ..language.services.context import context_at
from ..language.services.signature import signature_at
from .plaintext import markup, plain_text, prefers_markdown
from .server import DcmlServer, guarded

_KINDS = {
    service.ItemKind.KEYWORD: types.CompletionItemKind.Keyword,
    service.ItemKind.ACTION: types.CompletionItemKind.Event,
    service.ItemKind.PARAM: types.CompletionItemKind.Property,
    service.ItemKind.CONST: types.CompletionItemKind.Constant,
    service.ItemKind.CONFIG: types.CompletionItemKind.Field,
    service.ItemKind.VAR: types.CompletionItemKind.Variable,
    service.ItemKind.FUNCTION: types.CompletionItemKind.Function,
    service.ItemKind.BUILTIN_CONSTANT: types.CompletionItemKind.Constant,
    service.ItemKind.EQUATION: types.CompletionItemKind.Reference,
    service.ItemKind.SNIPPET: types.CompletionItemKind.Snippet,
}


def register(server: DcmlServer) -> None:
    @server.feature(
        types.TEXT_DOCUMENT_COMPLETION,
        types.CompletionOptions(trigger_characters=["(", ",", ":", "["], resolve_provider=False),
    )
    @guarded(lambda: types.CompletionList(is_incomplete=False, items=[]))
    def complete(ls: DcmlServer, params: types.CompletionParams) -> types.CompletionList:
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return types.CompletionList(is_incomplete=False, items=[])
        document = doc.analysis()
        lines = doc.lines
        offset = lines.offset(params.position)
        ctx = context_at(document, offset)
        candidates = service.completions_for(document, ctx)
        snippets = bool(ls.capability("text_document.completion.completion_item.snippet_support", False))
        formats = ls.capability("text_document.completion.completion_item.documentation_format", None)
        markdown = prefers_markdown(formats, default=False)
        replace = lines.range(ctx.prefix_start, offset)
        items = [_item(c, snippets, markdown, replace) for c in candidates]
        return types.CompletionList(is_incomplete=False, items=items)

    @server.feature(
        types.TEXT_DOCUMENT_SIGNATURE_HELP,
        types.SignatureHelpOptions(trigger_characters=["(", ","], retrigger_characters=[","]),
    )
    @guarded()
    def signature_help(ls: DcmlServer, params: types.SignatureHelpParams) -> types.SignatureHelp | None:
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return None
        hint = signature_at(doc.analysis(), doc.lines.offset(params.position))
        if hint is None:
            return None
        fn = hint.function
        formats = ls.capability("text_document.signature_help.signature_information.documentation_format", None)
        doc_text = markup(fn.doc, formats) if formats else fn.doc
        parameters = [types.ParameterInformation(label=p) for p in fn.params]
        active = min(hint.active, max(fn.arity - 1, 0))
        signature = types.SignatureInformation(
            label=fn.signature, documentation=doc_text, parameters=parameters, active_parameter=active
        )
        return types.SignatureHelp(signatures=[signature], active_signature=0, active_parameter=active)


def _item(c: service.Completion, snippets: bool, markdown: bool, replace: types.Range) -> types.CompletionItem:
    use_snippet = snippets and bool(c.snippet)
    text = c.snippet if use_snippet else c.insert_text
    documentation = None
    if c.documentation:
        documentation = (
            types.MarkupContent(kind=types.MarkupKind.Markdown, value=c.documentation)
            if markdown
            else plain_text(c.documentation)
        )
    return types.CompletionItem(
        label=c.label,
        kind=_KINDS.get(c.kind),
        detail=c.detail or None,
        documentation=documentation,
        sort_text=f"{c.group:02d}{c.label}",
        filter_text=c.filter or None,
        insert_text_format=types.InsertTextFormat.Snippet if use_snippet else types.InsertTextFormat.PlainText,
        text_edit=types.TextEdit(range=replace, new_text=text),
    )
