"""`dcml generate --target fmu`: one `<Model>.fmu` per model under -o, the FMI version and interfaces
chosen; a model that cannot be exported named at its place with the reason (nothing written); an existing
file that is not an FMU dcml wrote is kept unless --force; the FMU options refused with other targets."""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest
from dcml.cli.main import main
from fmpy import read_model_description

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_generate_writes_an_fmu_per_model(tmp_path, capsys):
    assert main(["generate", str(EXAMPLES / "unicycle.dcml"), "--target", "fmu", "-o", str(tmp_path)]) == 0
    path = tmp_path / "Unicycle.fmu"
    assert capsys.readouterr().out.splitlines() == [str(path)]
    description = read_model_description(str(path))
    assert description.fmiVersion == "3.0" and description.modelExchange and description.coSimulation
    out = tmp_path / "two"
    assert (
        main(["generate", str(EXAMPLES / "unicycle.dcml"), "-t", "fmu", "--fmi", "2", "--kind", "cs", "-o", str(out)])
        == 0
    )
    description = read_model_description(str(out / "Unicycle.fmu"))
    assert description.fmiVersion == "2.0" and description.modelExchange is None and description.coSimulation
    with zipfile.ZipFile(out / "Unicycle.fmu") as z:
        assert "binaries/linux64/Unicycle.so" in z.namelist()
    assert main(["generate", str(EXAMPLES / "unicycle.dcml"), "--target", "fmu", "-o", str(tmp_path)]) == 0  # again


def test_a_model_that_cannot_be_exported_is_named_and_nothing_is_written(tmp_path, capsys):
    files = [str(EXAMPLES / "unicycle.dcml"), str(EXAMPLES / "listing4-bart.dcml")]
    assert main(["generate", *files, "--target", "fmu", "-o", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "listing4-bart.dcml:" in err and "error: cannot export an FMU: model `Bart`: parameters" in err
    assert "no default" in err
    assert list(tmp_path.iterdir()) == []


def test_a_file_dcml_did_not_write_is_kept_unless_forced(tmp_path, capsys):
    mine = tmp_path / "Unicycle.fmu"
    mine.write_text("my notes\n")
    assert main(["generate", str(EXAMPLES / "unicycle.dcml"), "--target", "fmu", "-o", str(tmp_path)]) == 1
    assert "is not an FMU written by dcml; not overwriting it (use --force to overwrite)" in capsys.readouterr().err
    assert mine.read_text() == "my notes\n"
    assert main(["generate", str(EXAMPLES / "unicycle.dcml"), "-t", "fmu", "--force", "-o", str(tmp_path)]) == 0
    assert zipfile.is_zipfile(mine)


def test_the_fmu_options_belong_to_the_fmu_target(tmp_path, capsys):
    assert main(["generate", str(EXAMPLES / "unicycle.dcml"), "-t", "c", "--fmi", "2", "-o", str(tmp_path)]) == 2
    assert "--fmi and --kind are options of --target fmu" in capsys.readouterr().err
    assert main(["generate", str(EXAMPLES / "unicycle.dcml"), "-t", "fmu", "--with", "ompl", "-o", str(tmp_path)]) == 2
    assert "the fmu target has no adapter" in capsys.readouterr().err


BROKEN = "model B\n  configuration x\n  x' = y\nend\n"


@pytest.mark.parametrize(
    "case",
    ["no file", "empty folder", "stdin twice", "model with two files", "no such model", "errors", "bad bytes"],
)
def test_the_fmu_target_reads_and_checks_its_files_as_the_code_targets_do(case, tmp_path, capsys):
    """Both go through cli.checked_input: one message and one exit status for every input problem."""
    (tmp_path / "empty").mkdir()
    (tmp_path / "broken.dcml").write_text(BROKEN)
    (tmp_path / "bytes.dcml").write_bytes(b"model A\n  configuration x \xff\nend\n")
    unicycle = str(EXAMPLES / "unicycle.dcml")
    args = {
        "no file": [str(tmp_path / "missing.dcml")],
        "empty folder": [str(tmp_path / "empty")],
        "stdin twice": ["-", "-"],
        "model with two files": [unicycle, unicycle, "--model", "Unicycle"],
        "no such model": [unicycle, "--model", "Nope"],
        "errors": [str(tmp_path / "broken.dcml")],
        "bad bytes": [str(tmp_path / "bytes.dcml")],
    }[case]
    answers = []
    for target in ("c", "fmu"):
        status = main(["generate", *args, "--target", target, "-o", str(tmp_path / target)])
        answers.append((status, capsys.readouterr().err))
    assert answers[0] == answers[1]
    assert answers[0][0] in (1, 2) and answers[0][1].count("error") >= 1
    assert not (tmp_path / "c").exists() and not (tmp_path / "fmu").exists()
