"""`dcml-check` and `dcml` as whole processes: output formats, exit status, files, colour."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import dcml
import pytest
from dcml.cli.main import main
from dcml.language import CODES
from dcml_test_helpers import clean_env, model

CHECK = [sys.executable, "-m", "dcml.cli.check"]
DCML = [sys.executable, "-m", "dcml.cli.main"]
ANSI = re.compile(r"\x1b\[[0-9;]*m")
TEXT_LINE = re.compile(
    r"^(?P<path>.+?):(?P<line>\d+):(?P<col>\d+): (?P<severity>error|warning|info) (?P<code>DCML\d{3}) (?P<message>.+)$"
)
SUMMARY = re.compile(r"^\d+ files? checked: \d+ errors?, \d+ warnings?$")

GOOD = model("Good")
BAD = model("Bad", body="d(x) = u")  # 4:9 missing `;`
WARN = model("Warn", sections="ACTION : u, w;\nCONFIG : x;")  # 2:13 unused action


def run(args: list[str], cwd: Path, stdin: bytes | None = None, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        args, cwd=cwd, input=stdin, capture_output=True, env=clean_env(**env), timeout=60, check=False
    )


def out(result: subprocess.CompletedProcess) -> str:
    return result.stdout.decode("utf-8")


def err(result: subprocess.CompletedProcess) -> str:
    return result.stderr.decode("utf-8")


@pytest.fixture
def files(tmp_path: Path) -> Path:
    (tmp_path / "good.dcml").write_text(GOOD, encoding="utf-8")
    (tmp_path / "bad.dcml").write_text(BAD, encoding="utf-8")
    (tmp_path / "warn.dcml").write_text(WARN, encoding="utf-8")
    return tmp_path


# -- text format and exit status ----------------------------------------------------------------


def test_text_format_lines_and_summary(files: Path) -> None:
    result = run([*CHECK, "bad.dcml", "good.dcml", "warn.dcml"], files)
    assert result.returncode == 1
    lines = out(result).splitlines()
    assert lines == [
        "bad.dcml:4:9: error DCML104 expected `;` after the equation for `d(x)`",
        "warn.dcml:2:13: warning DCML501 action `w` is declared but never used",
        "3 files checked: 1 error, 1 warning",
    ]
    assert all(TEXT_LINE.match(line) for line in lines[:-1])
    assert SUMMARY.match(lines[-1])
    assert err(result) == ""


def test_clean_file_exits_0(files: Path) -> None:
    result = run([*CHECK, "good.dcml"], files)
    assert (result.returncode, out(result)) == (0, "1 file checked: 0 errors, 0 warnings\n")


def test_errors_exit_1(files: Path) -> None:
    assert run([*CHECK, "bad.dcml"], files).returncode == 1


def test_warnings_only_exit_0_and_1_with_strict(files: Path) -> None:
    relaxed = run([*CHECK, "warn.dcml"], files)
    strict = run([*CHECK, "--strict", "warn.dcml"], files)
    assert relaxed.returncode == 0 and strict.returncode == 1
    assert out(relaxed) == out(strict)
    assert "warning DCML501" in out(relaxed)


def test_missing_file_exits_2(files: Path) -> None:
    result = run([*CHECK, "good.dcml", "missing.dcml"], files)
    assert result.returncode == 2
    assert "missing.dcml" in err(result) and "no such file" in err(result)
    assert "Traceback" not in err(result)


def test_bad_option_exits_2(files: Path) -> None:
    for args in (["--bogus", "good.dcml"], ["--format", "xml", "good.dcml"], []):
        result = run([*CHECK, *args], files)
        assert result.returncode == 2, args
        assert "usage: dcml-check" in err(result)


def test_directory_without_dcml_files_exits_2(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("BEGIN", encoding="utf-8")
    result = run([*CHECK, "."], tmp_path)
    assert result.returncode == 2 and "no .dcml files" in err(result)


def test_unreadable_file_exits_2(files: Path) -> None:
    (files / "dir.dcml").mkdir()  # a directory named like a file: searched, holds nothing
    target = files / "locked.dcml"
    target.write_text(GOOD, encoding="utf-8")
    target.chmod(0)
    try:
        if os.access(target, os.R_OK):
            pytest.skip("running as a user who can read any file (root)")
        result = run([*CHECK, "locked.dcml"], files)
        assert result.returncode == 2 and "cannot read" in err(result)
    finally:
        target.chmod(0o644)


def test_directories_are_searched_recursively(tmp_path: Path) -> None:
    (tmp_path / "a" / "b").mkdir(parents=True)
    (tmp_path / "a" / "top.dcml").write_text(GOOD, encoding="utf-8")
    (tmp_path / "a" / "b" / "deep.dcml").write_text(BAD, encoding="utf-8")
    (tmp_path / "a" / "b" / "ignored.txt").write_text(BAD, encoding="utf-8")
    (tmp_path / "a" / "b" / "ignored.dcml.bak").write_text(BAD, encoding="utf-8")
    result = run([*CHECK, "a"], tmp_path)
    assert result.returncode == 1
    deep = os.path.join("a", "b", "deep.dcml")
    assert out(result).splitlines() == [
        f"{deep}:4:9: error DCML104 expected `;` after the equation for `d(x)`",
        "2 files checked: 1 error, 0 warnings",
    ]


def test_stdin(files: Path) -> None:
    result = run([*CHECK, "-"], files, stdin=BAD.encode())
    assert result.returncode == 1
    assert out(result).splitlines()[0] == "<stdin>:4:9: error DCML104 expected `;` after the equation for `d(x)`"
    clean = run([*CHECK, "-"], files, stdin=GOOD.encode())
    assert clean.returncode == 0


def test_invalid_utf8_gives_dcml109_without_traceback(tmp_path: Path) -> None:
    (tmp_path / "latin1.dcml").write_bytes(GOOD.replace("u;", "u; // caf\xe9").encode("latin-1"))
    result = run([*CHECK, "latin1.dcml"], tmp_path)
    assert result.returncode == 1
    lines = out(result).splitlines()
    assert lines[0] == "latin1.dcml:2:19: error DCML109 byte 0xe9 is not valid UTF-8; save the file as UTF-8"
    assert lines[1:] == ["1 file checked: 1 error, 0 warnings"]  # one mistake, one diagnostic
    assert "Traceback" not in err(result)


def test_utf8_with_bom_is_accepted(tmp_path: Path) -> None:
    (tmp_path / "bom.dcml").write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    result = run([*CHECK, "bom.dcml"], tmp_path)
    assert result.returncode == 0, out(result)


# -- machine formats ----------------------------------------------------------------------------


def test_json_format(files: Path) -> None:
    result = run([*CHECK, "--format", "json", "bad.dcml", "warn.dcml", "good.dcml"], files)
    assert result.returncode == 1
    data = json.loads(out(result))
    assert data["summary"] == "3 files checked: 1 error, 1 warning"
    records = data["diagnostics"]
    assert [(r["path"], r["line"], r["column"], r["severity"], r["code"]) for r in records] == [
        ("bad.dcml", 4, 9, "error", "DCML104"),
        ("warn.dcml", 2, 13, "warning", "DCML501"),
    ]
    for r in records:
        assert set(r) >= {"path", "line", "column", "endLine", "endColumn", "severity", "code", "message"}
        assert (r["endLine"], r["endColumn"]) >= (r["line"], r["column"])
    assert records[1]["endColumn"] == 14 and "`w`" in records[1]["message"]


def test_sarif_format(files: Path) -> None:
    result = run([*CHECK, "--format", "sarif", "bad.dcml", "warn.dcml"], files)
    assert result.returncode == 1
    log = json.loads(out(result))
    assert log["version"] == "2.1.0"
    assert "sarif" in log["$schema"] and "2.1.0" in log["$schema"]
    (run_,) = log["runs"]
    assert run_["columnKind"] == "unicodeCodePoints"  # the columns printed are code points, not UTF-16 units
    driver = run_["tool"]["driver"]
    assert driver["name"] == "dcml-check" and driver["version"] == dcml.__version__
    rule_ids = [r["id"] for r in driver["rules"]]
    assert rule_ids == list(CODES)
    for rule in driver["rules"]:
        assert rule["shortDescription"]["text"]
        assert rule["defaultConfiguration"]["level"] in ("error", "warning", "note")
    results = run_["results"]
    assert [r["ruleId"] for r in results] == ["DCML104", "DCML501"]
    assert [r["level"] for r in results] == ["error", "warning"]
    for r in results:
        assert r["ruleId"] in rule_ids and r["message"]["text"]
        (location,) = r["locations"]
        physical = location["physicalLocation"]
        assert physical["artifactLocation"]["uri"] in ("bad.dcml", "warn.dcml")
        region = physical["region"]
        assert region["startLine"] >= 1 and region["startColumn"] >= 1
        assert (region["endLine"], region["endColumn"]) >= (region["startLine"], region["startColumn"])
    assert results[0]["locations"][0]["physicalLocation"]["region"]["startLine"] == 4
    assert results[0]["locations"][0]["physicalLocation"]["region"]["startColumn"] == 9


def test_github_format(files: Path) -> None:
    result = run([*CHECK, "--format", "github", "bad.dcml", "warn.dcml"], files)
    assert result.returncode == 1
    lines = out(result).splitlines()
    annotation = re.compile(r"^::(error|warning) file=([^,]+),line=(\d+),col=(\d+)(?:,[^:]*)?::(.+)$")
    matches = [annotation.match(line) for line in lines[:-1]]
    assert all(matches), lines
    found = [(m[1], m[2], m[3], m[4]) for m in matches]
    assert found == [("error", "bad.dcml", "4", "9"), ("warning", "warn.dcml", "2", "13")]
    assert matches[0][5] == "expected `;` after the equation for `d(x)`"
    assert SUMMARY.match(lines[-1])


def test_github_format_escapes_newlines_and_separators(tmp_path: Path) -> None:
    odd = tmp_path / "a,b:c.dcml"
    odd.write_text(BAD, encoding="utf-8")
    result = run([*CHECK, "--format", "github", odd.name], tmp_path)
    first = out(result).splitlines()[0]
    assert first.startswith("::error file=a%2Cb%3Ac.dcml,line=4,col=9")


# -- colour -------------------------------------------------------------------------------------


def test_no_colour_when_not_a_terminal(files: Path) -> None:
    result = run([*CHECK, "bad.dcml"], files, TERM="xterm-256color")
    assert not ANSI.search(out(result))


def test_colour_always(files: Path) -> None:
    result = run([*CHECK, "--color", "always", "bad.dcml"], files)
    text = out(result)
    assert ANSI.search(text)
    assert ANSI.sub("", text) == out(run([*CHECK, "bad.dcml"], files))
    never = run([*CHECK, "--color", "never", "bad.dcml"], files)
    assert not ANSI.search(out(never))


@pytest.mark.skipif(sys.platform == "win32", reason="pseudo-terminals are POSIX")
def test_colour_on_a_terminal(files: Path) -> None:
    import pty

    def on_tty(**env: str) -> str:
        leader, follower = pty.openpty()
        try:
            proc = subprocess.run(
                [*CHECK, "bad.dcml"],
                cwd=files,
                stdout=follower,
                stderr=subprocess.PIPE,
                env=clean_env(**env),
                timeout=60,
                check=False,
            )
            os.close(follower)
            follower = -1
            chunks = []
            while True:
                try:
                    chunk = os.read(leader, 4096)
                except OSError:
                    break
                if not chunk:
                    break
                chunks.append(chunk)
            assert proc.returncode == 1
            return b"".join(chunks).decode("utf-8")
        finally:
            if follower >= 0:
                os.close(follower)
            os.close(leader)

    assert ANSI.search(on_tty(TERM="xterm-256color"))
    assert not ANSI.search(on_tty(TERM="xterm-256color", NO_COLOR="1"))
    assert not ANSI.search(on_tty(TERM="dumb"))


# -- help, version, `dcml` ----------------------------------------------------------------------


def test_version(tmp_path: Path) -> None:
    for command, name in ((CHECK, "dcml-check"), (DCML, "dcml")):
        result = run([*command, "--version"], tmp_path)
        assert result.returncode == 0
        assert out(result).strip() == f"{name} {dcml.__version__}"


def test_help(tmp_path: Path) -> None:
    result = run([*CHECK, "--help"], tmp_path)
    assert result.returncode == 0
    text = out(result)
    assert text.startswith("usage: dcml-check")
    for option in ("--format", "--strict", "--color", "text,json,sarif,github", "Exit status"):
        assert option in text
    result = run([*DCML, "--help"], tmp_path)
    assert result.returncode == 0
    for command in ("check", "fmt", "info"):
        assert re.search(rf"^\s+{command}\s", out(result), re.M), command
    for command in ("check", "info", "fmt"):
        sub = run([*DCML, command, "--help"], tmp_path)
        assert sub.returncode == 0 and out(sub).startswith(f"usage: dcml {command}"), command


def test_help_names_every_target_of_the_table(tmp_path: Path) -> None:
    """`dcml --help` said "Java, Python, C or C++" after CasADi became a target: the line of
    `generate` is made from the table of targets, and `generate --help` offers every one."""
    from dcml.codegen.targets import ALL_TARGETS, PACKAGED

    result = run([*DCML, "--help"], tmp_path)
    listed = " ".join(re.search(r"^\s+generate\s+(.*?)(?=^\s+simulate\s)", out(result), re.M | re.S)[1].split())
    for target in ALL_TARGETS:
        assert re.search(rf"(?<![\w+]){re.escape(target.title)}(?![\w+])", listed), (target.title, listed)
    sub = out(run([*DCML, "generate", "--help"], tmp_path))
    assert "{" + ",".join([*(t.name for t in ALL_TARGETS), "all", *PACKAGED]) + "}" in sub


def test_dcml_without_command_exits_2(tmp_path: Path) -> None:
    result = run(DCML, tmp_path)
    assert result.returncode == 2 and "usage: dcml" in err(result)


@pytest.mark.parametrize(
    "args",
    [["good.dcml"], ["bad.dcml"], ["warn.dcml"], ["--strict", "warn.dcml"], ["--format", "json", "."], ["nope.dcml"]],
)
def test_dcml_check_behaves_like_dcml_check(files: Path, args: list[str]) -> None:
    alone = run([*CHECK, *args], files)
    sub = run([*DCML, "check", *args], files)
    assert (sub.returncode, out(sub)) == (alone.returncode, out(alone))
    assert err(sub).replace("dcml check", "dcml-check") == err(alone)


def test_console_scripts_next_to_the_interpreter(files: Path) -> None:
    """The installed entry points (the pre-commit hook runs `dcml-check`) do what the modules do."""
    folder = Path(sys.executable).parent
    scripts = [folder / "dcml-check", folder / "dcml"]
    if not all(s.is_file() for s in scripts):
        pytest.skip(f"the package is not installed with its console scripts next to {sys.executable}")
    assert run([str(scripts[0]), "bad.dcml"], files).returncode == 1
    assert out(run([str(scripts[1]), "check", "bad.dcml"], files)) == out(run([*CHECK, "bad.dcml"], files))


def test_dcml_info_on_bart(bart_path: Path, tmp_path: Path) -> None:
    result = run([*DCML, "info", str(bart_path.resolve())], tmp_path)
    assert result.returncode == 0, err(result)
    text = out(result)
    assert text.startswith("model Bart (package robotics.models)")
    assert "dimensions: 9 configurations, 4 actions, 3 parameters, 0 constants" in text
    states = re.findall(r"^\s+y\[(\d)\] = (\w+): (\w+)$", text, re.M)
    assert len(states) == 9
    assert [int(i) for i, _, _ in states] == list(range(9))
    kinds = {name: kind for _, name, kind in states}
    assert {n for n, k in kinds.items() if k == "algebraic"} == {"x", "y", "theta"}
    differential = {"x_front", "y_front", "phi_front", "x_rear", "y_rear", "phi_rear"}
    assert {n for n, k in kinds.items() if k == "differential"} == differential


def test_dcml_info_on_a_broken_file_exits_1(files: Path) -> None:
    result = run([*DCML, "info", "bad.dcml"], files)
    assert result.returncode == 1
    assert "bad.dcml:4:9: error DCML104" in err(result)


@pytest.mark.parametrize("command", [["info"], ["analyze"], ["generate", "--target", "c", "-o", "out"]])
def test_a_folder_without_models_is_a_usage_error(tmp_path: Path, command: list[str], capsys) -> None:
    """`dcml info` and `dcml analyze` read one file: a folder is refused (it was an IsADirectoryError
    traceback); `dcml generate` searches a folder, and one without a .dcml file is an error (it
    wrote nothing and exited 0)."""
    folder = tmp_path / "models"
    folder.mkdir()
    code = main([command[0], str(folder), *command[1:]])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err
    assert f"{folder}: is a folder; give a .dcml file" in err or f"no .dcml files found in {folder}" in err


def test_sarif_columns_count_code_points(tmp_path: Path) -> None:
    """After an astral character (two UTF-16 units, one code point) the column is the code point's."""
    (tmp_path / "astral.dcml").write_text(
        "BEGIN Astral\nBEGIN_CONFIG\n  x IN [0, 1];\nEND_CONFIG\nBEGIN_CONSTRAINTS\n  VAR x' = /* 🚗 */ nowhere;\n"
        "END_CONSTRAINTS\nEND Astral\n",
        encoding="utf-8",
    )
    result = run([*CHECK, "--format", "sarif", "astral.dcml"], tmp_path)
    found = [r for r in json.loads(out(result))["runs"][0]["results"] if "nowhere" in r["message"]["text"]]
    region = found[0]["locations"][0]["physicalLocation"]["region"]
    line = (tmp_path / "astral.dcml").read_text(encoding="utf-8").splitlines()[region["startLine"] - 1]
    assert line[region["startColumn"] - 1 : region["endColumn"] - 1] == "nowhere", (line, region)
