"""The CLIs against awkward standard streams and inputs: a full disk, closed streams, a broken pipe,
an endless device, a named pipe nobody writes to, and folders that cannot be read. Each must end
with one line on standard error and exit status 2, never a traceback or a hang (real processes,
with timeouts)."""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from dcml.cli import check as check_cli
from dcml.cli.main import main as dcml_main
from dcml_test_helpers import clean_env, model

CHECK = [sys.executable, "-m", "dcml.cli.check"]
DCML = [sys.executable, "-m", "dcml.cli.main"]
GOOD = model("Good")
UGLY = "BEGIN M ACTION : u; CONFIG : x; d(x) = u; END;"
TIMEOUT = 60
#: The three commands that read a model, each as `argv` before its file argument.
COMMANDS = {"check": CHECK, "fmt": [*DCML, "fmt"], "info": [*DCML, "info"]}
#: The same with their output on standard output (fmt writes the formatted text of `-` there).
OUTPUT = {"check": CHECK, "fmt-diff": [*DCML, "fmt", "--diff"], "info": [*DCML, "info"]}


def shell(command: str, cwd: Path, **kwargs) -> subprocess.CompletedProcess:
    """Run through a real shell, for its redirections (`>&-`, `<&-`, `>/dev/full`)."""
    return subprocess.run(
        ["bash", "-c", command],
        cwd=cwd,
        capture_output=True,
        env=clean_env(),
        timeout=TIMEOUT,
        check=False,
        **kwargs,
    )


def words(argv: list[str]) -> str:
    return " ".join(shlex.quote(a) for a in argv)


def assert_one_line_error(result: subprocess.CompletedProcess, *needles: str) -> str:
    err = result.stderr.decode("utf-8", errors="replace")
    assert result.returncode == 2, (result.returncode, err)
    assert "Traceback" not in err and "Exception ignored" not in err, err
    lines = [line for line in err.splitlines() if "error:" in line]
    assert len(lines) == 1, err
    for needle in needles:
        assert needle in lines[0], err
    return lines[0]


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    (tmp_path / "good.dcml").write_text(GOOD, encoding="utf-8")
    (tmp_path / "ugly.dcml").write_text(UGLY, encoding="utf-8")
    return tmp_path


# -- standard output ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", OUTPUT)
def test_stdout_on_a_full_disk(folder: Path, name: str) -> None:
    target = "ugly.dcml" if name == "fmt-diff" else "good.dcml"
    result = shell(f"{words(OUTPUT[name])} {target} >/dev/full", folder)
    assert_one_line_error(result, "cannot write to standard output", "No space left on device")


def test_fmt_of_stdin_to_a_full_disk(folder: Path) -> None:
    result = shell(f"{words(COMMANDS['fmt'])} - <ugly.dcml >/dev/full", folder)
    assert_one_line_error(result, "dcml fmt: error: cannot write to standard output")


@pytest.mark.parametrize("name", OUTPUT)
def test_closed_stdout(folder: Path, name: str) -> None:
    result = shell(f"{words(OUTPUT[name])} good.dcml >&-", folder)
    assert_one_line_error(result, "standard output is closed")


def test_fmt_of_stdin_with_stdout_closed(folder: Path) -> None:
    result = shell(f"{words(COMMANDS['fmt'])} - <ugly.dcml >&-", folder)
    assert_one_line_error(result, "standard output is closed")


def test_fmt_in_place_needs_no_stdout(folder: Path) -> None:
    """Rewriting files prints nothing on standard output, so a closed one is no problem."""
    result = shell(f"{words(COMMANDS['fmt'])} ugly.dcml >&-", folder)
    assert result.returncode == 0, result.stderr
    assert (folder / "ugly.dcml").read_text(encoding="utf-8").startswith("BEGIN M\n")


