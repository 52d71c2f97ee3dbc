"""One name, one thing (docs/architecture.md, "Module names"): no two modules of `server/dcml` share a
file name, apart from the three stated mirrors — `lsp/X.py` over the core's `X.py` (`language/` or
`language/services/`), `cli/X.py` over the job `jobs/X.py`, and each front end's `main.py`."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "server" / "dcml"
CORE = ("language", "language/services")
FRONT_ENDS = ("cli", "lsp")


def folder(path: Path) -> str:
    return path.parent.relative_to(PACKAGE).as_posix()


def mirrored(name: str, folders: list[str]) -> bool:
    """Whether the modules called `name` in these folders are one of the stated patterns."""
    if name == "main.py":
        return sorted(folders) == sorted(FRONT_ENDS)  # each front end's entry point
    if sorted(folders) == ["cli", "jobs"]:
        return True  # the command-line shell over the job
    others = [f for f in folders if f != "lsp"]
    return len(folders) == 2 and len(others) == 1 and others[0] in CORE  # lsp over the core


def collisions(paths: list[Path]) -> dict[str, list[str]]:
    """name → folders, for every module name used twice outside the patterns."""
    by_name: dict[str, list[str]] = defaultdict(list)
    for path in paths:
        if path.name != "__init__.py":
            by_name[path.name].append(folder(path))
    return {name: sorted(fs) for name, fs in by_name.items() if len(fs) > 1 and not mirrored(name, fs)}


def test_every_module_name_is_used_once_outside_the_stated_mirrors():
    found = collisions(sorted(PACKAGE.rglob("*.py")))
    assert not found, f"module names used twice (rename one, or state the pattern in docs/architecture.md): {found}"


def test_the_check_sees_a_collision_and_accepts_the_mirrors():
    def at(*names: str) -> list[Path]:
        return [PACKAGE / name for name in names]

    assert collisions(at("simulation/plot.py", "planning/plot.py")) == {"plot.py": ["planning", "simulation"]}
    assert collisions(at("jobs/errors.py", "planning/errors.py", "simulation/errors.py"))
    assert collisions(at("language/lexer.py", "language/services/lexer.py"))
    assert collisions(at("lsp/plan.py", "jobs/plan.py"))  # lsp mirrors the core only
    assert collisions(at("cli/plan.py", "jobs/plan.py", "scenario/plan.py"))
    assert collisions(at("simulation/main.py", "cli/main.py"))
    mirrors = at("lsp/hover.py", "language/services/hover.py", "lsp/positions.py", "language/positions.py")
    assert collisions(mirrors + at("cli/plan.py", "jobs/plan.py", "cli/main.py", "lsp/main.py")) == {}
