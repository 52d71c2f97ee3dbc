"""The README's promises that can drift: its table of diagnostic codes equals the one in the code."""

from __future__ import annotations

import re
from pathlib import Path

from dcml.language.codes import CODES

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_code_table_matches_the_code_table():
    rows = re.findall(r"^\| (DCML\d{3}) \| (\w+) \| (\w+) \| (.+?) \|$", README.read_text(encoding="utf-8"), re.M)
    documented = {code: (severity, area, title) for code, severity, area, title in rows}
    actual = {c.code: (c.severity.value, c.area, c.title) for c in CODES.values()}
    assert documented == actual


def test_readme_names_the_two_front_doors():
    text = README.read_text(encoding="utf-8")
    assert "make demo" in text and "make test" in text


def test_the_pre_commit_snippet_names_a_tag_of_this_repository():
    """The README's pre-commit snippet gives `rev: vX.Y.Z`; that tag must exist (a user copies it)."""
    import re
    import subprocess

    readme = README.read_text(encoding="utf-8")
    snippet = readme[readme.index("### pre-commit") :]
    rev = re.search(r"rev:\s*(\S+)", snippet).group(1)
    assert rev == f"v{__import__('dcml').__version__}", f"the snippet's rev {rev} is not this release's tag"
    tags = subprocess.run(
        ["git", "tag", "--list"], cwd=README.parent, capture_output=True, text=True, check=False
    ).stdout.split()
    if not tags:
        import pytest

        pytest.skip("this checkout carries no tags (a shallow or tag-less clone)")
    assert rev in tags, f"README's pre-commit rev {rev} is not a tag of this repository ({tags})"
