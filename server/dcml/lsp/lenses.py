"""Code lenses per model (the control verdict, generate, show generated code, Simulate and Plan when
a scenario names the model: see `scenario_files`) and inlay hints (state indices y[i])."""

from __future__ import annotations

from pathlib import Path

from lsprotocol import types
from pygls.uris import to_fs_path

from ..codegen.targets import TITLES
from ..language.facts import PENDING
from ..language.model import Model
from ..language.services.hover import ANALYSING
from ..language.services.outline import state_hints
from ..motion_contract import COMMANDS
from . import scenario_files, workspace
from .server import DcmlServer, guarded


def verdict_lens(ls: DcmlServer, model: Model, at: types.Range) -> types.CodeLens | None:
    """The lens stating the model's control verdict (its analysis's one-line summary); while the
    analysis runs, "analysing…" for a client that will be asked to refresh, else none. A lens only
    looks: the analyses are started after the diagnostics, or by a hover."""
    found = ls.analyses.of(model, schedule=False)
    if found is None or (found is PENDING and not ls.analyses.refreshable()):
        return None
    title = ANALYSING if found is PENDING else found.summary
    return types.CodeLens(range=at, command=types.Command(title=title, command=""))


#: Unreadable scenario files already reported (each modification once), a bounded memory.
_reported: dict[scenario_files.Broken, None] = {}


def report_problems(ls: DcmlServer, problems: list[scenario_files.Broken]) -> None:
    """Say each unreadable scenario file once (per modification) in the log: its lenses are missing."""
    for problem in problems:
        if problem not in _reported:
            _reported[problem] = None
            ls.log(f"dcml-lsp: {problem.message}", types.MessageType.Warning)
    while len(_reported) > 256:
        del _reported[next(iter(_reported))]


def motion_lenses(ls: DcmlServer, uri: str, models: list[Model], lines) -> list[types.CodeLens]:
    """ "Simulate" on each model a scenario that can be simulated names (a [simulation] table with
    t_end), "Plan" on each whose scenario has a [plan] table; each with the first such scenario."""
    path = to_fs_path(uri) if uri.startswith("file:") else None
    if not path:
        return []
    problems: list[scenario_files.Broken] = []
    found = scenario_files.scenarios(Path(path), [m.name for m in models], workspace.folders(ls), problems)
    report_problems(ls, problems)
    lenses = []
    for model in models:
        at = lines.span_range(model.absolute(model.syntax.begin_span))
        for command in ("dcml.simulate", "dcml.plan"):
            scenario = scenario_files.best(found[model.name], plan=command == "dcml.plan")
            if scenario is not None:
                args = [{"uri": uri, "model": model.name, "scenario": str(scenario.path)}]
                lens = types.Command(title=COMMANDS[command], command=command, arguments=args)
                lenses.append(types.CodeLens(range=at, command=lens))
    return lenses


def register(server: DcmlServer) -> None:
    @server.feature(types.TEXT_DOCUMENT_CODE_LENS, types.CodeLensOptions(resolve_provider=False))
    @guarded(list)
    def code_lens(ls: DcmlServer, params: types.CodeLensParams) -> list[types.CodeLens]:
        doc = ls.document(params.text_document.uri)
        if doc is None or not ls.settings.code_lens:
            return []
        document = doc.analysis()
        lenses = []
        targets = ls.settings.targets
        for model in document.models:
            at = doc.lines.span_range(model.absolute(model.syntax.begin_span))
            verdict = verdict_lens(ls, model, at)
            if verdict is not None:
                lenses.append(verdict)
            if document.has_errors:
                continue  # code generation refuses documents with errors
            for target in targets:
                args = [{"uri": doc.uri, "target": target, "model": model.name}]
                command = types.Command(
                    title=f"Generate {TITLES.get(target, target)}", command="dcml.generate", arguments=args
                )
                lenses.append(types.CodeLens(range=at, command=command))
            args = [{"uri": doc.uri, "target": targets[0], "model": model.name}]
            command = types.Command(title="Show generated code", command="dcml.preview", arguments=args)
            lenses.append(types.CodeLens(range=at, command=command))
        clean = [m for m in document.models if not any(d.is_error for d in m.diagnostics)]
        return lenses + motion_lenses(ls, doc.uri, clean, doc.lines)

    @server.feature(types.TEXT_DOCUMENT_INLAY_HINT, types.InlayHintOptions(resolve_provider=False))
    @guarded(list)
    def inlay_hints(ls: DcmlServer, params: types.InlayHintParams) -> list[types.InlayHint]:
        doc = ls.document(params.text_document.uri)
        if doc is None or not ls.settings.inlay_hints:
            return []
        lines = doc.lines
        start, end = lines.offsets(params.range)
        return [
            types.InlayHint(
                position=lines.position(offset),
                label=label,
                kind=types.InlayHintKind.Type,
                padding_left=True,
                tooltip=f"index of this configuration variable in the state vector: {label} in generated code",
            )
            for offset, label in state_hints(doc.analysis(), start, end)
        ]
