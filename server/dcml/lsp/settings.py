"""Server settings (the `dcml` section of the client's configuration), read leniently: a wrong value
falls back to its default instead of failing."""

from __future__ import annotations

import os
from dataclasses import dataclass, fields, replace
from typing import Any

from ..codegen.targets import TARGETS

#: The most motion children (`motion.maxProcesses`) a client may ask for.
MAX_MOTION_PROCESSES = 16


def default_motion_processes() -> int:
    """One motion child on a machine of one or two cores (the server, the editor and the analysis
    child need the other), two on a larger one."""
    return 1 if (os.cpu_count() or 1) <= 2 else 2


@dataclass(frozen=True)
class Settings:
    #: Quiet time after an edit before diagnostics are computed and published.
    debounce_ms: int = 10
    inlay_hints: bool = True
    code_lens: bool = True
    #: The control analysis of each model (hover, verdict lens), computed off the event loop.
    analysis: bool = True
    #: Targets offered by the code lens, first one for "Show generated code".
    targets: tuple[str, ...] = TARGETS
    #: Default output directory of `dcml.generate`, relative to the workspace folder (or a file:// URI).
    output_directory: str = "generated"
    #: Limit of .dcml files scanned for workspace symbols.
    max_workspace_files: int = 2000
    #: Motion jobs (`dcml.simulate`, `dcml.plan`, `dcml.analyze`) running at once; the others queue.
    motion_processes: int = default_motion_processes()

    @classmethod
    def from_json(cls, value: Any, base: Settings | None = None) -> Settings:
        base = base or cls()
        if not isinstance(value, dict):
            return base
        if isinstance(value.get("dcml"), dict):  # the whole configuration instead of its `dcml` section
            value = value["dcml"]
        changes: dict[str, Any] = {}
        diagnostics = value.get("diagnostics")
        debounce = diagnostics.get("debounce") if isinstance(diagnostics, dict) else value.get("debounce")
        if isinstance(debounce, int | float) and not isinstance(debounce, bool) and 0 <= debounce <= 5000:
            changes["debounce_ms"] = int(debounce)
        for key, name in (("inlayHints", "inlay_hints"), ("codeLens", "code_lens"), ("analysis", "analysis")):
            option = value.get(key)
            if isinstance(option, dict):
                option = option.get("enabled")
            if isinstance(option, bool):
                changes[name] = option
        targets = value.get("targets")
        if isinstance(targets, list):
            chosen = tuple(t for t in targets if t in TARGETS)
            if chosen:
                changes["targets"] = chosen
        output = value.get("outputDirectory")
        if isinstance(output, str) and output.strip():
            changes["output_directory"] = output.strip()
        limit = value.get("maxWorkspaceFiles")
        if isinstance(limit, int) and not isinstance(limit, bool) and limit >= 0:
            changes["max_workspace_files"] = limit
        motion = value.get("motion")
        processes = motion.get("maxProcesses") if isinstance(motion, dict) else None
        if isinstance(processes, int) and not isinstance(processes, bool) and 1 <= processes <= MAX_MOTION_PROCESSES:
            changes["motion_processes"] = processes
        return replace(base, **changes)

    def to_json(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}
