"""One run as a worker does it, without Dask: the run's values over the scenario, a bad drawn value
named where the sweep file draws it (the row's error, not an exception), an action given holding
throughout, and nothing of a workspace left on `sys.path`."""

from __future__ import annotations

import os
import sys

from dcml.sweep import sweep_file, tasks

from .helpers import folder


def sweep_at(tmp_path, text: str) -> sweep_file.Sweep:
    folder(tmp_path, sweep=text)
    return sweep_file.read(tmp_path / "sweep.toml", tuple(tasks.JOBS))


HEAD = '[sweep]\njob = "simulate"\nscenario = "s-curve.toml"\n'


def test_a_drawn_value_outside_the_limits_is_the_rows_error_naming_the_draw(tmp_path):
    sweep = sweep_at(tmp_path, HEAD + '[sample]\ncount = 3\n"params.tt_wheel_radius" = { uniform = [0.6, 0.7] }\n')
    run = sweep.runs()[1]
    row = tasks.run_task("simulate", run, sweep.problems[0])
    value = run.values["params.tt_wheel_radius"]
    assert row["error"].startswith(f'{sweep.source}: sample."params.tt_wheel_radius" (draw 1: {value!r}):')
    assert "outside the limits [0.01, 0.5]" in row["error"]
    assert row["key"] == run.key and "final.x" not in row


def test_the_runs_values_go_over_the_scenario(tmp_path):
    sweep = sweep_at(tmp_path, HEAD + '[grid]\n"actions.left_f_s" = [5]\n"simulation.t_end" = [2]\n')
    (run,) = sweep.runs()
    scenario, model = tasks.scenario_and_model(run, sweep.problems[0])
    assert scenario.t_end == 2 and scenario.actions["left_f_s"] == 5
    assert all("left_f_s" not in s.values for s in scenario.schedule)  # held throughout, as -u does
    assert model.name == "Bart"
    row = tasks.run_task("simulate", run, sweep.problems[0])
    assert row["error"] is None and row["t_end"] == 2


def test_the_same_sweep_gives_the_same_runs_and_keys(tmp_path):
    text = HEAD + '[sample]\ncount = 4\nseed = 9\n"initial.phi_rear" = { normal = [0, 0.1] }\n'
    first = [(r.key, r.values) for r in sweep_at(tmp_path, text).runs()]
    assert first == [(r.key, r.values) for r in sweep_at(tmp_path, text).runs()]
    assert len({key for key, _ in first}) == 4


def test_a_foreign_workers_workspace_leaves_sys_path(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", ["", str(tmp_path), "relative", *sys.path])
    tasks._isolate.__wrapped__()
    assert "" not in sys.path and str(tmp_path) not in sys.path and "relative" not in sys.path
    assert all(os.path.isabs(p) for p in sys.path)
