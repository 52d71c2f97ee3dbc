"""Code generation without toolchains: the API, the CLI, determinism, safe writing, DCML601 and
escaping of doc text (the toolchain tests compile and run the output)."""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import dcml
import pytest
from dcml import codegen
from dcml.cli.main import main
from dcml.codegen import doc_text

ROOT = Path(__file__).resolve().parents[1]
BART = ROOT / "examples" / "listing4-bart.dcml"
DRIVE = ROOT / "examples" / "listing1-differential-drive.dcml"
CORPUS = Path(__file__).resolve().parent / "codegen_corpus"


def test_generate_returns_relative_paths_with_marker_for_every_target():
    document = dcml.load(BART)
    for target in codegen.TARGETS:
        files = codegen.generate(document, target, source=BART.name)
        assert files, target
        for path, content in files.items():
            assert not Path(path).is_absolute() and ".." not in Path(path).parts
            assert doc_text.is_marked(content.splitlines()[0]), (target, path)


def test_file_layout_per_target():
    document = dcml.load(BART)
    assert set(codegen.generate(document, "java", source=BART.name)) == {
        "robotics/models/Bart.java",
        "robotics/models/IFirstOrderModel.java",
    }
    assert set(codegen.generate(document, "python", source=BART.name)) == {"listing4_bart.py"}
    assert set(codegen.generate(document, "c", source=BART.name)) == {"listing4_bart.c", "listing4_bart.h"}
    assert set(codegen.generate(document, "cpp", source=BART.name)) == {"listing4_bart.hpp"}
    # without a source name, files are named after the (first) model
    assert set(codegen.generate(document, "c")) == {"Bart.c", "Bart.h"}


def test_java_has_listing3_shape():
    java = codegen.generate(dcml.load(DRIVE), "java")["robotics/models/DifferentialDrive.java"]
    assert "package robotics.models;" in java
    assert "public class DifferentialDrive implements IFirstOrderModel {" in java
    assert "private double L, r, u_l, u_r;" in java
    assert "public DifferentialDrive() {" in java
    assert 'throw new IllegalArgumentException("Actions must have size 2.");' in java
    assert 'throw new IllegalArgumentException("Parameters must have size 2.");' in java
    assert "public void computeDerivatives(double t, double[] y, double[] yDot) {" in java
    assert "java.lang.Math.cos(y[2])" in java
    interface = codegen.generate(dcml.load(DRIVE), "java")["robotics/models/IFirstOrderModel.java"]
    assert "extends org.apache.commons.math3.ode.FirstOrderDifferentialEquations" in interface


def test_default_package_when_none_is_given():
    document = dcml.loads("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n")
    assert "dcml/generated/M.java" in codegen.generate(document, "java")
    assert "namespace dcml::generated {" in codegen.generate(document, "cpp")["M.hpp"]


def test_integer_literals_stay_floating_point():
    document = dcml.loads("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = 1/2 + u * 3 / 4;\nEND;\n")
    for target in ("c", "java", "cpp"):
        code = "\n".join(codegen.generate(document, target).values())
        # no integer literal anywhere in an arithmetic expression (C and Java would divide integers)
        assert not re.search(r"(?<![\w.\[])\d+(?![\w.\]])\s*[-+*/]|[-+*/]\s*(?<![\w.])\d+(?![\w.\]])", code), target
    from dcml import numeric

    assert numeric.compile(document.model()).f([0.0], [2.0])[0] == 0.5 + 0.75 * 2.0


def test_python_api_accepts_path_text_and_document():
    by_path = dcml.generate(str(BART), "python")
    assert by_path == dcml.generate(BART, "python") == codegen.generate(dcml.load(BART), "python", source=BART.name)
    by_text = dcml.generate(BART.read_text(), "c")
    assert set(by_text) == {"Bart.c", "Bart.h"}
    assert dcml.generate(dcml.load(BART), "cpp", model="Bart")
    with pytest.raises(dcml.DcmlError):
        dcml.generate("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = q;\nEND;\n", "c")


def test_errors_are_refused():
    broken = dcml.analyze("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = q;\nEND;\n")
    with pytest.raises(codegen.GenerationError) as e:
        codegen.generate(broken, "c")
    assert e.value.diagnostics and all(d.is_error for d in e.value.diagnostics)
    with pytest.raises(ValueError, match="unknown target"):
        codegen.generate(dcml.load(BART), "fortran")
    with pytest.raises(codegen.GenerationError, match="no model `Nope`"):
        codegen.generate(dcml.load(BART), "c", model="Nope")


