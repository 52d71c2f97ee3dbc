"""`dcml simulate` as a user runs it: a scenario or options (options win), the summary, the CSV,
exit statuses 0 / 1 / 2, nothing written on an error, the progress line on a terminal only, and a
core-only install naming the `sim` extra. Every shipped example scenario runs."""

from __future__ import annotations

import io
import json
import math
import os
import stat
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from dcml.cli import simulate as cli
from dcml.cli.main import main
from dcml.simulation import Trajectory

from .models import simulation_scenarios

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
DRIVE = EXAMPLES / "differential-drive.dcml"
BART_SCENARIO = EXAMPLES / "bart-s-curve.toml"
#: the drive's circle: v = r (u_l + u_r) / 2, omega = r (u_r - u_l) / L with the defaults L = 0.16, r = 0.033
V, OMEGA = 0.033 * (4 + 6) / 2, 0.033 * (6 - 4) / 0.16


def dcml(*args: str, cwd: Path | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "dcml.cli.main", "simulate", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
    )


CIRCLE = ["--x0", "x=0", "y=0", "theta=0", "-u", "u_l=4", "u_r=6", "--t", "2"]


# -- end to end -------------------------------------------------------------------------------
def test_a_scenario_gives_a_summary_and_a_csv(tmp_path):
    out = tmp_path / "bart.csv"
    result = dcml("--scenario", str(BART_SCENARIO), "-o", str(out))
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # no progress line on a non-terminal
    lines = result.stdout.splitlines()
    assert lines[0] == f"Bart ({EXAMPLES / 'bart.dcml'}): simulated to t = 12 s"
    text = result.stdout
    for part in ("  engine: ", "RK45, rtol 1e-08, atol 1e-10", "  steps: ", "evaluations of f"):
        assert part in text
    assert "  final configuration: x = " in text and "phi_rear = " in text
    # the time shown is the integration's alone (the native library's build is not in it)
    assert any(
        line.startswith("  integration time: ")
        and line.endswith(" (the run alone, without loading or building the model)")
        for line in lines
    )
    assert "  distance travelled: " in text and "(in the plane of x, y)" in text
    assert f"  wrote {out}" in lines
    header = out.read_text().splitlines()[0]
    assert (
        header == "t,x,y,theta,x_front,y_front,phi_front,x_rear,y_rear,phi_rear,left_f_s,right_f_s,left_r_s,right_r_s"
    )
    trajectory = Trajectory.from_csv(out, actions=["left_f_s", "right_f_s", "left_r_s", "right_r_s"])
    assert trajectory.t[0] == 0 and trajectory.t[-1] == pytest.approx(12)


