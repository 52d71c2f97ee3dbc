"""Document symbols (model → sections → names, equations), workspace symbols over the workspace
folders' .dcml files, and folding ranges: each computed on a worker thread from snapshots taken
when the request arrives (see `server.offloaded`)."""

from __future__ import annotations

from lsprotocol import types

from ..language.services import outline
from . import workspace
from .positions import LineMap
from .server import Background, Cancelled, DcmlServer, offloaded

KINDS = {
    outline.SymbolKind.MODEL: types.SymbolKind.Class,
    outline.SymbolKind.PACKAGE: types.SymbolKind.Package,
    outline.SymbolKind.SECTION: types.SymbolKind.Namespace,
    outline.SymbolKind.ACTION: types.SymbolKind.Event,
    outline.SymbolKind.PARAM: types.SymbolKind.Property,
    outline.SymbolKind.CONST: types.SymbolKind.Constant,
    outline.SymbolKind.CONFIG: types.SymbolKind.Field,
    outline.SymbolKind.VAR: types.SymbolKind.Variable,
    outline.SymbolKind.EQUATIONS: types.SymbolKind.Namespace,
    outline.SymbolKind.EQUATION: types.SymbolKind.Function,
}
_FOLD_KINDS = {
    outline.FoldKind.REGION: types.FoldingRangeKind.Region,
    outline.FoldKind.COMMENT: types.FoldingRangeKind.Comment,
}


def document_symbol(lines: LineMap, node: outline.OutlineNode) -> types.DocumentSymbol:
    return types.DocumentSymbol(
        name=node.name,
        kind=KINDS[node.kind],
        detail=node.detail or None,
        range=lines.range(node.start, node.end),
        selection_range=lines.range(node.name_start, node.name_end),
        children=[document_symbol(lines, c) for c in node.children],
    )


def flat_symbols(uri: str, lines: LineMap, nodes, container: str | None = None) -> list[types.SymbolInformation]:
    """Models and declared names, for clients without hierarchical symbols and for workspace symbols."""
    found = []
    for node in nodes:
        if node.kind in (outline.SymbolKind.SECTION, outline.SymbolKind.EQUATIONS):
            found.extend(flat_symbols(uri, lines, node.children, container))
            continue
        if node.kind is outline.SymbolKind.EQUATION:
            continue
        found.append(
            types.SymbolInformation(
                name=node.name,
                kind=KINDS[node.kind],
                location=types.Location(uri=uri, range=lines.range(node.name_start, node.name_end)),
                container_name=container,
            )
        )
        if node.kind is outline.SymbolKind.MODEL:
            found.extend(flat_symbols(uri, lines, node.children, node.name))
    return found


def matches(query: str, name: str) -> bool:
    """The query's characters appear in the name in order, ignoring case."""
    rest = iter(name.lower())
    return all(ch in rest for ch in query.lower())


#: At most this many workspace symbols are answered (the client filters further as the user types).
MAX_WORKSPACE_SYMBOLS = 1000


def register(server: DcmlServer) -> None:
    @server.feature(types.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    @offloaded(list)
    def document_symbols(ls: DcmlServer, params: types.DocumentSymbolParams):
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return []
        snapshot = doc.snapshot()
        hierarchical = ls.capability("text_document.document_symbol.hierarchical_document_symbol_support", False)

        def work(cancelled):
            nodes = outline.outline(snapshot.analysis())
            if hierarchical:
                return [document_symbol(snapshot.lines, n) for n in nodes]
            return flat_symbols(snapshot.uri, snapshot.lines, nodes)

        return Background(work)

    @server.feature(types.WORKSPACE_SYMBOL)
    @offloaded(list)
    def workspace_symbols(ls: DcmlServer, params: types.WorkspaceSymbolParams):
        query = params.query.strip()
        snapshots = [doc.snapshot() for doc in ls.documents]
        roots, limit, encoding = workspace.folders(ls), ls.settings.max_workspace_files, ls.documents.encoding

        def work(cancelled) -> list[types.SymbolInformation]:
            found: list[types.SymbolInformation] = []
            for uri, document, lines in workspace.documents(snapshots, roots, limit, encoding, cancelled):
                if cancelled():
                    raise Cancelled
                for symbol in flat_symbols(uri, lines, outline.outline(document)):
                    if matches(query, symbol.name):
                        found.append(symbol)
                        if len(found) >= MAX_WORKSPACE_SYMBOLS:
                            return found
            return found

        return Background(work)

    @server.feature(types.TEXT_DOCUMENT_FOLDING_RANGE)
    @offloaded(list)
    def folding(ls: DcmlServer, params: types.FoldingRangeParams):
        doc = ls.document(params.text_document.uri)
        if doc is None:
            return []
        snapshot = doc.snapshot()

        def work(cancelled) -> list[types.FoldingRange]:
            lines = snapshot.lines
            seen: set[tuple[int, int]] = set()
            ranges = []
            for fold in outline.folds(snapshot.analysis()):
                start, end = lines.position(fold.start).line, lines.position(fold.end).line
                if end > start and (start, end) not in seen:
                    seen.add((start, end))
                    ranges.append(types.FoldingRange(start_line=start, end_line=end, kind=_FOLD_KINDS[fold.kind]))
            return ranges

        return Background(work)
