"""The architecture's rules (README, "Architecture"): the language core is pure Python on lark, and `dcml-check`
runs without the heavy libraries."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "server" / "dcml" / "language"
HEAVY = {"pygls", "lsprotocol", "sympy", "numpy", "scipy", "matplotlib"}
BART = ROOT / "examples" / "listing4-bart.dcml"


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_core_imports_only_the_standard_library_and_lark():
    allowed = set(sys.stdlib_module_names) | {"lark"}
    for path in sorted(CORE.rglob("*.py")):
        foreign = imported_modules(path) - allowed
        assert not foreign, f"{path.relative_to(ROOT)} imports {sorted(foreign)}"


def test_dcml_check_process_does_not_load_heavy_libraries():
    probe = (
        "import sys\n"
        "from dcml.cli.check import main\n"
        f"code = main([{str(BART)!r}])\n"
        f"heavy = sorted(m for m in sys.modules if m.split('.')[0] in {sorted(HEAVY)!r})\n"
        "print('HEAVY', heavy, 'CODE', code)\n"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True).stdout
    assert "HEAVY [] CODE 0" in out, out


def test_grammar_is_the_only_source_of_terminals():
    """The fast lexer takes its terminals from grammar/dcml.lark: every keyword of the builtins
    table is a terminal of the grammar, and no other module spells out a token regex."""
    from dcml.language.builtins import KEYWORDS
    from dcml.language.grammar import grammar_text, lexer

    text = grammar_text()
    for keyword in KEYWORDS:
        assert f'"{keyword}"' in text
    assert set(lexer().keywords) == set(KEYWORDS) | {"d"}


def test_the_project_reads_nothing_outside_the_repository():
    """A user's plain clone has nothing beside it: no test, benchmark, Makefile rule or CI script
    may reach the developers' reference folder beside the repository. This file is the one
    exception, for the optional comparison below, which skips where the folder is absent."""
    import re

    reaches_out = re.compile(r"""\.\./shared|["']shared["']\s*[,/)]|parents?\[\d\]\s*/\s*["']\.\.["']""")
    files = [
        ROOT / "Makefile",
        *(ROOT / ".ci").iterdir(),
        *(ROOT / "tests").rglob("*.py"),
        *(ROOT / "bench").rglob("*.py"),
    ]
    offenders = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in files
        if path.resolve() != Path(__file__).resolve()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if reaches_out.search(line)
    ]
    assert offenders == []


def test_listings_match_the_paper():
    """`examples/` keeps the paper's two listings verbatim. Where the developers' reference copy
    exists beside the repository, compare; a user's clone has none, and the test says so."""
    import pytest

    reference = ROOT.parent.joinpath("shared", "seed")
    if not reference.is_dir():
        pytest.skip("no reference copy of the paper's listings beside this clone (normal for a user's clone)")
    for name in ("listing1-differential-drive.dcml", "listing4-bart.dcml"):
        assert (ROOT / "examples" / name).read_bytes() == (reference / name).read_bytes(), name