@pytest.mark.parametrize("name", OUTPUT)
def test_broken_pipe(folder: Path, name: str) -> None:
    target = "ugly.dcml" if name == "fmt-diff" else "good.dcml"
    read, write = os.pipe()
    os.close(read)  # nobody will ever read: the first write fails with EPIPE
    try:
        result = subprocess.run(
            [*OUTPUT[name], target], cwd=folder, stdout=write, stderr=subprocess.PIPE, env=clean_env(), timeout=60
        )
    finally:
        os.close(write)
    assert_one_line_error(result, "cannot write to standard output", "Broken pipe")


def test_stderr_on_a_full_disk_still_exits_2(folder: Path) -> None:
    for command in COMMANDS.values():
        result = shell(f"{words(command)} missing.dcml 2>/dev/full", folder)
        assert result.returncode == 2 and result.stdout == b""
        result = shell(f"{words(command)} good.dcml >/dev/full 2>/dev/full", folder)
        assert result.returncode == (0 if command == COMMANDS["fmt"] else 2)


def test_stderr_closed_keeps_stdout_clean(folder: Path) -> None:
    """With standard error closed, messages must not end up in standard output (print's fallback)."""
    result = shell(f"{words(COMMANDS['fmt'])} - <ugly.dcml 2>&-", folder)
    assert result.returncode == 0
    assert result.stdout.decode() == "BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n"


# -- standard input and special files -------------------------------------------------------------


@pytest.mark.parametrize("name", COMMANDS)
def test_closed_stdin(folder: Path, name: str) -> None:
    result = shell(f"{words(COMMANDS[name])} - <&-", folder)
    assert_one_line_error(result, "standard input is closed")


@pytest.mark.parametrize("name", COMMANDS)
def test_dev_zero_is_refused_without_reading_it_all(folder: Path, name: str) -> None:
    result = subprocess.run(
        [*COMMANDS[name], "/dev/zero"], cwd=folder, capture_output=True, env=clean_env(), timeout=TIMEOUT
    )
    line = assert_one_line_error(result, "/dev/zero")
    assert ("is a device" if name == "fmt" else "more than 16 MiB") in line


@pytest.mark.parametrize("name", COMMANDS)
def test_endless_stdin_is_capped(folder: Path, name: str) -> None:
    result = shell(f"{words(COMMANDS[name])} - </dev/zero", folder)
    assert_one_line_error(result, "standard input: more than 16 MiB")


@pytest.mark.parametrize("name", COMMANDS)
def test_a_named_pipe_without_writer_does_not_hang(folder: Path, name: str) -> None:
    fifo = folder / "pipe.dcml"
    os.mkfifo(fifo)
    result = subprocess.run(
        [*COMMANDS[name], str(fifo)], cwd=folder, capture_output=True, env=clean_env(), timeout=TIMEOUT
    )
    line = assert_one_line_error(result, str(fifo))
    assert ("is a named pipe; only regular files" if name == "fmt" else "nothing written to it") in line
    assert fifo.is_fifo()  # never replaced by a regular file


def test_a_pipe_with_a_writer_is_read(folder: Path) -> None:
    """`dcml-check <(…)` (a pipe that has a writer) is checked like a file."""
    result = shell(f"{words(CHECK)} <(cat good.dcml) && {words(COMMANDS['info'])} <(cat good.dcml)", folder)
    assert result.returncode == 0, result.stderr
    assert b"1 file checked: 0 errors, 0 warnings" in result.stdout and b"model Good" in result.stdout


# -- folders that cannot be read ------------------------------------------------------------------


@pytest.fixture
def tree(tmp_path: Path) -> Path:
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "good.dcml").write_text(GOOD, encoding="utf-8")
    (tmp_path / "locked").mkdir()
    (tmp_path / "locked" / "hidden.dcml").write_text(GOOD, encoding="utf-8")
    (tmp_path / "z.dcml").write_text(GOOD, encoding="utf-8")
    return tmp_path


