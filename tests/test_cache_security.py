"""The parser-table cache is a pickle, and unpickling runs code: `dcml-check` must never load a
cache file that another local user could have written or replaced. Each test plants a pickle whose
loading creates a marker file, runs a real `dcml-check` process, and looks for the marker."""

from __future__ import annotations

import os
import pickle
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from dcml_test_helpers import REPO, clean_env

BART = REPO / "examples" / "listing4-bart.dcml"
OTHER_UID = 12345

pytestmark = pytest.mark.skipif(not hasattr(os, "getuid"), reason="POSIX ownership and modes")


class _Planted:
    """Unpickling this creates (opens for writing) the marker file."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def plant(path: Path, marker: Path, header: bytes = b"") -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(header + pickle.dumps(_Planted(marker)))


def run_check(tmp_path: Path, xdg: Path) -> subprocess.CompletedProcess:
    env = clean_env(XDG_CACHE_HOME=str(xdg), TMPDIR=str(tmp_path / "tmp"), HOME=str(tmp_path / "home"))
    proc = subprocess.run(
        [sys.executable, "-m", "dcml.cli.check", str(BART)], capture_output=True, text=True, env=env, timeout=60
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr  # the check itself works, cache or not
    assert "Traceback" not in proc.stderr
    return proc


def cache_file(xdg: Path) -> Path:
    """Where the cache of this grammar lives under `xdg` (asked of the code, in a child process,
    so that the test's own environment is left alone)."""
    probe = "from dcml.language.tablecache import cache_path; print(cache_path())"
    env = clean_env(XDG_CACHE_HOME=str(xdg))
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True)
    return Path(out.stdout.strip())


@pytest.fixture
def marker(tmp_path: Path) -> Path:
    (tmp_path / "tmp").mkdir()
    (tmp_path / "home").mkdir()
    return tmp_path / "pwned"


def test_the_cache_lives_in_a_per_user_folder(tmp_path: Path) -> None:
    xdg = tmp_path / "xdg"
    assert cache_file(xdg).parent == xdg / "dcml"
    env = clean_env(HOME=str(tmp_path / "home"))
    env.pop("XDG_CACHE_HOME", None)
    probe = "from dcml.language.tablecache import cache_path; print(cache_path())"
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True).stdout
    assert Path(out.strip()).parent == tmp_path / "home" / ".cache" / "dcml"


def test_a_pickle_in_the_shared_temporary_folder_is_never_loaded(tmp_path: Path, marker: Path) -> None:
    """Another user creates `$TMPDIR/dcml-<uid>/` first and plants a pickle there."""
    folder = tmp_path / "tmp" / f"dcml-{os.getuid()}"
    plant(folder / "lark-cache.tmp", marker, header=b"any hash\n")  # lark's format: a hash line, then pickles
    os.chown(folder, OTHER_UID, OTHER_UID)
    os.chown(folder / "lark-cache.tmp", OTHER_UID, OTHER_UID)
    run_check(tmp_path, tmp_path / "xdg")
    assert not marker.exists()


def test_a_safe_cache_is_written_private_and_then_used(tmp_path: Path, marker: Path) -> None:
    xdg = tmp_path / "xdg"
    run_check(tmp_path, xdg)
    path = cache_file(xdg)
    assert path.is_file(), sorted(p.name for p in (xdg / "dcml").iterdir())
    assert stat.S_IMODE(os.lstat(path.parent).st_mode) == 0o700
    assert not os.lstat(path).st_mode & 0o077
    assert [p.name for p in path.parent.iterdir()] == [path.name]  # no temporary file left behind
    # The control for the tests below: a file in a folder that is safe *is* read (so planting works).
    plant(path, marker)
    os.chmod(path, 0o600)
    run_check(tmp_path, xdg)
    assert marker.exists()


@pytest.mark.parametrize("what", ["folder", "file"])
def test_a_cache_owned_by_another_user_is_not_loaded(tmp_path: Path, marker: Path, what: str) -> None:
    xdg = tmp_path / "xdg"
    path = cache_file(xdg)
    plant(path, marker)
    os.chmod(path.parent, 0o700)
    os.chown(path.parent if what == "folder" else path, OTHER_UID, OTHER_UID)
    run_check(tmp_path, xdg)
    assert not marker.exists()


@pytest.mark.parametrize(("what", "mode"), [("folder", 0o770), ("folder", 0o703), ("file", 0o620), ("file", 0o602)])
def test_a_cache_others_can_write_is_not_loaded(tmp_path: Path, marker: Path, what: str, mode: int) -> None:
    xdg = tmp_path / "xdg"
    path = cache_file(xdg)
    plant(path, marker)
    os.chmod(path.parent, 0o700)
    os.chmod(path.parent if what == "folder" else path, mode)
    run_check(tmp_path, xdg)
    assert not marker.exists()


def test_a_symlinked_folder_is_not_used(tmp_path: Path, marker: Path) -> None:
    xdg = tmp_path / "xdg"
    path = cache_file(xdg)
    elsewhere = tmp_path / "elsewhere"
    plant(elsewhere / path.name, marker)
    os.chmod(elsewhere, 0o700)
    xdg.mkdir()
    path.parent.symlink_to(elsewhere, target_is_directory=True)
    run_check(tmp_path, xdg)
    assert not marker.exists()
    assert sorted(p.name for p in elsewhere.iterdir()) == [path.name]  # nothing written through the link


def test_a_symlinked_file_is_not_used(tmp_path: Path, marker: Path) -> None:
    xdg = tmp_path / "xdg"
    path = cache_file(xdg)
    elsewhere = tmp_path / "elsewhere.pickle"
    plant(elsewhere, marker)
    path.parent.mkdir(parents=True, mode=0o700)
    path.symlink_to(elsewhere)
    run_check(tmp_path, xdg)
    assert not marker.exists()


def test_a_corrupt_cache_is_rebuilt(tmp_path: Path, marker: Path) -> None:
    xdg = tmp_path / "xdg"
    path = cache_file(xdg)
    path.parent.mkdir(parents=True, mode=0o700)
    path.write_bytes(b"not a pickle")
    os.chmod(path, 0o600)
    run_check(tmp_path, xdg)
    assert path.read_bytes() != b"not a pickle"


@pytest.mark.parametrize(
    ("mode", "loaded"),
    [(0o755, True), (0o1777, True), (0o777, False), (0o770, False)],
    ids=["private", "sticky", "world-writable", "group-writable"],
)
def test_a_cache_below_a_folder_others_can_write_is_not_loaded(tmp_path: Path, marker: Path, mode: int, loaded: bool):
    """Whoever may write a folder above the cache (and the sticky bit does not stop them) can rename the
    cache folder away and put their own, with their pickle, in its place."""
    above = tmp_path / "above"
    xdg = above / "xdg"
    path = cache_file(xdg)
    plant(path, marker)
    os.chmod(path.parent, 0o700)
    os.chmod(path, 0o600)
    os.chmod(above, mode)
    run_check(tmp_path, xdg)
    assert marker.exists() is loaded
