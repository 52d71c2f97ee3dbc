"""The C an FMU carries in sources/ builds warning-free under -std=c99 -Wall -Wextra -Werror (as the
FMI sources of any importer would be built), with the FMI declarations of its own and with the standard's
headers in their place (those FMPy ships: every definition then agrees with the standard's prototypes);
its buildDescription.xml lists what to compile, and the binary exports the FMI functions only."""

from __future__ import annotations

import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import fmpy
import pytest

from .conftest import exportable

#: One worker builds the FMUs once for every test here (`conftest.builds`) rather than each worker again.
pytestmark = pytest.mark.xdist_group("fmu")

CC = shutil.which("cc") or shutil.which("gcc")
HEADERS = Path(fmpy.__file__).parent / "c-code"
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC"]


def _compile(sources: Path, files: list[str], extra: list[str], out: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [CC, *STRICT, *extra, "-o", str(out), *files, "-lm"],
        cwd=sources,
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )


def _compiled(built) -> list[str]:
    if built.fmi == 3:
        root = ET.parse(built.folder / "sources" / "buildDescription.xml").getroot()
        return [e.get("name") for e in root.iter("SourceFile")]
    root = ET.parse(built.folder / "modelDescription.xml").getroot()
    return [e.get("name") for e in root.find("ModelExchange").iter("File")]


@pytest.mark.slow
@pytest.mark.skipif(CC is None, reason="no C compiler")
@pytest.mark.parametrize("fmi", [3, 2])
@pytest.mark.parametrize("key", exportable(), ids="-".join)
def test_the_sources_build_warning_free_with_our_declarations_and_the_standards(builds, key, fmi, tmp_path):
    built = builds.get(key, fmi)
    files = _compiled(built)
    assert files[-1] == f"dcml_fmi{fmi}.c" and len(files) == 2
    sources = built.folder / "sources"
    ours = _compile(sources, files, [], tmp_path / "ours.so")
    assert (ours.returncode, ours.stderr) == (0, "")
    standard = _compile(sources, files, ["-DDCML_STANDARD_HEADERS", f"-I{HEADERS}"], tmp_path / "standard.so")
    assert (standard.returncode, standard.stderr) == (0, "")


@pytest.mark.skipif(shutil.which("nm") is None, reason="no nm")
def test_the_binary_exports_the_fmi_functions_only(builds):
    built = builds.get(("bart.dcml", "Bart"), 3)
    binary = next((built.folder / "binaries").rglob("*.so"))
    done = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True, text=True, check=True)
    names = [line.split()[-1] for line in done.stdout.splitlines() if line.split()[1] in "TtDdBb"]
    assert "fmi3DoStep" in names and "fmi3GetDirectionalDerivative" in names
    assert [n for n in names if not n.startswith("fmi3")] == []
