"""The scenario files of a model, for its Simulate and Plan lenses: the `.toml` files beside the
`.dcml` file, in a `scenarios/` folder beside it, or in a workspace folder's `scenarios/`, whose
`[model]` table names the model (`name`, or `file` pointing at the document when the document has
one model). Only the `[model]` and `[plan]` tables are looked at (the scenario is checked fully when
it runs); each file is parsed once per modification."""

from __future__ import annotations

import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

#: A scenario file larger than this is not a scenario (never parsed for a lens).
MAX_BYTES = 1 << 20


@dataclass(frozen=True)
class Found:
    path: Path
    #: `[model] name`, or None when the scenario names only the file.
    model: str | None
    #: `[model] file`, resolved, or None.
    file: Path | None
    #: Whether the scenario has a `[plan]` table.
    plan: bool


_cache: dict[Path, tuple[tuple[int, int], Found | None]] = {}


def _read(path: Path) -> Found | None:
    try:
        info = path.stat()
    except OSError:
        return None
    key = (info.st_mtime_ns, info.st_size)
    cached = _cache.get(path)
    if cached is not None and cached[0] == key:
        return cached[1]
    found = None
    if path.is_file() and info.st_size <= MAX_BYTES:
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
            data = None
        model = data.get("model") if isinstance(data, dict) else None
        if isinstance(model, dict):
            name = model.get("name") if isinstance(model.get("name"), str) else None
            file = model.get("file")
            resolved = (path.parent / file).resolve() if isinstance(file, str) and file else None
            found = Found(path, name, resolved, isinstance(data.get("plan"), dict))
    _cache[path] = (key, found)
    return found


def candidates(document: Path, roots: list[Path]) -> list[Path]:
    """The .toml files that may be the document's scenarios, in the order they are preferred."""
    folders = [document.parent, document.parent / "scenarios", *(root / "scenarios" for root in roots)]
    seen: set[Path] = set()
    found = []
    for folder in folders:
        try:
            names = sorted(os.listdir(folder))
        except OSError:
            continue
        for name in names:
            path = (folder / name).resolve() if name.endswith(".toml") else None
            if path is not None and path not in seen:
                seen.add(path)
                found.append(path)
    return found


def scenarios(document: Path, models: list[str], roots: list[Path]) -> dict[str, list[Found]]:
    """Model name → its scenario files (best first), for the models of the document at `document`."""
    here = document.resolve()
    found: dict[str, list[Found]] = {name: [] for name in models}
    for path in candidates(here, roots):
        scenario = _read(path)
        if scenario is None or (scenario.file is not None and scenario.file != here):
            continue
        if scenario.model is not None:
            name = scenario.model
        elif scenario.file is not None and len(models) == 1:
            name = models[0]
        else:
            continue
        if name in found:
            found[name].append(scenario)
    return found