def test_literal_division_by_zero_is_refused_with_a_location():
    document = dcml.analyze("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = u / 0;\nEND;\n")
    assert not document.has_errors  # only a warning for the checker
    with pytest.raises(codegen.GenerationError) as e:
        codegen.generate(document, "c")
    assert e.value.span is not None and e.value.span.line == 3


def test_output_is_byte_identical_across_runs_and_processes():
    first = {t: codegen.generate(dcml.load(BART), t, source=BART.name) for t in codegen.TARGETS}
    again = {t: codegen.generate(dcml.load(BART), t, source=BART.name) for t in codegen.TARGETS}
    assert first == again
    script = (
        "import dcml, json, sys; from dcml import codegen;"
        f"d = dcml.load({str(BART)!r});"
        "print(json.dumps({t: codegen.generate(d, t, source='listing4-bart.dcml') for t in codegen.TARGETS}))"
    )
    import json

    for seed in ("1", "12345"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
        assert json.loads(out.stdout) == first


# -- writing --------------------------------------------------------------------------------
def test_write_is_safe(tmp_path):
    files = codegen.generate(dcml.load(BART), "c", source=BART.name)
    paths = codegen.write(files, tmp_path)
    assert [p.name for p in paths] == ["listing4_bart.c", "listing4_bart.h"]
    assert paths[0].read_text() == files["listing4_bart.c"]
    assert not list(tmp_path.glob(".*.tmp"))
    codegen.write(files, tmp_path)  # regenerating over our own files is fine
    paths[0].write_text("/* hand-written */\n")
    with pytest.raises(codegen.WriteError, match="not generated by dcml"):
        codegen.write(files, tmp_path)
    assert paths[0].read_text() == "/* hand-written */\n"
    assert paths[1].read_text() == files["listing4_bart.h"]  # nothing was written at all
    codegen.write(files, tmp_path, force=True)
    assert paths[0].read_text() == files["listing4_bart.c"]


def test_write_stays_inside_the_output_folder(tmp_path):
    for bad in ("../evil.c", "/etc/evil.c", "a/../../evil.c"):
        with pytest.raises(codegen.WriteError):
            codegen.write({bad: "x"}, tmp_path / "out")
    outside = tmp_path / "outside"
    outside.mkdir()
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "link").symlink_to(outside)
    with pytest.raises(codegen.WriteError, match="symbolic link"):
        codegen.write({"link/x.c": "// Generated by dcml -- do not edit.\n"}, tmp_path / "out")
    assert not list(outside.iterdir())


# -- the CLI --------------------------------------------------------------------------------
def test_cli_generates_every_target(tmp_path, capsys):
    for target in codegen.TARGETS:
        assert main(["generate", str(BART), "--target", target, "-o", str(tmp_path / target)]) == 0
    assert (tmp_path / "java" / "robotics" / "models" / "Bart.java").exists()
    assert (tmp_path / "c" / "listing4_bart.h").exists()
    assert "listing4_bart.py" in capsys.readouterr().out


