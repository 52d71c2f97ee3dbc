"""Nothing in a workspace runs (issue 20, A1): editors start the server in the workspace folder, and a
cloned repository may hold `json.py`, `sympy.py`, `numpy.py`, `dcml/__init__.py`,
`sitecustomize.py`, `usercustomize.py` or a `.pth` file. Each planted file writes a marker when it
is imported (or processed); the server is started as editors start it (`dcml-lsp --stdio`, its
working folder the workspace) through a real LSP client, a model is opened, its control analysis
runs in the analysis process and `dcml.simulate` runs a motion job, and no marker may appear. The
command-line tools are run in such a folder too, and the isolated children are checked alone."""

from __future__ import annotations

import asyncio
import contextlib
import importlib.util
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from dcml import isolation
from dcml.lsp import isolated
from dcml_test_helpers import REPO, clean_env
from lsprotocol import types
from pytest_lsp import LanguageClient

from .conftest import Doc, make_client, seed, start
from .test_analysis_lsp import hover

BIN = Path(sys.executable).parent
DIFF = seed("differential-drive.dcml")
CIRCLE = (REPO / "examples" / "differential-drive-circle.toml").read_text("utf-8")
PATIENCE = 120  # seconds: a loaded two-core machine starts interpreters slowly
needs_sim = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("numpy", "scipy", "matplotlib", "sympy")),
    reason="the sim and analysis extras",
)

#: name → what it holds; `{marker}` is the marker file it writes when it runs.
PLANTS = {
    "json.py": "open({marker!r}, 'w').close()\n",
    "sympy.py": "open({marker!r}, 'w').close()\n",
    "numpy.py": "open({marker!r}, 'w').close()\n",
    "dcml/__init__.py": "open({marker!r}, 'w').close()\n",
    "sitecustomize.py": "open({marker!r}, 'w').close()\n",
    "usercustomize.py": "open({marker!r}, 'w').close()\n",
    "planted.pth": "import os; os.close(os.open({marker!r}, os.O_CREAT | os.O_WRONLY))\n",
}


def plant(folder: Path, markers: Path) -> None:
    """Every planted file in `folder`; each one's marker goes to `markers` (outside it)."""
    markers.mkdir(parents=True, exist_ok=True)
    for name, text in PLANTS.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text.format(marker=str(markers / name.replace("/", "."))), encoding="utf-8")


def ran(markers: Path) -> list[str]:
    return sorted(p.name for p in markers.iterdir())


@pytest.fixture
def hostile(tmp_path: Path) -> tuple[Path, Path]:
    """(a workspace with every plant beside a model and its scenario, the markers' folder)."""
    root = tmp_path / "clone"
    (root / "models").mkdir(parents=True)
    (root / "models" / "diff.dcml").write_text(DIFF, encoding="utf-8")
    (root / "models" / "circle.toml").write_text(CIRCLE.replace("differential-drive.dcml", "diff.dcml"), "utf-8")
    markers = tmp_path / "markers"
    plant(root, markers)
    plant(root / "models", markers)  # the document's folder too
    return root.resolve(), markers


@contextlib.asynccontextmanager
async def server_in(root: Path):
    """`dcml-lsp --stdio` started as an editor starts it: the workspace is its working folder."""
    client = make_client()
    await client.start_io(str(BIN / "dcml-lsp"), "--stdio", cwd=str(root), env=clean_env())
    try:
        await start(client, "neovim", root)
        yield client
    finally:
        with contextlib.suppress(asyncio.TimeoutError):
            await asyncio.wait_for(client.shutdown_session(), PATIENCE)
        await asyncio.wait_for(client.stop(), PATIENCE)


async def analysed(client: LanguageClient, root: Path) -> tuple[Doc, str]:
    """The model's hover once the analysis process has answered (or said it cannot)."""
    path = root / "models" / "diff.dcml"
    text = path.read_text("utf-8")
    client.text_document_did_open(
        types.DidOpenTextDocumentParams(
            text_document=types.TextDocumentItem(uri=path.as_uri(), language_id="dcml", version=1, text=text)
        )
    )
    doc = Doc(client, path.as_uri(), text)
    await doc.diagnostics()  # the analysis is asked for once these are out

    async def poll() -> str:
        while True:
            found = await hover(doc, "BEGIN DifferentialDrive")
            if "**control**" in found:
                return found
            await asyncio.sleep(0.05)

    return doc, await asyncio.wait_for(poll(), PATIENCE)


@needs_sim
@pytest.mark.asyncio
async def test_opening_a_model_and_simulating_runs_nothing_from_the_workspace(hostile) -> None:
    root, markers = hostile
    async with server_in(root) as client:
        doc, found = await analysed(client, root)
        assert "**control**" in found, found
        assert ran(markers) == []
        said = [re.search(r"runs in process (\d+)", m.message) for m in client.log_messages]
        (pid,) = {int(m.group(1)) for m in said if m}
        if Path(f"/proc/{pid}/cwd").exists():  # Linux: the child works in a private folder of its own
            here = Path(os.readlink(f"/proc/{pid}/cwd"))
            assert not here.is_relative_to(root) and here.name.startswith("dcml-children-"), here
        params = {"uri": doc.uri, "model": "DifferentialDrive", "outputDir": "out"}

        asked = client.workspace_execute_command_async(
            types.ExecuteCommandParams(command="dcml.simulate", arguments=[params])
        )
        result = await asyncio.wait_for(asyncio.gather(asked, return_exceptions=True), PATIENCE)
        assert ran(markers) == []
        assert not isinstance(result[0], BaseException), result[0]
        assert Path(result[0]["files"]["csv"]).read_text("utf-8").startswith("t,")  # the motion job ran
        assert "**control**" in await hover(doc, "BEGIN DifferentialDrive")
    assert ran(markers) == []


