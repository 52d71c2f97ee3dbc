"""The child process that runs one motion command for the language server (`python -m
dcml.jobs.motion_child`): SymPy, SciPy and OMPL work in a process of its own, so the server's
interpreter lock stays free for hover and typing, and a cancelled run is simply ended.

Standard input: one JSON line, the job `{kind, uri, path, text, model, scenario, at, outDir}`
(`kind`: simulate, plan, track or analyze; `text`: the document as the editor has it; `outDir`: the
checked output folder); then, optionally, the line `stop` (a plan ends early with its best path; a
track tracks its plan's best path so far, and answers with that).
Standard output: JSON lines `{"progress": message, "percentage": n}`, then one `{"result": …}`
(see `dcml.motion_contract.result`) or `{"error": {"kind": …, "message": …}}`. The jobs layer,
so that it may use the simulation and planning layers (the server may not), and runs the same jobs
as the command line, so both say the same; no LSP types here.
"""

from __future__ import annotations

import io
import json
import os
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO, TypeVar

from .. import motion_contract as contract
from .. import outputs
from .. import scenario as scenarios
from ..extras import missing_extra
from ..language import Analyzer, Model
from . import analyze as analyze_job
from . import simulate as simulate_job
from .needs import first_missing


class Failure(Exception):
    """The job cannot be done: `kind` is one of `contract.FAILURE_KINDS`."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind, self.message = kind, message


Say = Callable[[str, int], None]


#: The protocol's stream: the process's standard output as it was given. File descriptor 1 itself then
#: leads to standard error, so that a library printing (Python or C++, such as OMPL's log) cannot
#: break a message.
_OUT: TextIO | None = None
T = TypeVar("T")


def _emit(message: dict[str, Any]) -> None:
    out = _OUT if _OUT is not None else sys.stdout
    out.write(json.dumps(message) + "\n")
    out.flush()


def _progress(message: str, percentage: int) -> None:
    _emit({"progress": message, "percentage": max(0, min(100, int(percentage)))})


def _model(job: dict[str, Any]) -> Model:
    """The model, from the document's text as the editor has it; refused with its first error."""
    document = Analyzer().analyze(job["text"])
    models = [m for m in document.models if m.name == job["model"]]
    if not models:
        names = ", ".join(m.name for m in document.models) or "none"
        raise Failure("document", f"no model `{job['model']}` in the document (models: {names})")
    model = models[0]
    errors = [d for d in model.diagnostics if d.is_error]
    if errors:
        first = errors[0]
        more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
        raise Failure(
            "document", f"fix the errors first: line {first.span.line + 1}: {first.code} {first.message}{more}"
        )
    return model


def _extra(names: tuple[str, ...], extra: str, purpose: str) -> None:
    missing = first_missing(names)
    if missing is not None:
        raise Failure("extra", f"{missing_extra(purpose, extra)} ({missing} is missing)")


def _files(job: dict[str, Any], kind: str) -> dict[str, Path]:
    """The files `kind` writes, checked by the editor's rules (`dcml.outputs`, strict): the folder the
    server checked, still the same (no link put in its way since), and no link nor hard-linked file
    at any name."""
    out = Path(job["outDir"])
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise Failure("output", f"cannot create the output folder {out}: {e.strerror or e}") from None
    if os.path.realpath(out) != str(out):
        raise Failure("output", f"the output folder {out} leads to {os.path.realpath(out)} now; not written")
    files = {role: out / name for role, name in contract.outputs(kind, job["model"]).items()}
    for path in files.values():
        try:
            outputs.check(path, strict=True)
        except OSError as e:
            raise Failure("output", f"refused: {path}: {e.strerror or e}") from None
    return files


def _written(write: Callable[[], T]) -> T:
    """`write()`, its refusal or I/O error a failure of kind "output" naming the file."""
    try:
        return write()
    except OSError as e:
        raise Failure("output", f"cannot write {e.filename or 'an output'}: {e.strerror or e}") from None


def _svg(path: Path | None) -> str | None:
    return path.read_text(encoding="utf-8") if path is not None and path.is_file() else None


def _panel_svg(job: dict[str, Any], draw) -> str | None:
    """The plot drawn for the client's panel (`panelWidth`), else None (the written file is shown)."""
    width = job.get("panelWidth")
    if not width:
        return None
    _progress("drawing the plot for the panel", 97)
    return draw(float(width)).decode("utf-8")