@pytest.fixture
def locked_scandir(tree: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """`os.scandir` refuses the folder `locked` as it would for a user without read permission
    (root reads any folder, so a mode of 000 would not do)."""
    real = os.scandir
    locked = str(tree / "locked")

    def scandir(path: str | os.PathLike = ".") -> Iterator[os.DirEntry]:
        if os.fspath(path) == locked:
            raise PermissionError(13, "Permission denied", os.fspath(path))
        return real(path)

    monkeypatch.setattr(os, "scandir", scandir)
    return tree


def test_check_reports_an_unreadable_folder_and_checks_the_rest(locked_scandir: Path, capsys) -> None:
    tree = locked_scandir
    assert check_cli.main([str(tree)]) == 2
    captured = capsys.readouterr()
    assert f"dcml-check: error: {tree / 'locked'}: cannot read folder: Permission denied" in captured.err
    assert "2 files checked: 0 errors, 0 warnings" in captured.out  # a/good.dcml and z.dcml


def test_fmt_check_reports_an_unreadable_folder_and_checks_the_rest(locked_scandir: Path, capsys) -> None:
    tree = locked_scandir
    (tree / "z.dcml").write_text(UGLY, encoding="utf-8")
    assert dcml_main(["fmt", "--check", str(tree)]) == 2
    err = capsys.readouterr().err
    assert f"dcml fmt: error: {tree / 'locked'}: cannot read folder: Permission denied" in err
    assert f"would reformat {tree / 'z.dcml'}" in err
    assert "1 file would be reformatted, 1 file already formatted, 1 file could not be read or written" in err


def test_an_unreadable_folder_given_as_argument(locked_scandir: Path, capsys) -> None:
    tree = locked_scandir
    assert check_cli.main([str(tree / "locked"), str(tree / "z.dcml")]) == 2
    captured = capsys.readouterr()
    assert "locked: cannot read folder" in captured.err and "1 file checked" in captured.out


def test_an_unreadable_file_in_a_folder_does_not_stop_the_others(tree: Path, monkeypatch, capsys) -> None:
    from dcml.cli import input_files

    real = input_files.read

    def read(path: str, regular_only: bool = False) -> input_files.Source:
        if path.endswith("hidden.dcml"):
            raise input_files.UsageError(f"{path}: cannot read: Permission denied")
        return real(path, regular_only)

    monkeypatch.setattr(check_cli, "read", read)
    assert check_cli.main([str(tree)]) == 2
    captured = capsys.readouterr()
    assert "hidden.dcml: cannot read: Permission denied" in captured.err
    assert "2 files checked" in captured.out


#: Runs a command as `nobody` (setpriv, util-linux), with an interpreter and a copy of dcml that
#: `nobody` can reach (the `nobodys_python` fixture: the clone may sit in a private folder).
AS_NOBODY = ["setpriv", "--reuid=65534", "--regid=65534", "--clear-groups"]


@pytest.mark.parametrize(
    "module", [["dcml.cli.check"], ["dcml.cli.main", "fmt", "--check"]], ids=["check", "fmt-check"]
)
def test_a_mode_000_folder_for_an_ordinary_user(module: list[str], nobodys_python) -> None:
    """A real permission problem: the child runs as `nobody`, who cannot list a folder of mode 000."""
    command = [nobodys_python.python, "-m", *module]
    with tempfile.TemporaryDirectory() as name:
        root = Path(name)
        root.chmod(0o755)  # pytest's own tmp_path is private to root
        (root / "ok.dcml").write_text(GOOD, encoding="utf-8")
        (root / "locked").mkdir()
        (root / "locked" / "hidden.dcml").write_text(UGLY, encoding="utf-8")
        (root / "locked").chmod(0)
        try:
            result = subprocess.run(
                [*AS_NOBODY, *command, str(root)],
                cwd=root,
                capture_output=True,
                env=nobodys_python.env,
                timeout=TIMEOUT,
            )
        finally:
            (root / "locked").chmod(0o755)
    line = assert_one_line_error(result, f"{root / 'locked'}: cannot read folder: Permission denied")
    assert line.startswith("dcml")
    if module == ["dcml.cli.check"]:
        assert b"1 file checked: 0 errors, 0 warnings" in result.stdout
