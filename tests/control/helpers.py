"""Shared by the tracking tests: the example models compiled, scenarios written next to them, `dcml` as a
child process, OMPL required."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import dcml
import dcml.numeric
import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def model(file: str, name: str):
    return dcml.load(EXAMPLES / file).model(name)


def compiled(file: str, name: str, params=None):
    return dcml.numeric.compile(model(file, name), params)


def scenario(folder: Path, text: str, name: str = "s.toml") -> Path:
    """A scenario file in `folder` whose model file is found among the examples."""
    path = folder / name
    path.write_text(text.replace('file = "', f'file = "{EXAMPLES.as_posix()}/'), encoding="utf-8")
    return path


def dcml_cli(*args: str, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", *args], capture_output=True, text=True, timeout=timeout, check=False
    )


def require_ompl() -> None:
    """Skip when OMPL (the `plan` extra) is missing, or fail when DCML_REQUIRE_TOOLCHAINS=1 (CI)."""
    if importlib.util.find_spec("ompl") is not None:
        return
    message = "OMPL (the plan extra) is not installed"
    if os.environ.get("DCML_REQUIRE_TOOLCHAINS") == "1":
        pytest.fail(f"{message} (DCML_REQUIRE_TOOLCHAINS=1)")
    pytest.skip(message)
