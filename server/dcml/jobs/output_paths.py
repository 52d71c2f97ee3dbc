"""The files a command-line run writes, checked before the run and written after it: a known plot
format, a folder that is (or can be made) one, never an input of the run, never through a link."""

from __future__ import annotations

import os
from pathlib import Path

from .. import outputs as output_files
from ..simulation.trajectory_plot import FORMATS
from .job_errors import InputError


def check_outputs(
    csv: str | None,
    plot: str | None,
    inputs: list[str | os.PathLike[str] | None],
    fan: str | os.PathLike[str] | None = None,
) -> dict[str, Path]:
    """The files to write by kind ("csv", "plot", "fan": a robustness study's fan plot), refused
    (InputError) before the run: a plot not .png or .svg, one of `inputs` (the model, the scenario),
    two kinds at one file, a folder in the way, a link or a hard-linked file."""
    outputs = {}
    if csv is not None:
        outputs["csv"] = Path(csv)
    for kind, option, path in (("plot", "--plot", plot), ("fan", "--fan", fan)):
        if path is None:
            continue
        if Path(path).suffix.lower() not in FORMATS:
            raise InputError(f"{option} {path}: a plot is written as .png or .svg")
        outputs[kind] = Path(path)
    real_inputs = {os.path.realpath(p) for p in inputs if p is not None}
    seen: set[str] = set()
    for kind, path in outputs.items():
        real = os.path.realpath(path)
        if real in real_inputs:
            raise InputError(f"{path}: refusing to overwrite an input of this run with the {kind} output")
        if real in seen:
            if kind == "fan":
                raise InputError(f"{path}: the fan plot would overwrite another output; give --fan another name")
            raise InputError(f"{path}: the CSV and the plot would be the same file")
        seen.add(real)
        _check_folder(path, Path(real).parent)
        if path.is_dir():
            raise InputError(f"cannot write {path}: it is a folder")
        try:
            output_files.check(path)  # no link, no file with other hard links: refused before the run
        except OSError as e:
            raise InputError(f"cannot write {path}: {e.strerror or e}") from None
    return outputs


def _check_folder(path: Path, folder: Path) -> None:
    """A missing folder is made when the output is written (as `dcml generate` does), so only the
    nearest one that exists is checked here: it must be a folder, not a file."""
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise InputError(f"cannot write {path}: {existing} is not a folder")


def make_folders(outputs: dict[str, Path]) -> None:
    """Make the missing folders of the outputs (after the run: a failed run leaves none behind)."""
    for path in outputs.values():
        os.makedirs(path.parent, exist_ok=True)
