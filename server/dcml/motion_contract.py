"""The contract of the motion commands `dcml.simulate`, `dcml.plan`, `dcml.track` and `dcml.analyze`: their
arguments, their result and their errors, in one place (docs/commands.md describes the same; the
editor clients and the tests use these names). Plain data, no LSP types: the server's
`dcml.lsp.motion`, the child process that does the work (`dcml.jobs.motion_child`) and the tests
import it.

Arguments (one object, `workspace/executeCommand`'s first argument):

    dcml.simulate {uri, model, scenario?, outputDir?}
    dcml.plan     {uri, model, scenario, outputDir?}
    dcml.track    {uri, model, scenario, outputDir?}
    dcml.analyze  {uri, model, at?, outputDir?}

`uri` is the `.dcml` document (the open buffer's text is used when it is open), `model` the model's
name, `scenario` a scenario file (a path or a file:// URI; for `dcml.simulate` the one found for the
model when left out), `at` a point `{name: number}` to linearize at, `outputDir` overrides the
setting `outputDirectory` and follows `dcml.generate`'s rules (inside a workspace folder only).

Result (`RESULT_KEYS`): see `result`.
"""

from __future__ import annotations

import math
from typing import Any, Final

#: Command id → the title of its code lens and palette entry (editors show these words).
COMMANDS: Final = {
    "dcml.simulate": "Simulate",
    "dcml.plan": "Plan",
    "dcml.track": "Track",
    "dcml.analyze": "Analyze",
}
#: The command id → what the child process is asked to do.
KINDS: Final = {"dcml.simulate": "simulate", "dcml.plan": "plan", "dcml.track": "track", "dcml.analyze": "analyze"}
#: The keys every result has.
RESULT_KEYS: Final = (
    "command",
    "model",
    "uri",
    "scenario",
    "summary",
    "details",
    "files",
    "outputDir",
    "svg",
    "cancelled",
)

# -- error codes (JSON-RPC / LSP) -----------------------------------------------------------------
#: Arguments of the wrong shape: the message names the argument.
INVALID_PARAMS: Final = -32602
#: A valid request that cannot be carried out: the model has errors, the scenario is wrong, no
#: scenario found, the output folder refused, the `sim`/`analysis`/`plan` extra missing, a
#: numerical failure. `data.kind` says which (one of `FAILURE_KINDS`).
REQUEST_FAILED: Final = -32803
#: Cancelled ($/cancelRequest or the progress's cancel) before a result: `dcml.simulate` and
#: `dcml.track` and `dcml.analyze`. A cancelled `dcml.plan` answers with its best path instead (`cancelled: true`).
REQUEST_CANCELLED: Final = -32800
FAILURE_KINDS: Final = ("document", "scenario", "output", "extra", "numerical", "internal")

#: File names written in the output folder, per command (`{model}` is the model's name).
OUTPUTS: Final = {
    "simulate": {"csv": "{model}.simulation.csv", "plot": "{model}.simulation.svg"},
    "plan": {"csv": "{model}.plan.csv", "plot": "{model}.plan.svg"},
    "track": {"csv": "{model}.track.csv", "plot": "{model}.track.svg"},
    "analyze": {"report": "{model}.analysis.txt"},
}


class BadArguments(ValueError):
    """The arguments do not have the documented shape; the message says which and how."""


def arguments(command: str, args: tuple[Any, ...] | list[Any]) -> dict[str, Any]:
    """The command's argument object, checked: a dict with the documented keys (`BadArguments`
    otherwise). A scenario is required for `dcml.plan` and `dcml.track`."""
    shape = {
        "dcml.simulate": "{uri, model, scenario?, outputDir?, panelWidth?}",
        "dcml.plan": "{uri, model, scenario, outputDir?, panelWidth?}",
        "dcml.track": "{uri, model, scenario, outputDir?, panelWidth?}",
        "dcml.analyze": "{uri, model, at?, outputDir?}",
    }[command]
    if len(args) != 1 or not isinstance(args[0], dict):
        raise BadArguments(f"{command} takes one argument: {shape}")
    value = dict(args[0])
    for key in ("uri", "model"):
        if not isinstance(value.get(key), str) or not value[key]:
            raise BadArguments(f"{command}: `{key}` is required (a string); arguments: {shape}")
    optional = ["outputDir"] + (["scenario"] if command != "dcml.analyze" else [])
    for key in optional:
        if value.get(key) is not None and (not isinstance(value[key], str) or not value[key]):
            raise BadArguments(f"{command}: `{key}` must be a non-empty string")
    if command == "dcml.plan" and value.get("scenario") is None:
        raise BadArguments("dcml.plan: `scenario` is required (a scenario file with a [plan] table)")
    if command == "dcml.track" and value.get("scenario") is None:
        raise BadArguments("dcml.track: `scenario` is required (a scenario file with a [track] table)")
    at = value.get("at")
    if command == "dcml.analyze" and at is not None:
        if not isinstance(at, dict):
            raise BadArguments('dcml.analyze: `at` must be an object of numbers, e.g. {"theta": 0.5}')
        for name, number in at.items():
            if isinstance(number, bool) or not isinstance(number, int | float) or not math.isfinite(number):
                raise BadArguments(f"dcml.analyze: `at.{name}` must be a finite number")
    check_panel_width(command, value.get("panelWidth"))
    unknown = sorted(set(value) - {"uri", "model", "scenario", "at", "outputDir", "panelWidth"})
    if unknown:
        raise BadArguments(f"{command}: unknown argument `{unknown[0]}`; arguments: {shape}")
    return value


#: The widths (CSS pixels) a client may ask the result's plot to be drawn for (see `panelWidth`).
PANEL_WIDTHS = (200, 8000)


def check_panel_width(command: str, width: Any) -> None:
    """`panelWidth`: the width the client shows the plot at (simulate, plan, track); the result's `svg` is
    then drawn for it, so that its labels keep their size (the file written keeps the scenario's)."""
    if width is None:
        return
    low, high = PANEL_WIDTHS
    if command == "dcml.analyze":
        raise BadArguments("dcml.analyze: `panelWidth` is for the commands that plot (simulate, plan, track)")
    if isinstance(width, bool) or not isinstance(width, int | float) or not low <= width <= high:
        raise BadArguments(f"{command}: `panelWidth` must be a number of pixels from {low} to {high}")


def outputs(kind: str, model: str) -> dict[str, str]:
    """The names of the files `kind` writes for `model`, relative to the output folder."""
    return {role: name.format(model=model) for role, name in OUTPUTS[kind].items()}


def result(
    command: str,
    model: str,
    uri: str,
    scenario: str | None,
    summary: str,
    details: dict[str, Any],
    files: dict[str, str],
    output_dir: str,
    svg: str | None,
    cancelled: bool = False,
) -> dict[str, Any]:
    """A command's answer: `summary` (text for a person, several lines), `details` (the command's
    own data: the simulation summary of `dcml simulate --format json`, the plan's summary, the
    tracking summary of `dcml track --format json`, the analysis as `dcml analyze --format json`
    gives one model), `files` (role → absolute path of each file written: `csv`, `plot`, `report`),
    `outputDir` (absolute), `svg` (the plot's SVG text, or null), `cancelled` (a plan stopped
    early: its best path so far; a track: what it tracked, along its plan's best path so far)."""
    answer = {
        "command": command,
        "model": model,
        "uri": uri,
        "scenario": scenario,
        "summary": summary,
        "details": details,
        "files": files,
        "outputDir": output_dir,
        "svg": svg,
        "cancelled": cancelled,
    }
    assert tuple(answer) == RESULT_KEYS
    return answer
