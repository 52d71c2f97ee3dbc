"""Code lenses per model and inlay hints (state indices y[i]). A model's lens line puts what a user
clicks first first, and stays short: Simulate, Plan and Track when a scenario names the model (see
`scenario_files`), one "Generate…" (the client picks a target; see `generate_lens`), "Show generated
code", and last the control verdict, a label whose length changes when the analysis ends (it is in the
model's hover too)."""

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


def motion_lenses(ls: DcmlServer, uri: str, models: list[Model], lines) -> dict[str, list[types.CodeLens]]:
    """Model name → its lenses "Simulate" (a scenario that can be simulated names it: a [simulation]
    table with t_end), "Plan" (its scenario has a [plan] table) and "Track" (a [track] table), in this
    order; each with the first such scenario."""
    path = to_fs_path(uri) if uri.startswith("file:") else None
    if not path:
        return {}
    problems: list[scenario_files.Broken] = []
    found = scenario_files.scenarios(Path(path), [m.name for m in models], workspace.folders(ls), problems)
    report_problems(ls, problems)
    lenses: dict[str, list[types.CodeLens]] = {}
    for model in models:
        at = lines.span_range(model.absolute(model.syntax.begin_span))
        for command in ("dcml.simulate", "dcml.plan", "dcml.track"):
            scenario = scenario_files.best(found[model.name], command == "dcml.plan", command == "dcml.track")
            if scenario is not None:
                args = [{"uri": uri, "model": model.name, "scenario": str(scenario.path)}]
                lens = types.Command(title=COMMANDS[command], command=command, arguments=args)
                lenses.setdefault(model.name, []).append(types.CodeLens(range=at, command=lens))
    return lenses


def generate_lens(uri: str, model: str, targets: list[str], at: types.Range) -> types.CodeLens:
    """One lens for code generation, however many targets are offered: "Generate…" runs `dcml.generate`
    for the first target, and lists them all in `targets`, so that a client that can ask (VS Code's
    extension) offers a pick of them; with one target its title names it."""
    title = f"Generate {TITLES.get(targets[0], targets[0])}" if len(targets) == 1 else "Generate…"
    args: dict[str, object] = {"uri": uri, "target": targets[0], "model": model}
    if len(targets) > 1:
        args["targets"] = list(targets)
    return types.CodeLens(range=at, command=types.Command(title=title, command="dcml.generate", arguments=[args]))


def register(server: DcmlServer) -> None:
    @server.feature(types.TEXT_DOCUMENT_CODE_LENS, types.CodeLensOptions(resolve_provider=False))
    @guarded(list)
    def code_lens(ls: DcmlServer, params: types.CodeLensParams) -> list[types.CodeLens]:
        doc = ls.document(params.text_document.uri)
        if doc is None or not ls.settings.code_lens:
            return []
        document = doc.analysis()
        targets = ls.settings.targets
        clean = [m for m in document.models if not any(d.is_error for d in m.diagnostics)]
        motion = motion_lenses(ls, doc.uri, clean, doc.lines)
        lenses: list[types.CodeLens] = []
        for model in document.models:
            at = doc.lines.span_range(model.absolute(model.syntax.begin_span))
            lenses += motion.get(model.name, [])
            if not document.has_errors:  # code generation refuses documents with errors
                lenses.append(generate_lens(doc.uri, model.name, targets, at))
                args = [{"uri": doc.uri, "target": targets[0], "model": model.name}]
                command = types.Command(title="Show generated code", command="dcml.preview", arguments=args)
                lenses.append(types.CodeLens(range=at, command=command))
            verdict = verdict_lens(ls, model, at)
            if verdict is not None:
                lenses.append(verdict)
        return lenses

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
