"""`dcml analyze` and the control summary of `dcml info`: text and JSON (the JSON as documented in
the README), exit statuses, one-line errors, and a core-only install naming the missing extra."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from dcml.cli.main import main
from dcml_test_helpers import EXAMPLES, REPO

README = REPO / "README.md"
#: A process in which SymPy cannot be imported, as in a core-only install.
CORE_ONLY = "import sys; sys.modules['sympy'] = None; from dcml.cli.main import main; sys.exit(main(sys.argv[1:]))"


def dcml(capsys, *args: str) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_text_report_of_the_unicycle(capsys):
    code, out, err = dcml(capsys, "analyze", EXAMPLES / "unicycle.dcml")
    assert (code, err) == (0, "")
    assert out.startswith("model Unicycle: nonholonomic · controllable · rank 2 → 3 at depth 1\n")
    assert "  over the configurations x, y, theta (none is algebraic)\n" in out
    assert "  rank by depth: 0: 2, 1: 3\n" in out and "    depth 1: [g_v, g_omega]\n" in out
    assert "    sin(theta) * d(x) - cos(theta) * d(y) = 0\n" in out


def test_bart_says_its_algebraic_configurations(capsys):
    code, out, _ = dcml(capsys, "analyze", EXAMPLES / "listing4-bart.dcml")
    assert code == 0
    assert "x, y, theta are algebraic: functions of the differential ones" in out
    assert "rank 4 → 6 at depth 1" in out


def test_the_json_is_the_one_the_readme_documents(capsys):
    """The README's example is this command's real output (so the schema it documents is the one)."""
    text = README.read_text(encoding="utf-8")
    marker = "<!-- dcml analyze examples/unicycle.dcml --at v=1 --format json -->\n```json\n"
    assert marker in text, "the README's JSON example of dcml analyze is missing"
    documented = json.loads(text.split(marker, 1)[1].split("```", 1)[0])
    code, out, _ = dcml(capsys, "analyze", EXAMPLES / "unicycle.dcml", "--at", "v=1", "--format", "json")
    assert code == 0
    assert json.loads(out) == documented
    # every key the README's prose explains is in the output
    (model,) = documented["models"]
    for key in ("dimensions", "not_affine", "drift", "ranks", "brackets", "constraints", "complete", "stopped"):
        assert f"`{key}`" in text and key in model


def test_json_of_a_file_with_several_models(capsys):
    code, out, _ = dcml(capsys, "analyze", EXAMPLES / "multi-model.dcml", "--format", "json")
    assert code == 0
    verdicts = {m["model"]: m["verdict"] for m in json.loads(out)["models"]}
    assert verdicts == {
        "PointMass2D": "accessible",
        "DubinsCar": "accessible",
        "TrackedSkidSteer": "controllable",
        "MecanumBase": "controllable",
    }


def test_not_control_affine_names_the_equation_and_the_action(capsys):
    code, out, _ = dcml(capsys, "analyze", EXAMPLES / "car-trailer.dcml", "--format", "json")
    assert code == 0
    (model,) = json.loads(out)["models"]
    assert (model["affine"], model["drift"], model["verdict"]) == (False, None, "not control-affine")
    assert model["not_affine"] == "`d(theta)` uses `tan(delta)` and `delta` is an action"


def test_linearization_in_text(capsys):
    code, out, _ = dcml(capsys, "analyze", EXAMPLES / "differential-drive.dcml", "--at", "theta=0.5")
    assert code == 0
    assert "  linearization at x=0, y=0, theta=0.5, u_l=0, u_r=0, L=0.16, r=0.033 (over x, y, theta):" in out
    assert "    Kalman rank: 2 of 3\n" in out and "never controllable" in out


def test_depth_and_deadline_give_partial_answers(capsys, tmp_path):
    trailer = tmp_path / "trailer.dcml"
    trailer.write_text(
        "BEGIN T\nACTION : v, omega;\nCONFIG : x, y, theta, theta1;\nd(x) = v * cos(theta);\n"
        "d(y) = v * sin(theta);\nd(theta) = omega;\nd(theta1) = v * sin(theta - theta1);\nEND;\n",
        encoding="utf-8",
    )
    code, out, _ = dcml(capsys, "analyze", trailer, "--depth", "1")
    assert code == 0 and "  partial: rank ≥ 3 at depth 1, stopped (depth limit 1)\n" in out
    code, out, _ = dcml(capsys, "analyze", trailer, "--deadline", "1e-9", "--format", "json")
    (model,) = json.loads(out)["models"]
    assert code == 0 and model["complete"] is False and model["verdict"] == "unknown"
    assert model["stopped"] == "rank ≥ 2 at depth 1, stopped (deadline 1e-09 s)"
    code, out, _ = dcml(capsys, "analyze", trailer)
    assert code == 0 and "rank 2 → 4 at depth 2" in out


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--model", "Nope"], "no model `Nope` in"),
        (["--at", "v"], "--at: `v` is not NAME=VALUE (write e.g. --at theta=0.5; FILE goes before the options)"),
        (["--at", "v=fast"], "--at v=fast: `fast` is not a number"),
        (["--at", "v=inf"], "--at v=inf: give a finite number"),
        (["--at", "speed=1"], "`speed` is not a configuration, action or parameter of `Unicycle`"),
    ],
)
def test_usage_errors_are_one_line_with_status_2(capsys, args, message):
    code, out, err = dcml(capsys, "analyze", EXAMPLES / "unicycle.dcml", *args)
    assert code == 2 and out == ""
    assert message in err and len(err.strip().splitlines()) == 1, err


def test_at_needs_one_model(capsys):
    code, _, err = dcml(capsys, "analyze", EXAMPLES / "multi-model.dcml", "--at", "x=1")
    assert code == 2 and "--at needs one model" in err and "add --model NAME" in err


def test_bad_depth_and_deadline_are_refused_by_the_parser(capsys):
    for args in (["--depth", "-1"], ["--deadline", "0"], ["--deadline", "soon"]):
        with pytest.raises(SystemExit) as caught:
            main(["analyze", str(EXAMPLES / "unicycle.dcml"), *args])
        assert caught.value.code == 2
        assert "error:" in capsys.readouterr().err


def test_a_document_with_errors_exits_1(capsys, tmp_path):
    bad = tmp_path / "bad.dcml"
    bad.write_text("BEGIN M\nACTION : v;\nCONFIG : x;\nd(x) = v * nope;\nEND;\n", encoding="utf-8")
    code, out, err = dcml(capsys, "analyze", bad)
    assert code == 1 and out == "" and "bad.dcml:4:" in err and "error DCML" in err


def test_a_model_that_cannot_be_lowered_exits_1_at_its_place(capsys, tmp_path):
    path = tmp_path / "zero.dcml"
    unicycle = (EXAMPLES / "unicycle.dcml").read_text(encoding="utf-8")
    path.write_text(unicycle + "BEGIN M\nACTION : v;\nCONFIG : x;\nd(x) = v / (1 - 1);\nEND;\n", encoding="utf-8")
    line = unicycle.count("\n") + 4
    code, out, err = dcml(capsys, "analyze", path, "--model", "M")
    assert code == 1 and out == ""
    message = "error: model `M` cannot be analysed: division by zero: the generated code would divide by zero here"
    assert err == f"{path}:{line}:8: {message}\n"


def test_a_missing_file_exits_2(capsys, tmp_path):
    code, _, err = dcml(capsys, "analyze", tmp_path / "none.dcml")
    assert code == 2 and "none.dcml: cannot read: No such file or directory" in err


def test_dcml_info_has_a_control_summary_per_model(capsys):
    code, out, _ = dcml(capsys, "info", EXAMPLES / "multi-model.dcml")
    assert code == 0
    assert re.findall(r"^  control: (.+)$", out, re.M) == [
        "drift · accessible · rank 3 → 4 at depth 1",
        "drift · accessible · rank 2 → 3 at depth 1",
        "nonholonomic · controllable · rank 2 → 3 at depth 1",
        "fully actuated · controllable · rank 3",
    ]
    code, out, _ = dcml(capsys, "info", EXAMPLES / "unicycle.dcml", "--format", "json")
    assert json.loads(out)["models"][0]["control"] == "nonholonomic · controllable · rank 2 → 3 at depth 1"


def _core_only(*args: str | Path, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", CORE_ONLY, *map(str, args)], capture_output=True, text=True, cwd=cwd, check=False
    )


def test_without_sympy_analyze_names_the_extra_and_info_says_how_to_get_it(tmp_path):
    result = _core_only("analyze", EXAMPLES / "unicycle.dcml", cwd=tmp_path)
    assert result.returncode == 2 and result.stdout == ""
    assert result.stderr.strip().splitlines() == [
        "dcml analyze: error: control analysis needs the `analysis` extra (SymPy), which is not installed; "
        "from a clone of dcml: pip install -e '.[analysis]'"
    ]
    info = _core_only("info", EXAMPLES / "multi-model.dcml", cwd=tmp_path)
    assert info.returncode == 0 and "  control:" not in info.stdout
    assert info.stdout.count("needs the `analysis` extra") == 1
    last = info.stdout.rstrip().splitlines()[-1]
    assert last == (
        "the control summary needs the `analysis` extra (SymPy), which is not installed; "
        "from a clone of dcml: pip install -e '.[analysis]'"
    )
