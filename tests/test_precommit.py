"""`.pre-commit-hooks.yaml` exercised with the real `pre-commit` tool (`pre-commit try-repo`).

try-repo clones the hook repository's HEAD commit, so uncommitted work would not be seen: the files
the package is built from are copied into a temporary git repository and committed there."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest
from dcml_test_helpers import REPO, clean_env, model, tool

pytestmark = pytest.mark.slow

#: What building and installing the package needs (see pyproject's build configuration).
NEEDED = ["pyproject.toml", "README.md", "LICENSE", ".pre-commit-hooks.yaml", "server", "grammar", "docs", "examples"]
IDENTITY = ["-c", "user.name=dcml tests", "-c", "user.email=tests@dcml.invalid", "-c", "commit.gpgsign=false"]


def git(*args: str, cwd: Path) -> None:
    subprocess.run(["git", *IDENTITY, *args], cwd=cwd, env=clean_env(), check=True, capture_output=True, timeout=60)


@pytest.fixture(scope="module")
def hook_repo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    assert shutil.which("git"), "git is needed for the pre-commit test"
    repo = tmp_path_factory.mktemp("hook-repo")
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info", "node_modules")
    for name in NEEDED:
        source = REPO / name
        assert source.exists(), source
        if source.is_dir():
            shutil.copytree(source, repo / name, ignore=ignore)
        else:
            shutil.copy2(source, repo / name)
    git("init", "-q", cwd=repo)
    git("add", "-A", cwd=repo)
    git("commit", "-q", "-m", "dcml hooks under test", cwd=repo)
    return repo


@pytest.fixture(scope="module")
def project(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("project")
    (root / "models").mkdir()
    (root / "models" / "good.dcml").write_text(model("Good"), encoding="utf-8")
    (root / "models" / "bad.dcml").write_text(model("Bad", body="d(x) = u"), encoding="utf-8")
    (root / "notes.txt").write_text("BEGIN not a model\n", encoding="utf-8")  # not matched by the hook
    git("init", "-q", cwd=root)
    git("add", "-A", cwd=root)
    return root


def try_repo(
    hook_repo: Path, project: Path, home: Path, *args: str, hook: str = "dcml-check"
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [tool("pre-commit"), "try-repo", str(hook_repo), hook, *args],
        cwd=project,
        env=clean_env(PRE_COMMIT_HOME=str(home), PRE_COMMIT_COLOR="never"),
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
    )


@pytest.fixture(scope="module")
def home(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("pre-commit-home")


def test_the_hook_fails_on_the_bad_file_with_its_code(hook_repo: Path, project: Path, home: Path) -> None:
    result = try_repo(hook_repo, project, home, "--all-files")
    output = result.stdout + result.stderr
    assert result.returncode == 1, output
    assert "dcml-check" in output and "Failed" in output
    bad = "models/bad.dcml:4:9: error DCML104 expected `;` after the equation for `d(x)`"
    assert bad in output
    assert "good.dcml:" not in output and "notes.txt" not in output
    assert "2 files checked: 1 error, 0 warnings" in output  # only the .dcml files reach the hook


def test_the_hook_passes_on_the_good_file(hook_repo: Path, project: Path, home: Path) -> None:
    result = try_repo(hook_repo, project, home, "--files", "models/good.dcml")
    output = result.stdout + result.stderr
    assert result.returncode == 0, output
    assert "dcml-check" in output and "Passed" in output


def test_the_hook_skips_when_no_dcml_file_changed(hook_repo: Path, project: Path, home: Path) -> None:
    result = try_repo(hook_repo, project, home, "--files", "notes.txt")
    output = result.stdout + result.stderr
    assert result.returncode == 0, output
    assert "no files to check" in output.lower() and "Skipped" in output


# -- dcml-fmt: rewrites files, as black and ruff-format do -------------------------------------------

UGLY = "BEGIN Ugly ACTION : u; CONFIG : x; d(x) = u; END;"


@pytest.fixture
def fmt_project(tmp_path: Path) -> Path:
    root = tmp_path / "project"
    root.mkdir()
    (root / "ugly.dcml").write_text(UGLY, encoding="utf-8")
    (root / "good.dcml").write_text(model("Good"), encoding="utf-8")
    (root / "broken.dcml").write_text(model("Bad", body="d(x) = u"), encoding="utf-8")
    git("init", "-q", cwd=root)
    git("add", "-A", cwd=root)  # pre-commit sees a hook's changes as differences from the index
    return root


def test_the_fmt_hook_rewrites_the_file_and_fails_once(hook_repo: Path, fmt_project: Path, home: Path) -> None:
    result = try_repo(hook_repo, fmt_project, home, "--files", "ugly.dcml", "good.dcml", hook="dcml-fmt")
    output = result.stdout + result.stderr
    assert result.returncode == 1, output
    assert "Failed" in output and "files were modified by this hook" in output
    assert (fmt_project / "ugly.dcml").read_text(encoding="utf-8") == model("Ugly")
    assert (fmt_project / "good.dcml").read_text(encoding="utf-8") == model("Good")
    git("add", "ugly.dcml", cwd=fmt_project)
    again = try_repo(hook_repo, fmt_project, home, "--files", "ugly.dcml", "good.dcml", hook="dcml-fmt")
    assert again.returncode == 0 and "Passed" in again.stdout + again.stderr, again.stdout + again.stderr


def test_the_fmt_hook_leaves_a_file_with_syntax_errors_alone(hook_repo: Path, fmt_project: Path, home: Path) -> None:
    result = try_repo(hook_repo, fmt_project, home, "--files", "broken.dcml", hook="dcml-fmt")
    output = result.stdout + result.stderr
    assert result.returncode == 1 and "broken.dcml:4:9: error DCML104" in output, output
    assert "files were modified" not in output
    assert (fmt_project / "broken.dcml").read_text(encoding="utf-8") == model("Bad", body="d(x) = u")
