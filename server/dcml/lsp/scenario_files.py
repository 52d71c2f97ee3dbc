"""The scenario files of a model, for its Simulate, Plan and Track lenses: the `.toml` files beside the
`.dcml` file, in a `scenarios/` folder beside it, or in a workspace folder's `scenarios/`, whose
`[model]` table names the model (`name`, or `file` pointing at the document when the document has
one model). Only the `[model]`, `[plan]`, `[simulation]` and `[track]` tables are looked at (the
scenario is checked fully when it runs); each file is parsed once per modification.

A file that cannot be read (not UTF-8, not TOML, nested too deeply for the parser, a NUL in
`[model] file`, a file name that is not UTF-8) is skipped on its own and reported (`problems`):
the other scenarios keep their lenses."""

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
    #: Whether it can be simulated: a `[simulation]` table with `t_end` (a plan-only one cannot).
    simulates: bool = True
    #: Whether the scenario has a `[track]` table (a controller to run along its plan or schedule).
    track: bool = False


@dataclass(frozen=True)
class Broken:
    """A `.toml` file that could not be read as a scenario, and why (one line)."""

    path: Path
    reason: str
    #: The file's (mtime, size) when it was read: a new modification is a new problem to report.
    key: tuple[int, int] = (0, 0)

    @property
    def message(self) -> str:
        """One line naming the file (a name that is not UTF-8 is shown escaped)."""
        name = os.fsencode(self.path).decode("utf-8", "backslashreplace")
        return f"scenario {name} is skipped: it {self.reason}"


_cache: dict[Path, tuple[tuple[int, int], Found | Broken | None]] = {}


def _read(path: Path) -> Found | Broken | None:
    try:
        str(path).encode("utf-8")
    except UnicodeEncodeError:
        return Broken(path, "has a name that is not UTF-8 text (rename it)")
    try:
        info = path.stat()
    except (OSError, ValueError):
        return None
    key = (info.st_mtime_ns, info.st_size)
    cached = _cache.get(path)
    if cached is not None and cached[0] == key:
        return cached[1]
    found: Found | Broken | None = None
    if path.is_file() and info.st_size <= MAX_BYTES:
        try:
            found = _parse(path, key)
        except OSError as e:
            found = Broken(path, f"cannot be read ({e.strerror or e})", key)
        except UnicodeDecodeError as e:
            found = Broken(path, f"is not UTF-8 text (byte {e.start})", key)
        except tomllib.TOMLDecodeError as e:
            found = Broken(path, f"is not TOML: {str(e).splitlines()[0]}", key)
        except RecursionError:
            found = Broken(path, "is nested too deeply to be read (arrays or tables inside each other)", key)
        except (ValueError, MemoryError) as e:  # e.g. an integer too long for the parser to convert
            found = Broken(path, f"cannot be read as a scenario ({str(e).splitlines()[0] if str(e) else e!r})", key)
    _cache[path] = (key, found)
    return found


def _parse(path: Path, key: tuple[int, int]) -> Found | Broken | None:
    data = tomllib.loads(path.read_bytes().decode("utf-8"))
    model = data.get("model")
    if not isinstance(model, dict):
        return None
    name = model.get("name") if isinstance(model.get("name"), str) else None
    file = model.get("file")
    if isinstance(file, str) and "\x00" in file:
        return Broken(path, "names a `[model] file` with a NUL character in it", key)
    resolved = (path.parent / file).resolve() if isinstance(file, str) and file else None
    simulation = data.get("simulation")
    simulates = isinstance(simulation, dict) and "t_end" in simulation
    plan, track = isinstance(data.get("plan"), dict), isinstance(data.get("track"), dict)
    return Found(path, name, resolved, plan, simulates, track)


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
            path = _resolved(folder / name) if name.endswith(".toml") else None
            if path is not None and path not in seen:
                seen.add(path)
                found.append(path)
    return found


def _resolved(path: Path) -> Path:
    try:
        return path.resolve()
    except (OSError, RuntimeError):  # a loop of links: `_read` finds nothing there
        return path


def scenarios(
    document: Path, models: list[str], roots: list[Path], problems: list[Broken] | None = None
) -> dict[str, list[Found]]:
    """Model name → its scenario files (best first), for the models of the document at `document`;
    the files that could not be read are added to `problems`."""
    here = document.resolve()
    found: dict[str, list[Found]] = {name: [] for name in models}
    for path in candidates(here, roots):
        scenario = _read(path)
        if isinstance(scenario, Broken):
            if problems is not None:
                problems.append(scenario)
            continue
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


def best(found: list[Found], plan: bool, track: bool = False) -> Found | None:
    """The scenario a lens or a command without one uses: the first with a `[track]` table for
    tracking, the first with a `[plan]` table for a plan, else the first that can be simulated (a
    plan-only scenario has no `t_end`)."""
    return next((f for f in found if (f.track if track else f.plan if plan else f.simulates)), None)
