"""The FMU tests' shared builds: each example model exported once per session and FMI version (with
both interfaces), kept in a session folder, so validation, simulation and the derivative checks share one
build. FMPy is a test dependency (`.[dev]`); without it these tests are skipped."""

from __future__ import annotations

import functools
import zipfile
from dataclasses import dataclass
from pathlib import Path

import pytest

pytest.importorskip("fmpy")

import dcml
from dcml import fmu
from dcml.language import Model

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@functools.cache
def models() -> dict[tuple[str, str], Model]:
    """Every model of every example file, by (file name, model name)."""
    return {(p.name, m.name): m for p in sorted(EXAMPLES.glob("*.dcml")) for m in dcml.load(str(p)).models}


def exportable() -> list[tuple[str, str]]:
    out = []
    for key, model in models().items():
        if all(v is not None for v in model.param_defaults):
            out.append(key)
    return out


def refused() -> list[tuple[str, str]]:
    return [key for key in models() if key not in exportable()]


@dataclass(frozen=True)
class Built:
    path: Path
    folder: Path  # the archive unpacked
    model: Model
    fmi: int


class Builds:
    def __init__(self, root: Path) -> None:
        self.root = root
        self.cache: dict[tuple, Built] = {}

    def get(self, key: tuple[str, str], fmi: int, kinds: tuple[str, ...] = fmu.KINDS) -> Built:
        wanted = (key, fmi, kinds)
        if wanted not in self.cache:
            model = models()[key]
            exported = fmu.export(model, fmi=fmi, kinds=kinds)
            folder = self.root / f"{key[0]}-{key[1]}-{fmi}-{'-'.join(kinds)}"
            folder.mkdir(parents=True)
            path = folder / exported.name
            path.write_bytes(exported.data)
            with zipfile.ZipFile(path) as z:
                z.extractall(folder / "unpacked")
            self.cache[wanted] = Built(path, folder / "unpacked", model, fmi)
        return self.cache[wanted]


@pytest.fixture(scope="session")
def builds(tmp_path_factory) -> Builds:
    return Builds(tmp_path_factory.mktemp("fmus"))
