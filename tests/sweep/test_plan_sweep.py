"""A plan sweep: a row per run with the planner's figures, and OMPL's benchmark log per problem, read
by OMPL's own `ompl_benchmark_statistics` into its database (the script the `ompl` wheel ships)."""

from __future__ import annotations

import sqlite3
import subprocess

import pytest

pytest.importorskip("distributed")
pytest.importorskip("ompl")

import dcml.sweep

from .helpers import BIN, plan_folder, rows

SWEEP = """\
[sweep]
job = "plan"
problems = ["room.toml", "back.toml"]
name = "across the room"

[grid]
"plan.planner" = ["rrt", "kpiece"]
"plan.seed" = [1, 2]
"""


def test_a_plan_sweep_writes_rows_and_an_ompl_log_that_ompls_script_reads(tmp_path):
    plan_folder(tmp_path, SWEEP)
    back = (tmp_path / "room.toml").read_text().replace("x = 2.7\ny = 1.7", "x = 0.5\ny = 1.7")
    assert back != (tmp_path / "room.toml").read_text()
    (tmp_path / "back.toml").write_text(back)  # a second problem: another goal
    outcome = dcml.sweep.run(tmp_path / "sweep.toml", output=tmp_path / "plans.csv", workers=2, progress=False)
    assert (outcome.runs, outcome.ran, outcome.errors) == (8, 8, 0)
    both = rows(tmp_path / "plans.csv")
    assert sorted({r["problem"] for r in both}) == ["back", "room"]
    assert outcome.logs == [tmp_path / "plans.room.log", tmp_path / "plans.back.log"]
    assert "Experiment across_the_room-back" in outcome.logs[1].read_text()
    table = [r for r in both if r["problem"] == "room"]
    assert sorted((r["plan.planner"], r["seed"]) for r in table) == [
        ("kpiece", "1"),
        ("kpiece", "2"),
        ("rrt", "1"),
        ("rrt", "2"),
    ]
    assert all(int(r["propagations"]) > 0 and r["check_passed"] in ("True", "False") for r in table)
    log = tmp_path / "plans.room.log"
    script = BIN / "ompl_benchmark_statistics"
    if not script.exists():
        pytest.skip("this OMPL install ships no ompl_benchmark_statistics")
    database = tmp_path / "plans.db"
    done = subprocess.run([str(script), str(log), "-d", str(database)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    with sqlite3.connect(database) as db:
        ((name, runcount, timelimit),) = db.execute("SELECT name, runcount, timelimit FROM experiments").fetchall()
        planners = dict(db.execute("SELECT id, name FROM plannerConfigs").fetchall())
        runs = db.execute("SELECT plannerid, time, solved, graph_states, status, seed FROM runs").fetchall()
    assert name == "across_the_room-room" and runcount == 2 and timelimit == 1.0
    assert sorted(planners.values()) == ["control_kpiece", "control_rrt"]
    assert len(runs) == 4
    by_planner = {(planners[p], seed): (time, solved, states) for p, time, solved, states, _, seed in runs}
    for r in table:
        time, solved, states = by_planner[(f"control_{r['plan.planner']}", int(r["seed"]))]
        assert time == pytest.approx(float(r["time"])) and solved == (r["solved"] == "True")
        assert states == int(r["tree_size"])