def test_the_command_line_tools_run_nothing_from_the_current_folder(hostile) -> None:
    root, markers = hostile
    runs = [
        ["dcml-check", "models/diff.dcml"],
        ["dcml", "info", "models/diff.dcml"],
        ["dcml", "generate", "models/diff.dcml", "--target", "python", "-o", "gen"],
    ]
    if importlib.util.find_spec("sympy") is not None:
        runs.append(["dcml", "analyze", "models/diff.dcml"])
    if all(importlib.util.find_spec(m) is not None for m in ("numpy", "scipy", "matplotlib")):
        runs.append(["dcml", "simulate", "--scenario", "models/circle.toml", "-o", "sim.csv", "--plot", "sim.svg"])
    for argv in runs:
        done = subprocess.run(
            [str(BIN / argv[0]), *argv[1:]], cwd=root, env=clean_env(), capture_output=True, text=True, timeout=300
        )
        assert done.returncode == 0, (argv, done.stdout, done.stderr)
    assert ran(markers) == []


def test_a_child_is_isolated_and_still_imports_the_installed_dcml(tmp_path: Path) -> None:
    """The child alone, its working folder full of plants, started by a server whose sys.path holds
    its own current folder and the empty entry (as `python -m dcml.lsp` and `-c` make it): the
    editable install's `dcml` and the standard library's `json`, and no marker."""
    planted, markers, here = tmp_path / "planted", tmp_path / "markers", tmp_path / "server"
    plant(planted, markers)
    here.mkdir()
    probe = (
        "import os, subprocess, sys\n"
        "sys.path[:0] = ['', os.getcwd()]\n"
        "from dcml.lsp import isolated\n"
        "code = 'import dcml, json\\nprint(json.dumps([dcml.__file__, json.__file__, sys.flags.isolated, sys.path]))'\n"
        f"done = subprocess.run(isolated.command(code), cwd={str(planted)!r}, capture_output=True, text=True)\n"
        "print(done.stdout, done.stderr, end='')\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], cwd=here, env=clean_env(), capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0, done.stderr
    package, stdlib_json, flag, path = json.loads(done.stdout)
    assert Path(package).resolve() == (REPO / "server" / "dcml" / "__init__.py").resolve()  # the editable install
    assert not Path(stdlib_json).is_relative_to(planted) and flag == 1
    assert str(here) not in path and "" not in path
    assert ran(markers) == []


def test_the_trusted_path_drops_the_current_folder(monkeypatch, tmp_path: Path) -> None:
    workspace, lib, other = tmp_path / "workspace", tmp_path / "lib", tmp_path / "other"
    for folder in (workspace, lib, other):
        folder.mkdir()
    monkeypatch.chdir(workspace)
    monkeypatch.setattr(isolation, "_START_FOLDER", set())
    monkeypatch.setattr(sys, "path", ["", str(workspace), ".", "relative/lib", str(lib), Path(other), str(lib)])
    assert isolated.trusted_path() == [str(lib), str(other)]
    monkeypatch.chdir(other)  # the folder the server started in stays untrusted after a chdir
    monkeypatch.setattr(isolation, "_START_FOLDER", {str(workspace)})
    assert isolated.trusted_path() == [str(lib)]


def test_an_editable_install_s_finder_in_the_user_site_works_in_the_child(tmp_path: Path) -> None:
    """`-I` drops the user site; an editable install there whose `.pth` installs an import hook (as
    setuptools' editable finder does) must still work in the child: the site folders the server
    processed are processed again. Run with the base interpreter (a venv has no user site)."""
    base = getattr(sys, "_base_executable", sys.executable)
    user_base = tmp_path / "userbase"
    site_packages = Path(
        subprocess.run(
            [base, "-c", "import site; print(site.getusersitepackages())"],
            env=clean_env(PYTHONUSERBASE=str(user_base)), capture_output=True, text=True, check=True,
        ).stdout.strip()
    )  # fmt: skip
    site_packages.mkdir(parents=True)
    source = tmp_path / "src" / "editable_pkg"
    source.mkdir(parents=True)
    (source / "__init__.py").write_text("", encoding="utf-8")
    (site_packages / "editable_finder.py").write_text(
        "import importlib.machinery, sys\n"
        "class Finder:\n"
        "    @classmethod\n"
        "    def find_spec(cls, name, path=None, target=None):\n"
        f"        if name == 'editable_pkg':\n"
        f"            return importlib.machinery.PathFinder.find_spec(name, [{str(source.parent)!r}])\n"
        "sys.meta_path.append(Finder)\n",
        encoding="utf-8",
    )
    (site_packages / "__editable__.editable_pkg.pth").write_text("import editable_finder\n", encoding="utf-8")
    probe = (
        "import importlib.util, subprocess\n"  # isolation.py alone: this interpreter has no lark for `dcml`
        f"spec = importlib.util.spec_from_file_location('isolated', {str(Path(isolation.__file__))!r})\n"
        "isolated = importlib.util.module_from_spec(spec); spec.loader.exec_module(isolated)\n"
        "code = 'import editable_pkg\\nprint(editable_pkg.__file__)\\n'\n"
        "done = subprocess.run(isolated.command(code), capture_output=True, text=True)\n"
        "print(done.stdout + done.stderr, end='')\n"
    )
    done = subprocess.run(
        [base, "-c", probe], cwd=tmp_path, env=clean_env(PYTHONUSERBASE=str(user_base)),
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.stdout.strip() == str(source / "__init__.py"), done.stdout + done.stderr
