"""The MPC example (examples/mpc/park.py): IPOPT parks the differential drive and BART at their
goals within tolerance, inside the models' action limits, and dcml.simulation re-simulating the
optimal piecewise-constant actions reproduces the optimizer's trajectory. Solve sizes are modest."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("casadi", reason="the mpc extra (casadi) is not installed")
pytest.importorskip("scipy", reason="the sim extra is not installed")

SCRIPT = Path(__file__).resolve().parents[1] / "examples" / "mpc" / "park.py"


@pytest.fixture(scope="module")
def park():
    spec = importlib.util.spec_from_file_location("dcml_example_park", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(("task", "intervals"), [("differential-drive", 20), ("bart", 12)])
def test_parking_reaches_the_goal_within_the_limits(park, task, intervals):
    result = park.solve(park.TASKS[task], intervals=intervals)
    assert result.success, result.status
    assert len(result.actions) == intervals and len(result.states) == intervals + 1
    assert result.goal_error() < 1e-6
    assert result.goal_error(result.simulated) < 1e-4
    assert result.resimulation_error() < 1e-4
    # every action inside the model's limits, exactly (dcml.simulation refuses 6.70000006 for 6.7)
    assert result.limit_use() <= 1
    start = [result.task.start.get(c) for c in result.config_names]
    for got, want in zip(result.states[0], start, strict=True):
        assert want is None or abs(got - want) < 1e-9


def test_the_short_differential_drive_manoeuvre_uses_its_limits(park):
    """4 s is too short to park without full wheel speed: the limit binds (so it is imposed)."""
    result = park.solve(park.TASKS["differential-drive"], intervals=20)
    assert result.limit_use() > 0.99


def test_the_script_plots_and_reports(tmp_path):
    out = tmp_path / "park.png"
    args = [sys.executable, str(SCRIPT), "--model", "differential-drive", "--intervals", "16", "--plot", str(out)]
    run = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert "Solve_Succeeded" in run.stdout and "max |u|/limit" in run.stdout
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    bad = subprocess.run([*args[:2], "--intervals", "0"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--intervals" in bad.stderr
