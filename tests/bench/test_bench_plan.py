"""The planning benchmark (bench/bench_plan.py) stays runnable and says what it measured: one cheap
run end to end (one problem, one seed, 2 s) writes one JSON line of the run's figures and a summary;
every problem starts and ends clear (bound by today's planner in --discs mode, and by the boxes'
geometry in full mode); the summary counts a plan that fails the check as a failure."""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from planning.helpers import require_ompl  # tests/ is on sys.path (pytest: the first folder without __init__.py)

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "bench"
FIELDS = {
    "problem": str,
    "planner": str,
    "seed": int,
    "mode": str,
    "budget": float,
    "solved": bool,
    "exact": bool,
    "verified": bool,
    "time": float,
    "first_time": float,
    "duration": float,
    "cost": float,
    "propagations": int,
}


@pytest.fixture
def bench(monkeypatch):
    """The benchmark's modules, imported as its script imports them (bench/ first on sys.path)."""
    monkeypatch.syspath_prepend(str(BENCH))
    import plan_runs
    import problems

    return problems, plan_runs


def test_one_run_writes_its_figures_as_a_json_line_and_a_summary(tmp_path):
    require_ompl()
    out = tmp_path / "runs.jsonl"
    options = ["--discs", "--problems", "unicycle-kink", "--planners", "rrt", "--seeds", "1", "--time", "2"]
    done = subprocess.run(
        [sys.executable, str(BENCH / "bench_plan.py"), *options, "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    lines = out.read_text(encoding="utf-8").splitlines()
    assert len(lines) == 1
    run = json.loads(lines[0])
    for name, kind in FIELDS.items():
        assert isinstance(run[name], kind) or (kind is float and isinstance(run[name], int)), (name, run[name])
    where = (run["problem"], run["planner"], run["seed"], run["mode"], run["budget"])
    assert where == ("unicycle-kink", "rrt", 1, "discs", 2)
    assert run["solved"] == (run["exact"] and run["verified"])
    assert run["propagations"] > 0 and run["time"] > 0 and run["first_time"] > 0
    if run["phases"] is None:  # no anytime pipeline: the first solution is the plan
        assert run["first_time"] == run["time"]
    assert run["cost"] == run["duration"] if run["cost_source"] == "duration" else run["cost"] > 0
    table, *more = done.stdout.split("\n\n")  # the runs' table, then the phases' (of solved runs with phases)
    rows = [line for line in table.splitlines() if line.startswith("| unicycle-kink | rrt |")]
    assert len(rows) == 1 and f"| {int(run['solved'])}/1 |" in rows[0], done.stdout
    if run["solved"] and run["phases"]:
        assert more and "| unicycle-kink | rrt |" in more[0], done.stdout


def test_every_problem_starts_and_ends_clear_in_both_modes(tmp_path, bench):
    """Discs mode: today's binder reads each scenario (the start valid, the goal clear of every
    obstacle by the discs' radius). Full mode, which main cannot read yet: no box of the start or the
    goal leaves the workspace or overlaps an obstacle — and that check finds a box moved onto a wall."""
    from dcml.jobs.plan import load
    from dcml.scenario.plan_binding import bind_plan

    problems, _ = bench
    for name, path in problems.write(tmp_path / "discs", "discs").items():
        scenario, model = load(path)
        assert bind_plan(scenario, model).start, name
    problems.write(tmp_path / "full", "full")
    for name, problem in problems.problems().items():
        if problem.robot is not None:
            assert problems.clashes(problem) == [], name
    moved = problems.problems()["unicycle-bug_trap"]
    space = moved.workspace
    wall = problems.Problem(moved.name, moved.robot, type(space)(**{**space.__dict__, "start": (4.4, 2.5)}), 1, 1)
    assert problems.clashes(wall) == ["unicycle-bug_trap: the start's body 0 overlaps the box (4.4, 1.1, 4.6, 3.9)"]


def test_the_full_mode_writes_the_contracts_keys(tmp_path, bench):
    problems, _ = bench
    paths = problems.write(tmp_path, "full")
    second = tomllib.loads(paths["unicycle2-parking"].read_text(encoding="utf-8"))["plan"]
    assert second["goal"]["v"] == {"value": 0, "tolerance": 0.05} and second["goal"]["w"]["value"] == 0
    assert second["bodies"] == [{"box": [-0.25, -0.125, 0.25, 0.125], "x": "x", "y": "y", "heading": "theta"}]
    assert "robot_points" not in second and len(second["workspace"]) == 4
    trailer = tomllib.loads(paths["trailer-kink"].read_text(encoding="utf-8"))["plan"]
    assert [b["heading"] for b in trailer["bodies"]] == ["theta", "theta1"]
    assert trailer["bodies"][1]["x"] == "x - L1 * cos(theta1)"
    assert trailer["constraints"][0]["max"] == 1
    discs = tomllib.loads(problems.write(tmp_path / "d", "discs")["trailer-kink"].read_text(encoding="utf-8"))
    assert "bodies" not in discs["plan"] and len(discs["plan"]["robot_points"]) == 4


def test_the_summary_counts_a_plan_failing_the_check_as_a_failure(bench):
    _, plan_runs = bench
    base = {"problem": "bart", "planner": "rrt", "duration": 10.0, "first_time": 1.0}
    records = [
        {**base, "seed": 1, "solved": True, "cost": 10.0},
        {**base, "seed": 2, "solved": True, "cost": 20.0, "first_time": 3.0},
        {**base, "seed": 3, "solved": False, "exact": True, "verified": False, "cost": 5.0},  # fails the check
    ]
    row = next(plan_runs.rows(records))
    assert (row["solved"], row["runs"], row["first_time"], row["cost"], row["best"]) == (2, 3, 2.0, 15.0, 10.0)
    assert row["ratio"] == 1.5 and row["duration_ratio"] == pytest.approx(10 / 5.6)
    referenced = next(
        plan_runs.rows(records, {"bart": 5.0}, plan_runs.median_costs([{**base, "solved": True, "cost": 30.0}]))
    )
    assert referenced["ratio"] == 3.0 and referenced["gain"] == 2.25  # median of 30 / 10 and 30 / 20
    assert "| bart | rrt | 2/3 | 2 | 15 | 10 | 1.50× | 1.79× |" in plan_runs.summary(records)


def test_the_summary_gives_each_phases_median_cost_and_how_often_it_helped(bench):
    _, plan_runs = bench

    def run(seed, costs, solved=True):
        phases = [{"name": n, "cost": c, "verified": solved} for n, c in zip(plan_runs.PHASES, costs, strict=True)]
        return {"problem": "bart", "planner": "sst", "seed": seed, "solved": solved, "cost": costs[-1],
                "duration": costs[-1], "first_time": 1.0, "phases": phases}  # fmt: skip

    records = [run(1, (40.0, 30.0, 10.0)), run(2, (50.0, 50.0, 20.0)), run(3, (60.0, 40.0, 40.0))]
    records.append(run(4, (9.0, 9.0, 9.0), solved=False))  # not counted
    (row,) = plan_runs.phase_rows(records)
    assert (row["solved"], row["planner_cost"], row["shortcut_cost"], row["optimize_cost"]) == (3, 50.0, 40.0, 20.0)
    assert (row["shortcut_helped"], row["optimize_helped"]) == (2, 2)
    assert "| bart | sst | 50 | 40 | 20 | 2/3 / 2/3 |" in plan_runs.summary(records)
