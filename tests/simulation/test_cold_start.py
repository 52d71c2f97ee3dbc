"""A process that runs a model compiled by an earlier one imports no SymPy: the generated classes and
the native library's name come from the user's private cache (`dcml.generated_store`), and the run
gives what a cold one gives. An entry another user could have written or swapped (a wrong owner or
mode, a link) is never loaded: it is generated again and replaced. Real processes, a private
XDG_CACHE_HOME each."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from dcml.simulation import native
from dcml_test_helpers import REPO, clean_env

pytestmark = [
    pytest.mark.skipif(not hasattr(os, "getuid"), reason="POSIX ownership and modes"),
    pytest.mark.skipif(native.unavailable() is not None, reason="no C compiler"),
]

#: Runs the CLI's main in this process, then says on the last line of stderr whether SymPy was imported.
CLI = """
import sys
from dcml.cli.main import main
try:
    status = main(sys.argv[1:])
except SystemExit as stop:
    status = stop.code
print(status, "SYMPY" if "sympy" in sys.modules else "NO-SYMPY", file=sys.stderr)
"""

#: `simulate()` from Python; prints the trajectory and whether SymPy was imported.
API = """
import json, sys
import dcml
from dcml.simulation import simulate
bart = dcml.load(sys.argv[1]).model("Bart")
x0 = {"x_front": 0.25, "y_front": 0.0, "phi_front": 0.0, "x_rear": -0.25, "y_rear": 0.0, "phi_rear": 0.0}
tr = simulate(bart, x0, {"left_f_s": 4, "right_f_s": 6, "left_r_s": 5, "right_r_s": "5 + sin(t)"}, 3.0, outputs=0.5)
print(json.dumps({"y": tr.y.tolist(), "u": tr.u.tolist(), "engine": tr.engine, "sympy": "sympy" in sys.modules}))
"""


def run(xdg: Path, code: str, *args: str) -> subprocess.CompletedProcess:
    env = clean_env(XDG_CACHE_HOME=str(xdg), PYTHONPATH=str(REPO / "server"))
    return subprocess.run(
        [sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, cwd=REPO, timeout=300
    )


def sympy_line(done: subprocess.CompletedProcess) -> str:
    assert "Traceback" not in done.stderr, done.stderr
    return done.stderr.strip().splitlines()[-1]


def test_a_second_dcml_simulate_imports_no_sympy_and_gives_the_same_run(tmp_path):
    xdg = tmp_path / "xdg"
    outputs = []
    for k in range(2):
        csv = tmp_path / f"run{k}.csv"
        argv = ["simulate", "--scenario", "examples/bart-s-curve.toml", "-o", str(csv), "--format", "json"]
        done = run(xdg, CLI, *argv)
        outputs.append((sympy_line(done), csv.read_bytes(), json.loads(done.stdout)))
    (cold, cold_csv, cold_summary), (warm, warm_csv, warm_summary) = outputs
    assert cold == "0 SYMPY"  # the first process generates the code
    assert warm == "0 NO-SYMPY"  # before: every process imported SymPy to generate the Python class and the C
    assert warm_csv == cold_csv
    for summary in (cold_summary, warm_summary):
        del summary["wall_time"], summary["written"]  # the integration's time, the file's name
    assert warm_summary == cold_summary


def test_a_second_simulate_call_imports_no_sympy_and_gives_the_same_run(tmp_path):
    xdg = tmp_path / "xdg"
    cold, warm = (json.loads(run(xdg, API, str(REPO / "examples" / "bart.dcml")).stdout) for _ in range(2))
    assert cold.pop("sympy") is True and warm.pop("sympy") is False
    assert warm == cold and warm["engine"] == "native"


def entries(xdg: Path) -> list[Path]:
    return sorted((xdg / "dcml" / "generated").iterdir())


PLANTED = "open({marker!r}, 'w').close()\n"


@pytest.mark.parametrize("tamper", ["mode", "owner", "link", "folder mode"])
def test_a_tampered_entry_is_refused_and_generated_again(tmp_path, tamper):
    if tamper == "owner" and os.getuid() != 0:
        pytest.skip("giving a file to another user takes root")
    xdg = tmp_path / "xdg"
    model = str(REPO / "examples" / "bart.dcml")
    cold = json.loads(run(xdg, API, model).stdout)
    found = [p for p in entries(xdg) if p.name.startswith("python-class-")]
    assert len(found) == 1 and (found[0].stat().st_mode & 0o777) == 0o600
    entry, marker = found[0], tmp_path / "pwned"
    planted = PLANTED.format(marker=str(marker)) + entry.read_text(encoding="utf-8")
    if tamper == "link":  # the entry swapped for a link to a file of the same text elsewhere
        elsewhere = tmp_path / "elsewhere.py"
        elsewhere.write_text(planted, encoding="utf-8")
        os.chmod(elsewhere, 0o600)
        entry.unlink()
        entry.symlink_to(elsewhere)
    else:
        entry.write_text(planted, encoding="utf-8")
        if tamper == "mode":
            os.chmod(entry, 0o622)
        elif tamper == "owner":
            os.chown(entry, 12345, 12345)
        else:
            os.chmod(entry.parent, 0o777)
    again = json.loads(run(xdg, API, model).stdout)
    assert not marker.exists()  # the planted code never ran
    assert again.pop("sympy") is True  # generated again
    cold.pop("sympy")
    assert again == cold
    if tamper == "folder mode":  # a folder others can write is not used at all (nothing written there)
        os.chmod(entry.parent, 0o700)
        assert PLANTED.split("(")[0] in entry.read_text(encoding="utf-8")
        return
    assert not entry.is_symlink() and entry.stat().st_uid == os.getuid()
    assert (entry.stat().st_mode & 0o777) == 0o600  # replaced by a good entry
    assert "pwned" not in entry.read_text(encoding="utf-8")
    assert json.loads(run(xdg, API, model).stdout)["sympy"] is False  # and that one is used next time


def test_a_changed_generator_is_a_new_entry(tmp_path):
    from dcml import generated_store

    assert generated_store.key("python-class", ("M", "text")) == generated_store.key("python-class", ("M", "text"))
    assert generated_store.key("python-class", ("M", "text")) != generated_store.key("python-class", ("M", "text2"))
    assert generated_store.key("python-class", ("M", "text")) != generated_store.key("casadi-class", ("M", "text"))
    probe = "from dcml import generated_store; print(generated_store.fingerprint())"
    first = run(tmp_path, probe).stdout
    source = REPO / "server" / "dcml" / "codegen" / "python.py"
    stat = source.stat()
    try:
        os.utime(source, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000_000))
        assert run(tmp_path, probe).stdout != first
    finally:
        os.utime(source, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert run(tmp_path, probe).stdout == first


def test_a_second_dcml_plan_imports_no_sympy(tmp_path):
    xdg = tmp_path / "xdg"
    argv = ["plan", "--scenario", "examples/bart-plan.toml", "--time", "3", "--format", "json"]
    cold, warm = (run(xdg, CLI, *argv) for _ in range(2))
    assert sympy_line(cold).endswith(" SYMPY")  # the first generates the classes (and the trajectory optimizer's)
    assert sympy_line(warm).split()[1] == "NO-SYMPY"  # before: SymPy for the Python and CasADi classes and the C
    assert sympy_line(warm).split()[0] == sympy_line(cold).split()[0]  # the same exit status
    assert json.loads(warm.stdout).keys() == json.loads(cold.stdout).keys()


@pytest.mark.parametrize("name", ["../native/../../evil", "0" * 32])
def test_a_stored_library_name_that_is_not_a_library_is_passed_over(tmp_path, name):
    xdg = tmp_path / "xdg"
    model = str(REPO / "examples" / "bart.dcml")
    cold = json.loads(run(xdg, API, model).stdout)
    (entry,) = [p for p in entries(xdg) if p.name.startswith("native-library-")]
    real = entry.read_text(encoding="utf-8")
    assert (xdg / "dcml" / "native" / f"dcml-{real}.so").is_file()
    entry.write_text(name, encoding="utf-8")  # a name outside the folder's pattern, or of no library there
    assert json.loads(run(xdg, API, model).stdout) == cold  # the C generated again (and SymPy imported)
    assert entry.read_text(encoding="utf-8") == real


def test_models_without_their_text_are_never_stored(tmp_path, monkeypatch):
    import dataclasses

    import dcml
    from dcml import numeric
    from dcml.simulation import simulate

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    source = "BEGIN M\nACTION : w;\nCONFIG : theta;\nd(theta) = {k} * w;\nEND;\n"
    one, two = (dataclasses.replace(dcml.analyze(source.format(k=k)).model("M"), text="") for k in (1, 2))
    for _ in range(2):  # a store keyed by the name alone would hand the second the first's code
        assert numeric.compile(one).f([0.0], [1.0]).tolist() == [1.0]
        assert numeric.compile(two).f([0.0], [1.0]).tolist() == [2.0]
        assert simulate(one, [0.0], {"w": 1.0}, 1.0, engine="native").final["theta"] == pytest.approx(1.0)
        assert simulate(two, [0.0], {"w": 1.0}, 1.0, engine="native").final["theta"] == pytest.approx(2.0)
    generated = tmp_path / "xdg" / "dcml" / "generated"
    assert not generated.exists() or not list(generated.iterdir())