def test_cli_refuses_to_overwrite_hand_written_files(tmp_path, capsys):
    (tmp_path / "listing4_bart.c").write_text("int main(void) { return 0; }\n")
    assert main(["generate", str(BART), "--target", "c", "-o", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "not generated by dcml" in err and "--force" in err and "Traceback" not in err
    assert (tmp_path / "listing4_bart.c").read_text().startswith("int main")
    assert main(["generate", str(BART), "--target", "c", "-o", str(tmp_path), "--force"]) == 0


def test_cli_exit_codes(tmp_path, capsys):
    broken = tmp_path / "broken.dcml"
    broken.write_text("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = q;\nEND;\n")
    assert main(["generate", str(broken), "--target", "c", "-o", str(tmp_path)]) == 1
    assert "DCML302" in capsys.readouterr().err
    assert main(["generate", str(tmp_path / "missing.dcml"), "--target", "c"]) == 2
    assert main(["generate", str(BART), "--target", "c", "--model", "Nope", "-o", str(tmp_path)]) == 2
    with pytest.raises(SystemExit) as e:
        main(["generate", str(BART), "--target", "cobol"])
    assert e.value.code == 2
    keyword = tmp_path / "keyword.dcml"
    keyword.write_text("BEGIN M\nPACKAGE : robotics.new.models;\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n")
    assert main(["generate", str(keyword), "--target", "java", "-o", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "DCML601" in err and "keyword.dcml:2:" in err


def test_cli_output_folder_that_is_a_file(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["generate", str(BART), "--target", "c", "-o", str(blocker)]) == 2
    assert "Traceback" not in capsys.readouterr().err


# -- DCML601 --------------------------------------------------------------------------------
def _model(package: str) -> dcml.Model:
    return dcml.loads(f"BEGIN M\nPACKAGE : {package};\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n").model()


def test_target_diagnostics_for_package_names():
    (java,) = codegen.target_diagnostics(_model("robotics.new.models"), "java")
    assert java.code == "DCML601" and "`new` is a Java keyword" in java.message and java.span.line == 1
    assert codegen.target_diagnostics(_model("java.robots"), "java")[0].code == "DCML601"
    assert codegen.target_diagnostics(_model("robotics.template"), "cpp")[0].code == "DCML601"
    assert codegen.target_diagnostics(_model("robotics.template"), "java") == []
    assert codegen.target_diagnostics(_model("robotics.new.models"), "python") == []
    assert codegen.target_diagnostics(_model("robotics.new.models"), "c") == []


def test_java_classes_differing_only_in_case_are_refused():
    document = dcml.loads(
        "BEGIN Car\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\nBEGIN car\nACTION : u;\nCONFIG : x;\nd(x) = u;\nEND;\n"
    )
    with pytest.raises(codegen.GenerationError) as e:
        codegen.generate(document, "java")
    assert e.value.diagnostics[0].code == "DCML601"
    assert codegen.generate(document, "c")


# -- mangling and escaping -------------------------------------------------------------------
def test_keyword_names_are_mangled_deterministically():
    document = dcml.load(CORPUS / "safety_keywords.dcml")
    python = codegen.generate(document, "python")["class_.py"]
    tree = ast.parse(python)
    classes = [n.name for n in tree.body if isinstance(n, ast.ClassDef)]
    assert classes == ["class_", "int_", "None_"]
    java = codegen.generate(document, "java")
    assert "corpus/safety/class_.java" in java
    assert "private double int_, double_, def, None, new_, lambda;" in java["corpus/safety/class_.java"]


def test_user_names_never_take_a_mangled_name():
    from dcml.codegen.naming import Namer

    namer = Namer({"class"})
    assert namer.names(["class", "class_", "x"]) == {"class": "class__", "class_": "class_", "x": "x"}
    namer.taken.add("t0")
    assert [namer.temporary(i) for i in range(2)] == ["t1", "t2"]


NASTY = 'a */ b /* c """ d \\ e ??/ f \\u002a\\u002f g @param <b> & π 🤖 \x07 \u202e \x00 end\\'


@pytest.mark.parametrize("line", [NASTY, "*/", "\\", '"""', "*\\", '"'])
def test_escaped_comments_cannot_be_broken_out_of(line):
    (c,) = doc_text.lines(line)
    safe_c = doc_text.c_safe(c)
    assert "*/" not in safe_c and "/*" not in safe_c and "??" not in safe_c and not safe_c.endswith("\\")
    safe_java = doc_text.java_safe(c)
    assert safe_java.isascii() and "*/" not in safe_java
    # Java translates \uXXXX before lexing: the only escapes left are ours, for `\` and non-ASCII.
    escapes = re.findall(r"\\u([0-9a-fA-F]{4})", safe_java)
    assert all(int(h, 16) >= 0x80 or int(h, 16) == 0x5C for h in escapes)
    assert safe_java.count("\\") == len(escapes)
    docstring = "\n".join(doc_text.python_docstring([c, c]))
    assert ast.literal_eval(docstring) == f"{c}\n{c}\n"
    assert all(ch.isprintable() for ch in c)


def test_python_docstring_round_trips_the_doc(tmp_path):
    document = dcml.load(CORPUS / "safety_keywords.dcml")
    source = codegen.generate(document, "python")["class_.py"]
    tree = ast.parse(source)
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "class_")
    doc = ast.get_docstring(cls, clean=False)
    assert '"""triple quotes"""' in doc and "\\u002a\\u002f" in doc and "U+202E" in doc and "🤖" in doc


def test_header_escapes_the_source_name():
    document = dcml.load(DRIVE)
    for target in codegen.TARGETS:
        for content in codegen.generate(document, target, source="evil*/\n#include <x>\\.dcml").values():
            first, second = content.splitlines()[:2]
            assert doc_text.is_marked(first)
            if target in ("python", "casadi"):  # Python modules: the name also goes into the docstring, inert
                ast.parse(content)
            else:
                assert "#include <x>" not in second