def test_options_alone_reproduce_the_circle_and_json_says_it_all(tmp_path):
    result = dcml(str(DRIVE), *CIRCLE, "--dt", "0.5", "--format", "json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["model"] == "DifferentialDrive" and summary["engine"] in ("native", "scipy")
    assert summary["steps"] > 0 and summary["nfev"] > 0 and summary["wall_time"] >= 0
    radius, angle = V / OMEGA, OMEGA * 2
    final = summary["final"]
    assert final["x"] == pytest.approx(radius * math.sin(angle), abs=1e-7)
    assert final["y"] == pytest.approx(radius * (1 - math.cos(angle)), abs=1e-7)
    assert final["theta"] == pytest.approx(angle, abs=1e-7)
    # along the output points: four chords of the circle, each 2 R sin(omega dt / 2)
    assert summary["distance"] == pytest.approx(4 * 2 * radius * math.sin(OMEGA * 0.5 / 2), abs=1e-7)
    assert summary["outputs"] == 5 and summary["written"] == {}


def test_options_override_the_scenario(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        textwrap.dedent(
            f"""
            [model]
            file = "{DRIVE}"
            [initial]
            x = 5
            y = 0
            theta = 0
            [actions]
            u_l = 1
            u_r = 1
            [simulation]
            t_end = 100
            """
        )
    )
    result = dcml("--scenario", str(scenario), "--x0", "x=0", "-u", "u_r=6", "u_l=4", "--t", "2", "--format", "json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["t_end"] == 2
    assert summary["final"]["theta"] == pytest.approx(OMEGA * 2, abs=1e-7)
    assert summary["final"]["x"] == pytest.approx(V / OMEGA * math.sin(OMEGA * 2), abs=1e-7)


def test_an_action_given_as_an_expression_on_the_command_line():
    result = dcml(
        str(DRIVE), "--x0", "x=0", "y=0", "theta=0", "-u", "u_l=-1", "u_r=1 + cos(t)", "--t", "1", "--format", "json"
    )
    assert result.returncode == 0, result.stderr
    # d(theta) = r / L * (u_r - u_l) = r / L * (2 + cos t): theta(1) = r / L * (2 + sin 1)
    assert json.loads(result.stdout)["final"]["theta"] == pytest.approx(0.033 / 0.16 * (2 + math.sin(1)), abs=1e-7)


def test_no_dense_lands_a_step_on_each_output_from_the_option_or_the_scenario(tmp_path, capsys):
    """`--no-dense` (or `[simulation] dense = false`) steps exactly onto every output time: more
    evaluations of f than the interpolated outputs, the same circle; `--dense` wins over the file."""

    def summary(*args: str) -> dict:
        assert main(["simulate", *args, "--format", "json"]) == 0, capsys.readouterr().err
        return json.loads(capsys.readouterr().out)

    options = [str(DRIVE), *CIRCLE, "--dt", "0.05", "--engine", "scipy"]
    dense, landing = summary(*options), summary(*options, "--no-dense")
    assert landing["nfev"] > dense["nfev"] and landing["outputs"] == dense["outputs"] == 41
    for name in ("x", "y", "theta"):
        assert landing["final"][name] == pytest.approx(dense["final"][name], abs=1e-7)
    scenario = tmp_path / "s.toml"
    scenario.write_text(f'[model]\nfile = "{DRIVE}"\n[simulation]\nt_end = 2\ndense = false\n')
    from_file = summary("--scenario", str(scenario), *CIRCLE, "--dt", "0.05", "--engine", "scipy")
    assert from_file["nfev"] == landing["nfev"]
    overridden = summary("--scenario", str(scenario), *CIRCLE, "--dt", "0.05", "--engine", "scipy", "--dense")
    assert overridden["nfev"] == dense["nfev"]


@pytest.mark.parametrize("path", simulation_scenarios(), ids=lambda p: p.name)
def test_every_example_scenario_runs(path, tmp_path, capsys):
    assert main(["simulate", "--scenario", str(path), "-o", str(tmp_path / "out.csv")]) == 0, capsys.readouterr().err
    assert "simulated to t = " in capsys.readouterr().out
    assert (tmp_path / "out.csv").stat().st_size > 0


# -- exit statuses ------------------------------------------------------------------------------
def test_a_scenario_error_is_status_1_with_its_message(tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text(BART_SCENARIO.read_text().replace("[simulation]\nt_end = 12", "[simulation]\nt_end = -1"))
    (tmp_path / "bart.dcml").write_text((EXAMPLES / "bart.dcml").read_text())
    result = dcml("--scenario", str(scenario), "-o", str(tmp_path / "out.csv"))
    assert result.returncode == 1
    assert result.stderr == (
        f"dcml simulate: error: {scenario}: simulation.t_end: must be greater than 0, not -1; "
        "give the end time in s: t_end = 10\n"
    )
    assert not (tmp_path / "out.csv").exists()


def test_a_mistake_in_an_option_names_the_option():
    result = dcml(str(DRIVE), *CIRCLE, "-p", "LL=0.2")
    assert result.returncode == 1
    assert "dcml simulate: error: -p LL=0.2: unknown parameter `LL` of DifferentialDrive" in result.stderr
    assert "did you mean `L`?" in result.stderr
    missing = dcml(str(DRIVE), "--x0", "x=0", "y=0", "-u", "u_l=1", "u_r=1", "--t", "1")
    assert missing.returncode == 1
    assert "dcml simulate: error: --x0 theta: missing: the start value of every differential" in missing.stderr
    assert "(or --x0 theta=0)" in missing.stderr


def test_a_model_with_errors_is_status_1_with_its_diagnostics(tmp_path):
    model = tmp_path / "broken.dcml"
    model.write_text("BEGIN M\nACTION : u;\nCONFIG : x;\nd(x) = q;\nEND;\n")
    result = dcml(str(model), "--x0", "x=0", "-u", "u=1", "--t", "1")
    assert result.returncode == 1 and "DCML302" in result.stderr and "Traceback" not in result.stderr


def test_a_numerical_failure_is_status_1_and_writes_nothing(tmp_path):
    model = tmp_path / "blow.dcml"
    model.write_text("BEGIN Blow\nACTION : u;\nCONFIG : x;\nd(x) = x * x + u;\nEND;\n")  # x = 1 / (1 - t)
    out, picture = tmp_path / "out.csv", tmp_path / "new" / "out.png"
    result = dcml(str(model), "--x0", "x=1", "-u", "u=0", "--t", "2", "-o", str(out), "--plot", str(picture))
    assert result.returncode == 1, result.stdout
    assert result.stderr.startswith("dcml simulate: error: ") and "d(x)" in result.stderr
    assert len(result.stderr.splitlines()) == 1 and result.stdout == ""
    assert not out.exists() and not picture.parent.exists()  # not even the folder the plot would have made


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ([], "give the model FILE, or a --scenario that names one"),
        ([str(DRIVE), "--x0", "x0"], "--x0: `x0` is not NAME=VALUE (write e.g. --x0 x=0 y=0; FILE goes before"),
        ([str(DRIVE), *CIRCLE, "-p", "L=abc"], "-p L=abc: `abc` is not a number"),
        (["missing.dcml", *CIRCLE], "missing.dcml: no such file"),
        (["--scenario", "missing.toml"], "cannot read missing.toml: No such file or directory"),
        ([str(DRIVE), *CIRCLE, "--plot", "out.jpg"], "--plot out.jpg: a plot is written as .png or .svg"),
        ([str(DRIVE), *CIRCLE, "-o", f"{DRIVE}/out.csv"], f"cannot write {DRIVE}/out.csv: {DRIVE} is not a folder"),
        ([str(DRIVE), *CIRCLE, "-o", str(DRIVE)], "refusing to overwrite an input of this run with the csv output"),
    ],
)
def test_usage_and_io_errors_are_status_2(tmp_path, args, message):
    before = DRIVE.read_bytes()
    result = dcml(*args, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith("dcml simulate: error: ") and message in result.stderr
    assert len(result.stderr.splitlines()) == 1
    assert DRIVE.read_bytes() == before and list(tmp_path.iterdir()) == []


def test_an_unknown_method_is_a_usage_error():
    result = dcml(str(DRIVE), *CIRCLE, "--method", "euler")
    assert result.returncode == 2 and "invalid choice: 'euler'" in result.stderr


# -- outputs ------------------------------------------------------------------------------------
def test_an_existing_output_is_replaced_whole_and_keeps_its_mode(tmp_path, capsys):
    out = tmp_path / "out.csv"
    out.write_text("old\n" * 10000)
    out.chmod(0o640)
    assert main(["simulate", str(DRIVE), *CIRCLE, "--dt", "1", "-o", str(out)]) == 0
    assert out.read_text().splitlines()[0] == "t,x,y,theta,u_l,u_r" and len(out.read_text().splitlines()) == 4
    assert out.stat().st_mode & 0o777 == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]  # no temporary file left


@pytest.mark.skipif(os.geteuid() != 0, reason="making a device file needs root")
def test_a_device_is_written_into_never_replaced(tmp_path, capsys):
    """`-o /dev/null` renamed a regular file over /dev/null for a user who may write in /dev (root,
    a container): it must stay the device. Shown on a null device made in a private folder."""
    null = tmp_path / "null"
    os.mknod(null, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    assert main(["simulate", str(DRIVE), *CIRCLE, "--dt", "1", "-o", str(null), "--plot", str(tmp_path / "p.png")]) == 0
    assert stat.S_ISCHR(os.stat(null).st_mode) and os.stat(null).st_rdev == os.makedev(1, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null", "p.png"]  # no temporary beside it
    full = tmp_path / "full"
    os.mknod(full, 0o666 | stat.S_IFCHR, os.makedev(1, 7))
    assert main(["simulate", str(DRIVE), *CIRCLE, "--dt", "1", "-o", str(full)]) == 2
    assert f"cannot write {full}: No space left on device" in capsys.readouterr().err
    assert stat.S_ISCHR(os.stat(full).st_mode)


def test_missing_folders_of_the_outputs_are_made(tmp_path, monkeypatch, capsys):
    """`-o out/x.csv` refused with "no such folder" where `dcml generate -o out` makes it."""
    monkeypatch.chdir(tmp_path)
    args = ["simulate", str(DRIVE), *CIRCLE, "--dt", "1", "-o", "out/x.csv", "--plot", "out/plots/x.svg"]
    assert main(args) == 0, capsys.readouterr().err
    assert Path("out/x.csv").read_text().splitlines()[0] == "t,x,y,theta,u_l,u_r"
    assert Path("out/plots/x.svg").read_text().lstrip().startswith("<?xml")
    assert "  wrote out/x.csv" in capsys.readouterr().out


def test_a_named_pipe_is_written_into_and_one_nobody_reads_is_an_error(tmp_path, capsys):
    import threading

    pipe = tmp_path / "pipe.csv"
    os.mkfifo(pipe)
    assert main(["simulate", str(DRIVE), *CIRCLE, "--dt", "1", "-o", str(pipe)]) == 2  # no reader: at once
    assert f"cannot write {pipe}: No such device or address" in capsys.readouterr().err
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(pipe.read_bytes()))
    reader.start()
    import time

    deadline = time.monotonic() + 10
    status = 2
    while status == 2 and time.monotonic() < deadline:  # until the reader has opened its end
        status = main(["simulate", str(DRIVE), *CIRCLE, "--dt", "1", "-o", str(pipe)])
        time.sleep(0.05)
    reader.join(timeout=10)
    assert status == 0 and received[0].decode().splitlines()[0] == "t,x,y,theta,u_l,u_r"
    assert stat.S_ISFIFO(os.stat(pipe).st_mode)


# -- progress -----------------------------------------------------------------------------------
class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_shows_on_a_terminal_and_is_cleared(monkeypatch):
    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    monkeypatch.setattr(cli, "PROGRESS_AFTER", 0.0)
    with cli.Progress("simulating M to t = 5 s"):
        deadline = time.monotonic() + 30
        while "simulating M" not in terminal.getvalue() and time.monotonic() < deadline:
            time.sleep(0.02)
    shown = terminal.getvalue()
    assert "\r" in shown and "simulating M to t = 5 s: " in shown
    assert shown.endswith("\r\033[K")  # the line is cleared before the summary


def test_no_progress_off_a_terminal(monkeypatch):
    stream = io.StringIO()
    monkeypatch.setattr(sys, "stderr", stream)
    monkeypatch.setattr(cli, "PROGRESS_AFTER", 0.0)
    with cli.Progress("simulating"):
        time.sleep(0.3)
    assert stream.getvalue() == ""


# -- a core-only install --------------------------------------------------------------------------
NO_SIM = textwrap.dedent(
    """
    import sys

    class NoSim:
        '''Acts as if NumPy, SciPy and SymPy were not installed (a core-only install).'''

        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in ("numpy", "scipy", "sympy", "matplotlib"):
                raise ModuleNotFoundError(f"No module named {name!r}", name=name)
            return None

    sys.meta_path.insert(0, NoSim())
    """
)


def test_a_core_only_install_names_the_sim_extra(tmp_path):
    (tmp_path / "sitecustomize.py").write_text(NO_SIM)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    assert subprocess.run([sys.executable, "-c", "import numpy"], env=env, capture_output=True).returncode != 0
    result = dcml("--scenario", str(BART_SCENARIO), "-o", str(tmp_path / "out.csv"), env=env)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr
    assert "`sim` extra" in lines[0] and "pip install -e '.[sim]'" in lines[0]
    assert not (tmp_path / "out.csv").exists()
