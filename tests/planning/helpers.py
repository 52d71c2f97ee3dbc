"""Shared by the planning tests: OMPL present (or the test skipped, or failed in CI), the C++ engine
and the native engine available, scenarios written next to the example models and bound to their
models, a scenario's text edited, `dcml plan` as a child process."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest
from dcml.jobs.plan import load
from dcml.planning import cpp_engine
from dcml.scenario import plan_binding
from dcml.simulation import native

NATIVE = pytest.mark.skipif(native.unavailable() is not None, reason="no working C compiler")

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
BART = EXAMPLES / "bart-plan.toml"
DRIVE = EXAMPLES / "differential-drive-plan.toml"


def require_ompl() -> None:
    """Skip when OMPL (the `plan` extra) is missing, or fail when DCML_REQUIRE_TOOLCHAINS=1 (CI)."""
    if importlib.util.find_spec("ompl") is not None:
        return
    message = "OMPL (the plan extra) is not installed"
    if os.environ.get("DCML_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(f"{message} (DCML_REQUIRE_TOOLCHAINS=1)")
    pytest.skip(message)


def require_cpp() -> None:
    """Skip when the C++ engine cannot be built here (no libompl-dev, no C++ compiler), saying why; fail
    instead when DCML_REQUIRE_TOOLCHAINS=1 (CI installs libompl-dev and g++)."""
    why = cpp_engine.unavailable()
    if why is None:
        return
    if os.environ.get("DCML_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(f"{why} (DCML_REQUIRE_TOOLCHAINS=1)")
    pytest.skip(why)


def bind(path: Path, text: str | None = None):
    """(the scenario, its PlanningProblem): the scenario file read and bound to its model; with `text`,
    `path` is a folder and the scenario is `text` written there (`scenario`)."""
    s, model = load(path if text is None else scenario(path, text))
    return s, plan_binding.bind_plan(s, model)


def bound(path: Path, text: str | None = None):
    """The PlanningProblem of `bind(path, text)`."""
    return bind(path, text)[1]


def edit(text: str, *pairs: str) -> str:
    """`text` with each (old, new) of `pairs` replaced once (each old must be there)."""
    for old, new in zip(pairs[::2], pairs[1::2], strict=True):
        assert old in text
        text = text.replace(old, new, 1)
    return text


def scenario(folder: Path, text: str, name: str = "s.toml") -> Path:
    """A scenario file in `folder` whose model file is found among the examples."""
    path = folder / name
    path.write_text(text.replace('file = "', f'file = "{EXAMPLES.as_posix()}/'), encoding="utf-8")
    return path


def plan_command(*args: str, env: dict | None = None, **options) -> subprocess.Popen:
    """`dcml plan ARGS…` started as a child process (stdout, stderr piped)."""
    return subprocess.Popen(
        [sys.executable, "-m", "dcml.cli.main", "plan", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        **options,
    )


def dcml_plan(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    child = plan_command(*args, env=env)
    out, err = child.communicate(timeout=300)
    return subprocess.CompletedProcess(child.args, child.returncode, out, err)


DRIVE_TEXT = """
[model]
file = "differential-drive.dcml"

[initial]
x = 0.2
y = 0.2
theta = 0

[plan]
planner = "rrt"
time_limit = 2
robot_radius = 0.1

[plan.goal]
x = 1.5
y = 0.2
tolerance = 0.2

[plan.bounds]
x = [0, 2]
y = [0, 1]

[[plan.obstacles]]
circle = [0.9, 0.8, 0.2]
"""