def simulate(job: dict[str, Any], stop: threading.Event) -> dict[str, Any]:
    _extra(simulate_job.NEEDS_TO_DRAW, "sim", "simulation")
    from ..simulation import SimulationError

    model = _model(job)
    _progress("reading the scenario", 5)
    try:
        scenario = scenarios.read(job["scenario"])
        _same_model(job, scenario)
        setup = scenarios.bind_simulation(scenario, model, plotting=True)
    except OSError as e:
        raise Failure("scenario", f"cannot read {job['scenario']}: {e.strerror or e}") from None
    except scenarios.ScenarioError as e:
        raise Failure("scenario", e.message) from None
    _progress(f"simulating {model.name} to t = {setup.t_end:g} s", 20)
    try:
        done = simulate_job.run(model, setup)  # a run stopped at a limit is shown, with why it stopped
    except SimulationError as e:
        raise Failure("numerical", e.message) from None
    _progress("drawing the plot", 80)
    files = _files(job, "simulate")
    written = _written(lambda: simulate_job.write(done.trajectory, model, setup, files, strict=True))
    details = simulate_job.summary(done.trajectory, model, job["path"], setup, written, done.stopped)
    return contract.result(
        "dcml.simulate",
        model.name,
        job["uri"],
        job["scenario"],
        simulate_job.text({**details, "written": {}}).rstrip("\n"),  # the files are the result's own list
        details,
        written,
        job["outDir"],
        _panel_svg(job, lambda width: simulate_job.panel_svg(done.trajectory, model, setup, width))
        or _svg(Path(written["plot"])),
    )


def _same_model(job: dict[str, Any], scenario: scenarios.Scenario) -> None:
    """The scenario's `[model] name`, when it gives one, is the model the job runs (a scenario for
    another model, or for one that does not exist, is not run on this one: its t_end or plan would
    not be this model's)."""
    named = scenario.model_name
    if named is None or named == job["model"]:
        return
    names = [m.name for m in Analyzer().analyze(job["text"]).models]
    listed = f"the document's models: {', '.join(names) or 'none'}"
    if named in names:
        problem, fix = f"is `{named}`, another model of the document ({listed})", f"run it from `{named}`'s lens"
    else:
        problem, fix = f"`{named}` is no model of the document ({listed})", f'write name = "{job["model"]}"'
    raise scenarios.ScenarioError(scenario.source, "model.name", f"{problem}, not `{job['model']}`", fix)


def plan(job: dict[str, Any], stop: threading.Event) -> dict[str, Any]:
    try:
        from ..planning import PlanError
        from . import plan as plan_job
    except ImportError as e:
        raise Failure("extra", f"{missing_extra('planning', 'plan')} ({e})") from None
    model = _model(job)  # the document as the editor has it (as simulate runs it), not the file on disk
    try:
        scenario = scenarios.read(job["scenario"])
        _same_model(job, scenario)
    except OSError as e:
        raise Failure("scenario", f"cannot read {job['scenario']}: {e.strerror or e}") from None
    except scenarios.ScenarioError as e:
        raise Failure("scenario", e.message) from None

    def progress(fraction: float, message: str) -> None:
        _progress(message or "planning", int(5 + 85 * max(0.0, min(1.0, fraction))))

    _progress("planning", 5)
    try:
        found = plan_job.plan(scenario, model, should_stop=stop.is_set, progress=progress)
    except scenarios.ScenarioError as e:
        raise Failure("scenario", e.message) from None
    except PlanError as e:
        raise Failure("extra" if "install" in e.message else "numerical", e.message) from None
    files = _files(job, "plan")
    _progress("drawing the plot", 95)
    _written(lambda: plan_job.write(found, files, strict=True))
    details = found.summary()
    return contract.result(
        "dcml.plan",
        job["model"],
        job["uri"],
        job["scenario"],
        plan_job.brief(details, found.stopped),
        details,
        {role: str(path) for role, path in files.items()},
        job["outDir"],
        _panel_svg(job, lambda width: plan_job.panel_svg(found, width)) or _svg(files["plot"]),
        cancelled=found.stopped,
    )


