"""The wheel (issue 2, item 2): built from the repository, installed into a fresh venv, its `dcml-check`
finds the grammar inside the installed package and checks the paper's BART listing outside the repo."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from dcml_test_helpers import REPO, clean_env

pytestmark = pytest.mark.slow


def sh(args: list[str], cwd: Path, timeout: int = 600) -> subprocess.CompletedProcess:
    result = subprocess.run(
        args, cwd=cwd, capture_output=True, text=True, env=clean_env(), timeout=timeout, check=False
    )
    assert result.returncode == 0, f"{args} failed ({result.returncode}):\n{result.stdout}\n{result.stderr}"
    return result


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("dist")
    sh([sys.executable, "-m", "build", "--wheel", "--outdir", str(out), str(REPO)], cwd=out)
    (found,) = out.glob("dcml-*.whl")
    return found


@pytest.fixture(scope="module")
def venv(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    home = tmp_path_factory.mktemp("venv") / "env"
    sh([sys.executable, "-m", "venv", str(home)], cwd=home.parent)
    python = home / "bin" / "python"
    sh([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", str(wheel)], cwd=home.parent)
    return home


def test_wheel_contains_the_grammar_and_the_package(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as archive:
        names = set(archive.namelist())
        entry_points = next(n for n in names if n.endswith(".dist-info/entry_points.txt"))
        scripts = archive.read(entry_points).decode()
        metadata = archive.read(next(n for n in names if n.endswith(".dist-info/METADATA"))).decode()
    assert "dcml/grammar/dcml.lark" in names
    assert "dcml/simulation/runtime/dcml_sim.c" in names  # the native engine's C runtime, package data
    assert {"dcml/__init__.py", "dcml/language/parser.py", "dcml/cli/check.py"} <= names
    assert "dcml/planning/validity.c" in names  # the planner's checker, compiled at run time
    assert "dcml/control/runtime/dcml_track.c" in names  # the closed loop's C runtime
    assert {f"dcml/fmu/runtime/{f}" for f in ("dcml_fmu_core.c", "dcml_fmi3.c", "dcml_fmi3.h", "dcml_fmi2.h")} <= names
    assert not any(n.startswith(("tests/", "server/")) for n in names)
    assert "dcml-check = dcml.cli.check:main" in scripts and "dcml = dcml.cli.main:main" in scripts
    assert "Requires-Dist: lark" in metadata


def test_wheel_and_sdist_carry_the_licence_the_docs_and_the_examples(
    wheel: Path, tmp_path_factory: pytest.TempPathFactory
) -> None:
    import tarfile

    out = tmp_path_factory.mktemp("sdist")
    sh([sys.executable, "-m", "build", "--sdist", "--outdir", str(out), str(REPO)], cwd=out)
    (sdist,) = out.glob("dcml-*.tar.gz")
    with tarfile.open(sdist) as archive:
        in_sdist = {name.split("/", 1)[1] for name in archive.getnames() if "/" in name}
    with zipfile.ZipFile(wheel) as archive:
        in_wheel = set(archive.namelist())
    docs = {p.relative_to(REPO).as_posix() for p in (REPO / "docs").rglob("*.md")}
    assert docs, "no docs to ship"
    assert {"LICENSE", "examples/NOTICE.md", "examples/listing4-bart.dcml", *docs} <= in_sdist
    assert any(n.endswith(".dist-info/licenses/LICENSE") for n in in_wheel)
    assert {"dcml/examples/NOTICE.md", *(f"dcml/{d}" for d in docs)} <= in_wheel


def test_installed_dcml_check_on_bart(venv: Path, bart_path: Path, tmp_path: Path) -> None:
    listing = tmp_path / "bart.dcml"
    listing.write_bytes(bart_path.read_bytes())  # outside the repository
    result = subprocess.run(
        [str(venv / "bin" / "dcml-check"), "bart.dcml"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=clean_env(),
        timeout=120,
        check=False,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert result.stdout == "1 file checked: 0 errors, 0 warnings\n"


def test_installed_package_reads_its_own_grammar(venv: Path, tmp_path: Path) -> None:
    probe = (
        "import dcml, dcml.language.grammar as g; "
        "print(dcml.__file__); print(g.grammar_path()); "
        "print(len(dcml.analyze('BEGIN M ACTION : u; CONFIG : x; d(x) = u +; END;').diagnostics))"
    )
    result = sh([str(venv / "bin" / "python"), "-c", probe], cwd=tmp_path)
    package, grammar, count = result.stdout.split("\n")[:3]
    site = (venv / "lib").resolve()
    assert Path(package).resolve().is_relative_to(site), package  # not the editable checkout
    assert Path(grammar).resolve().is_relative_to(site) and grammar.endswith("dcml/grammar/dcml.lark"), grammar
    assert count == "1"


def test_installed_package_reads_its_own_c_runtime(venv: Path, tmp_path: Path) -> None:
    probe = "from dcml.simulation import native_source as s; print(s.__file__); print('dcml_simulate(' in s.runtime())"
    result = sh([str(venv / "bin" / "python"), "-c", probe], cwd=tmp_path)
    module, found = result.stdout.split("\n")[:2]
    assert Path(module).resolve().is_relative_to((venv / "lib").resolve()), module
    assert found == "True"


def test_installed_dcml_check_reports_errors(venv: Path, tmp_path: Path) -> None:
    (tmp_path / "bad.dcml").write_text("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = u\nEND;\n", encoding="utf-8")
    result = subprocess.run(
        [str(venv / "bin" / "dcml-check"), "bad.dcml"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=clean_env(),
        timeout=120,
        check=False,
    )
    assert result.returncode == 1
    assert result.stdout.splitlines()[0] == "bad.dcml:4:9: error DCML104 expected `;` after the equation for `d(x)`"


def test_an_isolated_child_of_the_installed_server_imports_the_installed_dcml(venv: Path, tmp_path: Path) -> None:
    """The language server's children run `python -I` (nothing of the current folder on sys.path) with
    the server's sys.path: from a wheel, they import the installed package, never a planted one."""
    planted = tmp_path / "planted"
    (planted / "dcml").mkdir(parents=True)
    (planted / "dcml" / "__init__.py").write_text("raise SystemExit('the planted dcml ran')\n", encoding="utf-8")
    (planted / "json.py").write_text("raise SystemExit('the planted json ran')\n", encoding="utf-8")
    probe = (
        "import subprocess\n"
        "from dcml.lsp import isolated\n"
        "code = 'import dcml, json\\nprint(dcml.__file__)\\nprint(json.__file__)\\n'\n"
        f"done = subprocess.run(isolated.command(code), cwd={str(planted)!r}, capture_output=True, text=True)\n"
        "print(done.stdout + done.stderr, end='')\n"
    )
    result = sh([str(venv / "bin" / "python"), "-c", probe], cwd=tmp_path)
    package, stdlib_json = result.stdout.splitlines()[:2]
    assert Path(package).resolve().is_relative_to((venv / "lib").resolve()), result.stdout
    assert not Path(stdlib_json).is_relative_to(planted), result.stdout
