"""The editor's commands write nothing through a link (issue 20, A2): a cloned repository may hold
`gen/<Model>.simulation.csv -> ~/.bashrc` or a link to one of its own models; `dcml.simulate`,
`dcml.plan`, `dcml.analyze` and `dcml.generate` refuse every such name (and a file with other hard
links) with one message naming it, and the file the link leads to is left as it was. The motion job
checks again just before writing (test_motion_job.py): the server's check is the early, clear answer."""

from __future__ import annotations

import importlib.util
import itertools
import os
from pathlib import Path

import pytest
from dcml import motion_contract as contract
from pygls.exceptions import JsonRpcException

from .test_motion_commands import (  # noqa: F401 - the fixtures: this module's own server and workspace
    PLAN,
    client,
    motion_workspace,
    needs_sim,
    needs_sympy,
    open_file,
    run,
)

pytestmark = pytest.mark.asyncio(loop_scope="module")
needs_ompl = pytest.mark.skipif(importlib.util.find_spec("ompl") is None, reason="OMPL's Python bindings")
MODEL = "DifferentialDrive"
_folders = itertools.count()
SECRET = "the user's own file\n"


def trap(root: Path, outside: Path, kind: str, role: str, how: str) -> tuple[str, Path]:
    """A fresh output folder (its name) in which `role`'s file of `kind` is a link (`how`): to a file
    outside the workspace, to the workspace's own model, or a second hard link of the outside file."""
    name = f"trap-{next(_folders)}"
    folder = root / name
    folder.mkdir()
    victim = outside / f"{name}.txt"
    victim.write_text(SECRET, encoding="utf-8")
    at = folder / contract.outputs(kind, MODEL)[role]
    if how == "symlink":
        at.symlink_to(victim)
    elif how == "inside":
        victim = root / "models" / "diff.dcml"
        at.symlink_to(Path("..") / "models" / "diff.dcml")
    else:
        os.link(victim, at)
    return name, victim


@pytest.fixture(scope="module")
def outside(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("outside")


async def refused(client, command: str, arguments: dict, victim: Path) -> str:  # noqa: F811
    before = victim.read_bytes()
    with pytest.raises(JsonRpcException) as caught:
        await run(client, command, arguments)
    assert caught.value.code == contract.REQUEST_FAILED
    assert victim.read_bytes() == before and not victim.is_symlink()
    return str(caught.value)


@needs_sim
@pytest.mark.parametrize("how", ["symlink", "inside", "hardlink"])
@pytest.mark.parametrize("role", ["csv", "plot"])
async def test_simulate_never_writes_through_a_link(client, motion_workspace, outside, role, how):  # noqa: F811
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    out, victim = trap(motion_workspace, outside, "simulate", role, how)
    message = await refused(client, "dcml.simulate", {"uri": uri, "model": MODEL, "outputDir": out}, victim)
    name = contract.outputs("simulate", MODEL)[role]
    assert name in message and ("symbolic link" in message or "hard links" in message), message
    written = [p.name for p in (motion_workspace / out).iterdir()]
    assert written == [name]  # nothing else was written either: refused before the run


@needs_sympy
@pytest.mark.parametrize("how", ["symlink", "hardlink"])
async def test_analyze_never_writes_through_a_link(client, motion_workspace, outside, how):  # noqa: F811
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    out, victim = trap(motion_workspace, outside, "analyze", "report", how)
    message = await refused(client, "dcml.analyze", {"uri": uri, "model": MODEL, "outputDir": out}, victim)
    assert contract.outputs("analyze", MODEL)["report"] in message


@needs_ompl
async def test_plan_never_writes_through_a_link(client, motion_workspace, outside):  # noqa: F811
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    out, victim = trap(motion_workspace, outside, "plan", "plot", "symlink")
    scenario = motion_workspace / "models" / f"{out}.toml"
    scenario.write_text(PLAN.replace("differential-drive.dcml", "diff.dcml"), "utf-8")
    arguments = {"uri": uri, "model": MODEL, "outputDir": out, "scenario": str(scenario)}
    try:
        message = await refused(client, "dcml.plan", arguments, victim)
    finally:
        scenario.unlink()
    assert "symbolic link" in message


async def test_generate_never_writes_through_a_link(client, motion_workspace, outside):  # noqa: F811
    uri = open_file(client, motion_workspace / "models" / "diff.dcml")
    folder = motion_workspace / f"trap-{next(_folders)}"
    folder.mkdir()
    generated = await run(client, "dcml.preview", {"uri": uri, "target": "python", "model": MODEL})
    name, text = next((n, t) for n, t in generated["files"].items() if n.endswith(".py"))
    victim = outside / f"{folder.name}.py"
    victim.write_text(text, encoding="utf-8")  # dcml's own file, as it would write it: only its links are wrong
    os.link(victim, folder / name)
    arguments = {"uri": uri, "target": "python", "model": MODEL, "outputDir": folder.name}
    message = await refused(client, "dcml.generate", arguments, victim)
    assert "hard links" in message
