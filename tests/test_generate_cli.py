"""`dcml generate` as a user runs it: several files and every target in one run, refusals that name
the file and the reason (hand-written or hand-edited files, two sources writing one file, a failing
model), and a core-only install without SymPy."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import dcml
import pytest
from dcml import codegen
from dcml.cli.main import main
from dcml.codegen import doc_text

ROOT = Path(__file__).resolve().parents[1]
DRIVE = ROOT / "examples" / "listing1-differential-drive.dcml"
BART = ROOT / "examples" / "listing4-bart.dcml"
GOOD = "BEGIN A\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n\n"


# -- several files, every target --------------------------------------------------------------
def test_several_files_and_every_target_in_one_run(tmp_path, capsys):
    assert main(["generate", str(DRIVE), str(BART), "--target", "all", "-o", str(tmp_path)]) == 0
    printed = capsys.readouterr().out.split()
    for target, name in (
        ("python", "listing1_differential_drive.py"),
        ("python", "listing4_bart.py"),
        ("c", "listing4_bart.h"),
        ("cpp", "listing1_differential_drive.hpp"),
        ("java", "robotics/models/Bart.java"),
        ("java", "robotics/models/DifferentialDrive.java"),
    ):
        path = tmp_path / target / name
        assert path.is_file() and str(path) in printed
    # the same bytes as one file, one target at a time
    assert (tmp_path / "c" / "listing4_bart.c").read_text() == codegen.generate(dcml.load(BART), "c", source=BART.name)[
        "listing4_bart.c"
    ]


def test_a_folder_is_every_dcml_file_below_it(tmp_path):
    src = tmp_path / "models"
    src.mkdir()
    (src / "one.dcml").write_text(GOOD)
    (src / "two.dcml").write_text(GOOD.replace("BEGIN A", "BEGIN B"))
    assert main(["generate", str(src), "--target", "c", "-o", str(tmp_path / "out")]) == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["one.c", "one.h", "two.c", "two.h"]


def test_nothing_is_written_when_one_file_fails(tmp_path, capsys):
    broken = tmp_path / "broken.dcml"
    broken.write_text("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = q;\nEND;\n")
    out = tmp_path / "out"
    assert main(["generate", str(DRIVE), str(broken), "--target", "python", "-o", str(out)]) == 1
    assert "DCML302" in capsys.readouterr().err
    assert not out.exists()


def test_model_takes_one_file(tmp_path, capsys):
    assert main(["generate", str(DRIVE), str(BART), "-t", "c", "-m", "Bart", "-o", str(tmp_path)]) == 2
    assert "--model takes one FILE" in capsys.readouterr().err


# -- two sources, one output file --------------------------------------------------------------
def test_two_sources_writing_one_file_are_refused_naming_both(tmp_path, capsys):
    a, b = tmp_path / "my-model.dcml", tmp_path / "my_model.dcml"
    a.write_text(GOOD)
    b.write_text(GOOD.replace("d(x) = u;", "d(x) = 2 * u;"))
    out = tmp_path / "out"
    assert main(["generate", str(a), str(b), "--target", "python", "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert str(a) in err and str(b) in err and "my_model.py" in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.parametrize("target", ["python", "c", "cpp", "casadi", "java"])
def test_a_later_run_does_not_replace_the_file_of_another_source(tmp_path, capsys, target):
    """`dcml generate my-model.dcml` then `dcml generate my_model.dcml` into one folder: the second
    replaced the first's my_model.py (and .c/.h, .hpp; Java's class of a model of the same name)
    silently. The marker names its source: another source's file is refused as in one run."""
    a, b = tmp_path / "my-model.dcml", tmp_path / "my_model.dcml"
    a.write_text(GOOD)
    b.write_text(GOOD.replace("d(x) = u;", "d(x) = 2 * u;"))
    out = tmp_path / "out"
    assert main(["generate", str(a), "--target", target, "-o", str(out)]) == 0
    first = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    assert main(["generate", str(b), "--target", target, "-o", str(out)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "was generated from my-model.dcml; my_model.dcml would replace it" in err
    assert "another output folder (-o)" in err and "--force" in err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == first  # nothing written
    assert main(["generate", str(a), "--target", target, "-o", str(out)]) == 0  # its own source: replaced
    assert main(["generate", str(b), "--target", target, "-o", str(tmp_path / "other")]) == 0
    assert main(["generate", str(b), "--target", target, "-o", str(out), "--force"]) == 0
    assert all("from my_model.dcml" in p.read_text().splitlines()[0] for p in out.rglob("*.*") if p.name in first)


def test_files_shared_by_documents_and_from_standard_input_name_no_source(tmp_path, monkeypatch):
    """Java's interface (the same for every document) and a file generated from standard input
    record no source: each may be replaced by another run's."""
    import io

    a, b = tmp_path / "a.dcml", tmp_path / "b.dcml"
    a.write_text("BEGIN A\nPACKAGE : p.q;\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n")
    b.write_text("BEGIN B\nPACKAGE : p.q;\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n")
    out = tmp_path / "out"
    assert main(["generate", str(a), "--target", "java", "-o", str(out)]) == 0
    assert main(["generate", str(b), "--target", "java", "-o", str(out)]) == 0
    assert sorted(p.name for p in (out / "p" / "q").iterdir()) == ["A.java", "B.java", "IFirstOrderModel.java"]
    monkeypatch.setattr("sys.stdin", io.TextIOWrapper(io.BytesIO(GOOD.encode())))
    assert main(["generate", "-", "--target", "python", "-o", str(out)]) == 0
    (made,) = out.glob("*.py")
    assert doc_text.origin(made.read_text().splitlines()[0]) is None
    other = tmp_path / "A.dcml"  # a named source whose file name is the one standard input's got
    other.write_text(GOOD.replace("d(x) = u;", "d(x) = 3 * u;"))
    assert made.name == "A.py"
    assert main(["generate", str(other), "--target", "python", "-o", str(out)]) == 0
    assert "from A.dcml" in made.read_text().splitlines()[0]


def test_a_shared_java_interface_is_not_a_collision(tmp_path):
    # Two documents in one package both write IFirstOrderModel.java, with the same text.
    a, b = tmp_path / "a.dcml", tmp_path / "b.dcml"
    a.write_text("BEGIN A\nPACKAGE : p.q;\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n")
    b.write_text("BEGIN B\nPACKAGE : p.q;\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n")
    assert main(["generate", str(a), str(b), "--target", "java", "-o", str(tmp_path / "out")]) == 0
    assert sorted(p.name for p in (tmp_path / "out" / "p" / "q").iterdir()) == [
        "A.java",
        "B.java",
        "IFirstOrderModel.java",
    ]


# -- hand-written and hand-edited files ---------------------------------------------------------
def test_a_generated_file_edited_by_hand_is_not_overwritten(tmp_path, capsys):
    assert main(["generate", str(DRIVE), "--target", "python", "-o", str(tmp_path)]) == 0
    path = tmp_path / "listing1_differential_drive.py"
    edited = path.read_text().replace("import math", "import math  # my change", 1)
    path.write_text(edited)
    capsys.readouterr()
    assert main(["generate", str(DRIVE), "--target", "python", "-o", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert str(path) in err and "edited by hand" in err and "--force" in err
    assert path.read_text() == edited
    assert main(["generate", str(DRIVE), "--target", "python", "-o", str(tmp_path), "--force"]) == 0
    assert "my change" not in path.read_text()
    # regenerating over an unchanged generated file is fine
    assert main(["generate", str(DRIVE), "--target", "python", "-o", str(tmp_path)]) == 0


@pytest.mark.parametrize(
    "first_line",
    [
        "# notes: Generated by dcml -- do not edit. (that is what the other files say)",
        "/* Generated by dcml 0.1.0 -- do not edit. */",
        "#Generated by dcml 0.1.0 -- do not edit.",
        "# Generated by dcml 0.1.0 -- do not edit. and then my own code",
    ],
)
def test_a_file_that_merely_mentions_the_marker_is_hand_written(tmp_path, capsys, first_line):
    path = tmp_path / "listing1_differential_drive.py"
    path.write_text(f"{first_line}\nprint('mine')\n")
    assert main(["generate", str(DRIVE), "--target", "python", "-o", str(tmp_path)]) == 1
    assert "not generated by dcml" in capsys.readouterr().err
    assert path.read_text().endswith("print('mine')\n")


def test_the_marker_is_the_exact_first_line_and_records_the_body():
    for target in codegen.TARGETS:
        for name, content in codegen.generate(dcml.load(BART), target, source=BART.name).items():
            first, _, body = content.partition("\n")
            assert doc_text.is_marked(first), (target, name)
            assert f"body sha256 {doc_text.body_digest(body)}" in first
            assert not doc_text.edited_by_hand(content)
            assert doc_text.edited_by_hand(content + " ")
            assert not doc_text.is_marked("x" + first) and not doc_text.is_marked(first + " x")


def test_files_from_before_the_body_digest_are_still_ours(tmp_path):
    path = tmp_path / "listing4_bart.c"
    path.write_text("// Generated by dcml 0.1.0 from listing4-bart.dcml (sha256 0123456789abcdef) -- do not edit.\nx\n")
    files = codegen.generate(dcml.load(BART), "c", source=BART.name)
    codegen.write(files, tmp_path)
    assert path.read_text() == files["listing4_bart.c"]


# -- where a generation error is reported --------------------------------------------------------
@pytest.mark.parametrize(
    ("equation", "line", "column"),
    [("d(x) = u + log(k - k);", 12, 1), ("d(x) = u / (k - k);", 12, 8)],
)
def test_a_generation_error_is_reported_on_the_failing_model(tmp_path, capsys, equation, line, column):
    path = tmp_path / "two.dcml"
    path.write_text(GOOD + f"BEGIN B\nACTION : u;\nPARAM : k;\nCONFIG : x;\n// B's equation\n{equation}\nEND;\n")
    assert main(["generate", str(path), "--target", "c", "-o", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"{path}:{line}:{column}: error: model `B`: "), err
    with pytest.raises(codegen.GenerationError) as e:
        codegen.generate(dcml.load(path), "python")
    assert e.value.span.line + 1 == line


# -- escaping the source name ---------------------------------------------------------------------
@pytest.mark.parametrize("name", ["a\x00b.dcml", "q\u2028r.dcml", 'x"""y\\.dcml', "bidi\u202e.dcml", "nl\nz.dcml"])
def test_control_characters_in_the_source_name_stay_inert(name, tmp_path):
    document = dcml.load(DRIVE)
    for target in codegen.TARGETS:
        for path, content in codegen.generate(document, target, source=name).items():
            assert doc_text.is_marked(content.partition("\n")[0]), (target, path)
            assert not any(ch in content for ch in "\x00\u2028\u202e"), (target, path)
            if target == "python":
                module: dict = {}
                exec(compile(content, path, "exec"), module)
                assert module["DifferentialDrive"](parameters=[1, 1], action=[1, 1]).rhs(0, [0, 0, 0])[0] == 1.0


# -- a core-only install ------------------------------------------------------------------------
NO_SYMPY = textwrap.dedent(
    """
    import sys

    class NoSympy:
        '''Acts as if SymPy were not installed (a core-only install).'''

        def find_spec(self, name, path=None, target=None):
            if name == "sympy" or name.startswith("sympy."):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, NoSympy())
    """
)


def test_a_core_only_install_names_the_missing_extra(tmp_path):
    (tmp_path / "sitecustomize.py").write_text(NO_SYMPY)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    check = subprocess.run([sys.executable, "-c", "import sympy"], capture_output=True, text=True, env=env)
    assert check.returncode != 0  # the finder is in place
    result = subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "generate", str(DRIVE), "--target", "c", "-o", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        env=env,
    )
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    assert "`codegen`" in lines[0] and "pip install -e '.[codegen]'" in lines[0]
    assert not (tmp_path / "out").exists()
