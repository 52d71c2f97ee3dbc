"""Every "install the language server" message names an install that works (dcml is not on PyPI,
so a bare `pip install 'dcml[lsp]'` installs nothing), in the same words: `dcml.lsp.install`'s
`INSTALL_HINT`, which the Emacs, Neovim and VS Code plugins repeat."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest
from dcml.lsp.install import INSTALL_HINT

REPO = Path(__file__).resolve().parents[1]
EDITOR_HINTS = {
    "editors/emacs/dcml-mode.el": r'\(defconst dcml-lsp-install-hint\s+"([^"\\]*)"',
    "editors/nvim/lua/dcml/init.lua": r'M\.INSTALL_HINT = "([^"\\]*)"',
    "editors/vscode/src/server.ts": r'export const INSTALL_HINT =\s*"([^"\\]*)";',
}


def sources() -> list[Path]:
    """The files whose messages or instructions a user reads."""
    found = [REPO / "README.md", *(REPO / "server" / "dcml").rglob("*.py")]
    for folder in ("emacs", "nvim", "vscode"):
        for path in (REPO / "editors" / folder).rglob("*"):
            if path.is_file() and "node_modules" not in path.parts and path.suffix in {".el", ".lua", ".ts", ".md"}:
                found.append(path)
    return found


@pytest.mark.parametrize("path", sorted(EDITOR_HINTS))
def test_editors_repeat_the_hint_word_for_word(path):
    match = re.search(EDITOR_HINTS[path], (REPO / path).read_text(encoding="utf-8"))
    assert match, f"{path}: no install hint constant"
    assert match.group(1) == INSTALL_HINT, f"{path}: the install hint differs from dcml/lsp/install.py"


def test_the_hint_names_installs_that_work():
    project = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert project["name"] == "dcml" and "lsp" in project["optional-dependencies"]
    assert "dcml-lsp" in project["scripts"]
    assert "pip install -e '.[lsp]' in a clone" in INSTALL_HINT  # from a clone
    assert "[lsp]'" in INSTALL_HINT.split("wheel")[1]  # from a built wheel, with the extra
    assert "'dcml[lsp] @ git+" in INSTALL_HINT  # from the repository, without PyPI


def test_no_message_offers_a_pypi_install_that_does_not_exist():
    stale = re.compile(r"""pip install ['"]?dcml\[[a-z,]+\]['"]?(?!\s*@)""")
    offenders = [
        f"{path.relative_to(REPO)}:{text[: m.start()].count(chr(10)) + 1}: {m.group()}"
        for path in sources()
        for text in [path.read_text(encoding="utf-8", errors="replace")]
        for m in stale.finditer(text)
    ]
    assert not offenders, "installs that PyPI cannot satisfy:\n" + "\n".join(offenders)


def test_the_extras_table_is_pyprojects_list():
    from dcml.extras import EXTRAS

    declared = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert set(EXTRAS) == set(declared) - {"dev"}


def test_one_module_words_a_missing_extra():
    """The CLI's, the planner's and the editors' child's messages come from `dcml.extras.missing_extra`."""
    inline = re.compile(r"""pip install -e '\.\[""")
    allowed = {REPO / "server/dcml/extras.py", REPO / "server/dcml/lsp/install.py"}
    offenders = [
        str(path.relative_to(REPO))
        for path in (REPO / "server" / "dcml").rglob("*.py")
        if path not in allowed and inline.search(path.read_text(encoding="utf-8"))
    ]
    assert not offenders, "write the hint with dcml.extras.missing_extra: " + ", ".join(offenders)
