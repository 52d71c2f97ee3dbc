"""The files a command-line run writes, checked before the run and written after it: a known plot
format, a folder that is (or can be made) one, never an input of the run, never through a link."""

from __future__ import annotations

import os
from pathlib import Path

from .. import outputs as output_files
from ..simulation.trajectory_plot import FORMATS
from .job_errors import InputError


def check_outputs(csv: str | None, plot: str | None, inputs: list[str | os.PathLike[str] | None]) -> dict[str, Path]:
    """The files to write by kind ("csv", "plot"), refused (InputError) before the run: a plot not
    .png or .svg, one of `inputs` (the model, the scenario), two kinds at one file, a folder in
    the way, a link or a hard-linked file."""
    outputs = {}
    if csv is not None:
        outputs["csv"] = Path(csv)
    if plot is not None:
        if Path(plot).suffix.lower() not in FORMATS:
            raise InputError(f"--plot {plot}: a plot is written as .png or .svg")
        outputs["plot"] = Path(plot)
    real_inputs = {os.path.realpath(p) for p in inputs if p is not None}
    seen: set[str] = set()
    for kind, path in outputs.items():
        real = os.path.realpath(path)
        if real in real_inputs:
            raise InputError(f"{path}: refusing to overwrite an input of this run with the {kind} output")
        if real in seen:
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