def track(job: dict[str, Any], stop: threading.Event) -> dict[str, Any]:
    """`dcml track` for the editor: the reference (planned or simulated), the LQR and the closed loop,
    its CSV and its plot (the reference against the closed loop). When stopped it answers with what it
    tracked (`cancelled`): a plan's reference is the plan's best path by then (as a stopped `dcml.plan`
    answers); the law, the loop and the plot are made along the reference it has."""
    model = _model(job)  # the document as the editor has it
    try:
        scenario = scenarios.read(job["scenario"])
        _same_model(job, scenario)
    except OSError as e:
        raise Failure("scenario", f"cannot read {job['scenario']}: {e.strerror or e}") from None
    except scenarios.ScenarioError as e:
        raise Failure("scenario", e.message) from None
    try:
        from ..planning.plan_errors import PlanError
        from . import track as track_job
    except ImportError as e:
        raise Failure("extra", f"{missing_extra('tracking', 'sim')} ({e})") from None
    planned = track_job.source(scenario) == "plan"
    if planned:
        _extra(track_job.PLAN_NEEDS, "plan", "tracking along a plan")
    else:
        _extra(track_job.NEEDS, "sim", "tracking")

    def progress(fraction: float, message: str) -> None:
        _progress(message or "planning the reference", int(5 + 65 * max(0.0, min(1.0, fraction))))

    _progress("planning the reference" if planned else "simulating the reference", 5)
    try:
        done = track_job.track(scenario, model, should_stop=stop.is_set, progress=progress if planned else None)
    except scenarios.ScenarioError as e:
        raise Failure("scenario", e.message) from None
    except PlanError as e:
        raise Failure("extra" if "install" in e.message else "numerical", e.message) from None
    files = _files(job, "track")
    _progress("drawing the plot", 90)
    written = _written(lambda: track_job.write(done, files, strict=True))
    details = {"file": job["path"], **done.summary(), "written": written}
    summary = track_job.text({**details, "written": {}}).rstrip("\n")  # the files are the result's own list
    cancelled = stop.is_set()
    if cancelled:
        summary += "\n  cancelled: this is what was tracked when the request was cancelled"
    return contract.result(
        "dcml.track",
        job["model"],
        job["uri"],
        job["scenario"],
        summary,
        details,
        written,
        job["outDir"],
        _panel_svg(job, lambda width: _track_panel_svg(done, width)) or _svg(files["plot"]),
        cancelled=cancelled,
    )


def _track_panel_svg(result, width: float) -> bytes:
    """The tracking plot drawn for a panel `width` pixels wide (the written file keeps the scenario's size)."""
    import dataclasses

    from ..control import tracking_plot
    from .simulate import panel_size

    size = tuple(result.drawing.get("size") or (12.0, 7.0))
    drawing = {**result.drawing, "size": panel_size(size, width)}
    return tracking_plot.render(dataclasses.replace(result, drawing=drawing), "svg")


def analyze(job: dict[str, Any], stop: threading.Event) -> dict[str, Any]:
    _extra(("sympy",), "analysis", "control analysis")
    from ..analysis import AnalysisError
    from ..symbolic import SymbolicError

    model = _model(job)
    _progress(f"analysing {model.name}", 10)
    try:
        analysis, linear = analyze_job.analyze(model, at=job.get("at"), progress=_progress)
    except SymbolicError as e:
        raise Failure("document", f"model `{model.name}` cannot be analysed: {e}") from None
    except AnalysisError as e:
        raise Failure("document", str(e)) from None
    details = analysis.to_json()
    if linear is not None:
        details["linearization"] = linear.to_json()
    text = analyze_job.describe(model, analysis, linear)
    report = _files(job, "analyze")["report"]
    _written(lambda: outputs.write(report, (text + "\n").encode("utf-8"), strict=True))
    files = {"report": str(report)}
    return contract.result("dcml.analyze", model.name, job["uri"], None, text, details, files, job["outDir"], None)


JOBS = {"simulate": simulate, "plan": plan, "track": track, "analyze": analyze}


def _listen(stop: threading.Event, kind: str) -> None:
    for line in sys.stdin:
        if line.strip() == "stop":
            stop.set()
    # the server went away: a plan stops at once; nobody waits for the rest of the others
    stop.set()
    if kind != "plan":
        os._exit(0)


#: The child's niceness: the user waits for this run, but typing in the editor comes first on a
#: shared core (the background analyses run at 10).
NICENESS = 5


def main() -> int:
    global _OUT
    if hasattr(os, "nice"):  # (not on Windows)
        os.nice(NICENESS)
    sys.stdout.flush()
    _OUT = os.fdopen(os.dup(1), "w", encoding="utf-8")
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    job = json.loads(sys.stdin.readline())
    stop = threading.Event()
    threading.Thread(target=_listen, args=(stop, job.get("kind")), daemon=True).start()
    try:
        _emit({"result": JOBS[job["kind"]](job, stop)})
    except Failure as e:
        _emit({"error": {"kind": e.kind, "message": e.message}})
        return 1
    except Exception as e:  # a bug: the server logs it and says so
        import traceback

        text = io.StringIO()
        traceback.print_exc(file=text)
        _emit({"error": {"kind": "internal", "message": f"{type(e).__name__}: {e}", "trace": text.getvalue()}})
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
