"""`dcml fmt` never loses what a user wrote: an edit made while it runs, a named pipe, the owner,
group and mode of a file, its hard links; and its `--diff` applies with the real `patch`."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from dcml.cli import fmt as fmt_cli
from dcml.cli.main import main
from dcml_test_helpers import clean_env

UGLY = "BEGIN M ACTION : u; CONFIG : x; d(x) = u; END;"
PRETTY = "BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n"
EDITED = "BEGIN M ACTION : u, w; CONFIG : x; d(x) = u * w; END; // the user's edit"
IS_ROOT = os.geteuid() == 0


def fmt(*args: str) -> int:
    return main(["fmt", *args])


@pytest.fixture
def ugly(tmp_path: Path) -> Path:
    path = tmp_path / "ugly.dcml"
    path.write_text(UGLY, encoding="utf-8")
    return path


def edit_while_formatting(monkeypatch: pytest.MonkeyPatch, edit) -> None:
    """Run `edit` after fmt has read the file and before it replaces it (inside the formatting)."""
    real = fmt_cli.format_text

    def format_text(text: str) -> str:
        result = real(text)
        edit()
        return result

    monkeypatch.setattr(fmt_cli, "format_text", format_text)


# -- an edit made while fmt runs ------------------------------------------------------------------


def test_an_edit_made_while_formatting_is_kept(ugly: Path, monkeypatch, capsys) -> None:
    edit_while_formatting(monkeypatch, lambda: ugly.write_text(EDITED, encoding="utf-8"))
    assert fmt(str(ugly)) == 2
    assert ugly.read_text(encoding="utf-8") == EDITED
    err = capsys.readouterr().err
    assert f"dcml fmt: error: {ugly}: not rewritten: it changed while it was being formatted" in err
    assert [p.name for p in ugly.parent.iterdir()] == ["ugly.dcml"]  # no temporary left behind


def test_an_edit_of_the_same_size_and_time_is_kept(ugly: Path, monkeypatch) -> None:
    """Size and modification time alone cannot tell (coarse clocks): the content is compared too."""
    before = ugly.stat()
    same_size = UGLY.replace("u;", "v;", 1)

    def edit() -> None:
        ugly.write_text(same_size, encoding="utf-8")
        os.utime(ugly, ns=(before.st_atime_ns, before.st_mtime_ns))

    edit_while_formatting(monkeypatch, edit)
    assert fmt(str(ugly)) == 2
    assert ugly.read_text(encoding="utf-8") == same_size


def test_a_file_saved_by_renaming_meanwhile_is_kept(ugly: Path, monkeypatch) -> None:
    """Editors often save by writing a new file and renaming it over the old one (a new inode)."""

    def save() -> None:
        new = ugly.with_name("ugly.dcml~new")
        new.write_text(EDITED, encoding="utf-8")
        os.replace(new, ugly)

    edit_while_formatting(monkeypatch, save)
    assert fmt(str(ugly)) == 2
    assert ugly.read_text(encoding="utf-8") == EDITED


def test_a_file_removed_meanwhile_is_not_recreated(ugly: Path, monkeypatch) -> None:
    edit_while_formatting(monkeypatch, ugly.unlink)
    assert fmt(str(ugly)) == 2
    assert not ugly.exists()


def test_the_last_check_runs_after_the_temporary_is_written(ugly: Path, monkeypatch) -> None:
    """An edit that lands while the new text is being written is caught too."""
    real = os.fsync

    def fsync(fd: int) -> None:
        real(fd)
        ugly.write_text(EDITED, encoding="utf-8")

    monkeypatch.setattr(fmt_cli.os, "fsync", fsync)
    assert fmt(str(ugly)) == 2
    assert ugly.read_text(encoding="utf-8") == EDITED


# -- what is not a regular file -------------------------------------------------------------------


def test_a_named_pipe_is_refused_at_once_and_stays_a_pipe(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.dcml"
    os.mkfifo(fifo)
    for args in ([str(fifo)], ["--check", str(fifo)], ["--diff", str(fifo)]):
        result = subprocess.run(
            [sys.executable, "-m", "dcml.cli.main", "fmt", *args],
            capture_output=True,
            env=clean_env(),
            timeout=60,
            check=False,
        )
        assert result.returncode == 2, result.stderr
        assert f"{fifo}: is a named pipe; only regular files are rewritten" in result.stderr.decode()
        assert fifo.is_fifo()


def test_a_named_pipe_in_a_folder_is_not_searched(tmp_path: Path, capsys) -> None:
    os.mkfifo(tmp_path / "pipe.dcml")
    (tmp_path / "ugly.dcml").write_text(UGLY, encoding="utf-8")
    assert fmt(str(tmp_path)) == 0
    assert (tmp_path / "pipe.dcml").is_fifo()
    assert (tmp_path / "ugly.dcml").read_text(encoding="utf-8") == PRETTY


# -- the inode's metadata -------------------------------------------------------------------------


@pytest.mark.skipif(not IS_ROOT, reason="only root can give a file to another owner")
def test_root_keeps_the_owner_group_and_mode(ugly: Path) -> None:
    os.chown(ugly, 4321, 4322)
    ugly.chmod(0o640)
    assert fmt(str(ugly)) == 0
    st = ugly.stat()
    assert (st.st_uid, st.st_gid, stat.S_IMODE(st.st_mode)) == (4321, 4322, 0o640)
    assert ugly.read_text(encoding="utf-8") == PRETTY


def test_a_file_through_a_symbolic_link_keeps_the_link(ugly: Path) -> None:
    link = ugly.with_name("link.dcml")
    link.symlink_to(ugly.name)
    assert fmt(str(link)) == 0
    assert link.is_symlink() and ugly.read_text(encoding="utf-8") == PRETTY


def test_a_file_with_hard_links_is_refused_and_left_as_it_is(ugly: Path, capsys) -> None:
    """Replacing it would give one name a new inode and leave the other with the old text."""
    twin = ugly.with_name("twin.dcml")
    os.link(ugly, twin)
    assert fmt(str(ugly)) == 2
    assert "not rewritten: it has 2 hard links" in capsys.readouterr().err
    assert os.path.samefile(ugly, twin) and ugly.read_text(encoding="utf-8") == UGLY
    assert fmt("--check", str(ugly)) == 1  # reading and checking it is fine


def _xattrs_work(path: Path) -> bool:
    try:
        os.setxattr(path, "user.dcml.probe", b"1")
        os.removexattr(path, "user.dcml.probe")
    except (OSError, AttributeError):
        return False
    return True


def test_extended_attributes_are_kept(ugly: Path) -> None:
    """ACLs and security labels are extended attributes on Linux: a new file must carry them all."""
    if not _xattrs_work(ugly):
        pytest.skip("this file system keeps no user extended attributes")
    os.setxattr(ugly, "user.origin", b"the user's own tag")
    os.setxattr(ugly, "user.empty", b"")
    assert fmt(str(ugly)) == 0
    assert ugly.read_text(encoding="utf-8") == PRETTY
    assert os.getxattr(ugly, "user.origin") == b"the user's own tag" and os.getxattr(ugly, "user.empty") == b""


def test_extended_attributes_that_cannot_be_kept_refuse_the_rewrite(ugly: Path, monkeypatch, capsys) -> None:
    if not _xattrs_work(ugly):
        pytest.skip("this file system keeps no user extended attributes")
    os.setxattr(ugly, "user.origin", b"kept")
    real = os.setxattr

    def refuse(target, name, value, *args, **kwargs):
        if isinstance(target, int) and name == "user.origin":  # on the new file only
            raise PermissionError(1, "Operation not permitted")
        return real(target, name, value, *args, **kwargs)

    monkeypatch.setattr(os, "setxattr", refuse)
    assert fmt(str(ugly)) == 2
    err = capsys.readouterr().err
    assert "not rewritten: its extended attributes (user.origin) could not be kept" in err
    assert ugly.read_text(encoding="utf-8") == UGLY and os.getxattr(ugly, "user.origin") == b"kept"
    assert [p.name for p in ugly.parent.iterdir()] == [ugly.name]  # no temporary left behind


AS_NOBODY = ["setpriv", "--reuid=65534", "--regid=4323", "--clear-groups"]


def test_a_user_who_cannot_keep_the_owner_is_refused(nobodys_python) -> None:
    """`nobody` may write the file (group-writable, in a shared folder) but cannot make a new file
    owned by its owner: the rewrite is refused instead of taking the file over."""
    with tempfile.TemporaryDirectory() as name:
        shared = Path(name)
        os.chown(shared, 4321, 4323)
        shared.chmod(0o775)
        path = shared / "shared.dcml"
        path.write_text(UGLY, encoding="utf-8")
        os.chown(path, 4321, 4323)
        path.chmod(0o664)
        result = subprocess.run(
            [*AS_NOBODY, nobodys_python.python, "-m", "dcml.cli.main", "fmt", str(path)],
            cwd=shared,
            capture_output=True,
            env=nobodys_python.env,
            timeout=60,
            check=False,
        )
        err = result.stderr.decode()
        assert result.returncode == 2, err
        assert "not rewritten: its owner and group (4321:4323) could not be kept" in err
        st = path.stat()
        assert (st.st_uid, st.st_gid) == (4321, 4323) and path.read_text(encoding="utf-8") == UGLY
        assert [p.name for p in shared.iterdir()] == ["shared.dcml"]


# -- --diff applies with patch --------------------------------------------------------------------


def apply_patch(diff: bytes, cwd: Path) -> subprocess.CompletedProcess:
    if shutil.which("patch"):
        command = ["patch", "-p0", "--forward", "--batch", "--no-backup-if-mismatch"]
    else:
        command = ["git", "apply", "-p0", "--unsafe-paths", "-"]
    return subprocess.run(command, input=diff, cwd=cwd, capture_output=True, timeout=60, check=False)


@pytest.mark.parametrize(
    "data",
    [
        b"\xef\xbb\xbf" + UGLY.encode(),
        b"\xef\xbb\xbf" + PRETTY.encode(),  # only the mark changes
        b"\xef\xbb\xbf" + UGLY.replace("; ", ";\r\n").encode() + b"\r\n",
        UGLY.encode(),
        PRETTY.replace("u;\n", "u ;\n", 1).encode() + b"// end",
    ],
    ids=["bom", "bom-only", "bom-crlf", "plain", "no-final-newline"],
)
def test_diff_applies_with_patch(tmp_path: Path, data: bytes, monkeypatch, capsysbinary) -> None:
    path = tmp_path / "model.dcml"
    path.write_bytes(data)
    monkeypatch.chdir(tmp_path)
    assert fmt("--diff", "model.dcml") == 1
    diff = capsysbinary.readouterr().out
    assert path.read_bytes() == data  # --diff writes nothing
    result = apply_patch(diff, tmp_path)
    assert result.returncode == 0, (result.stdout + result.stderr).decode()
    assert fmt("--check", "model.dcml") == 0
    assert not path.read_bytes().startswith(b"\xef\xbb\xbf")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.dcml"]
