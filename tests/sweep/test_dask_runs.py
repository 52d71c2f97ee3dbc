"""Sweeps on Dask for real: a local cluster of 2 worker processes, and `dask scheduler` with 2 `dask
worker` processes on 127.0.0.1, give the same table; a worker killed mid-sweep and a killed `dcml
sweep` lose no run and write none twice; the local workers run isolated from the workspace."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pytest

pytest.importorskip("distributed")

import dcml.sweep

from .helpers import BIN, SLOW, DaskCluster, count_rows, folder, kill, rows, run_dcml, wait_for

#: Columns that differ from one run of a sweep to another: where and how long.
TIMES = {"worker", "task_time", "wall_time"}


def figures(table) -> dict[str, dict[str, str]]:
    return {r["key"]: {k: v for k, v in r.items() if k not in TIMES} for r in rows(table)}


def test_a_local_cluster_and_dask_processes_give_the_same_table(tmp_path, capsys):
    folder(tmp_path)
    local = dcml.sweep.run(tmp_path / "sweep.toml", output=tmp_path / "local.csv", workers=2, progress=True)
    assert "12/12" in capsys.readouterr().err  # the progress bar (on a terminal by default)
    assert (local.runs, local.ran, local.done_before, local.errors, local.workers) == (12, 12, 0, 0, 2)
    table = rows(tmp_path / "local.csv")
    assert len(table) == 12 and len({r["key"] for r in table}) == 12
    assert len({r["worker"] for r in table}) == 2  # both worker processes ran some
    assert {r["params.tt_wheel_radius"] for r in table} == {"0.097", "0.1", "0.103"}
    assert all(float(r["final.x_front"]) > 3 for r in table)
    cluster = DaskCluster(tmp_path)
    try:
        remote = run_dcml(
            "sweep",
            str(tmp_path / "sweep.toml"),
            "-o",
            str(tmp_path / "remote.csv"),
            "--scheduler",
            cluster.address,
            "--chunk",
            "5",
        )
    finally:
        cluster.close()
    assert remote.returncode == 0, remote.stderr
    assert remote.stderr == ""  # not a terminal: no progress bar (and no Dask log)
    assert f"12 run now on {cluster.address}" in remote.stdout
    assert figures(tmp_path / "remote.csv") == figures(tmp_path / "local.csv")  # 5 runs a task there: the same
    again = dcml.sweep.run(tmp_path / "sweep.toml", output=tmp_path / "local.csv", workers=2, progress=False)
    assert (again.ran, again.done_before) == (0, 12)  # every run is in the table: none runs again
    assert count_rows(tmp_path / "local.csv") == 12


@pytest.mark.slow
def test_a_worker_killed_mid_sweep_loses_nothing(tmp_path):
    folder(tmp_path, simulation=SLOW, sweep=_slow_sweep(16))
    table = tmp_path / "out.csv"
    cluster = DaskCluster(tmp_path)
    try:
        sweep = subprocess.Popen(
            [
                str(BIN / "dcml"),
                "sweep",
                str(tmp_path / "sweep.toml"),
                "-o",
                str(table),
                "--scheduler",
                cluster.address,
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        wait_for(lambda: count_rows(table) >= 2, what="the first rows")
        kill(cluster.workers[0])
        at_kill = count_rows(table)
        _out, err = sweep.communicate(timeout=600)
    finally:
        cluster.close()
    assert sweep.returncode == 0, err
    assert at_kill < 16, "the worker was killed mid-sweep"
    keys = [r["key"] for r in rows(table)]
    assert len(keys) == 16 and len(set(keys)) == 16, "every run exactly once"
    assert all(r["error"] == "" for r in rows(table))


def _slow_sweep(runs: int) -> str:
    return f"""\
[sweep]
job = "simulate"
scenario = "s-curve.toml"

[sample]
count = {runs}
"initial.phi_rear" = {{ uniform = [-0.02, 0.02] }}
"""


@pytest.mark.slow
def test_a_killed_dcml_sweep_resumes_from_its_table(tmp_path):
    psutil = pytest.importorskip("psutil")
    folder(tmp_path, simulation=SLOW, sweep=_slow_sweep(12))
    table = tmp_path / "out.csv"
    command = [str(BIN / "dcml"), "sweep", str(tmp_path / "sweep.toml"), "-o", str(table), "--workers", "2"]
    sweep = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    wait_for(lambda: count_rows(table) >= 3, what="the first rows")
    children = psutil.Process(sweep.pid).children(recursive=True)
    sweep.send_signal(signal.SIGKILL)
    sweep.communicate(timeout=60)
    before = count_rows(table)
    assert 3 <= before < 12
    wait_for(
        lambda: not any(c.is_running() and c.status() != psutil.STATUS_ZOMBIE for c in children),
        60,
        "the workers to end",
    )
    again = run_dcml("sweep", str(tmp_path / "sweep.toml"), "-o", str(table), "--workers", "2", "--format", "json")
    assert again.returncode == 0, again.stderr
    outcome = json.loads(again.stdout)
    assert outcome["done_before"] == before and outcome["ran"] == 12 - before
    keys = [r["key"] for r in rows(table)]
    assert len(keys) == 12 and len(set(keys)) == 12


def test_the_local_workers_run_isolated_from_the_workspace(tmp_path, monkeypatch):
    from dcml.sweep.cluster import local_cluster
    from distributed import Client

    workspace = tmp_path / "workspace"
    workspace.mkdir()
    monkeypatch.chdir(workspace)
    monkeypatch.syspath_prepend(str(workspace))  # as `python -m` puts the current folder first
    with local_cluster(1) as cluster, Client(cluster, set_as_default=False) as client:
        client.wait_for_workers(1, timeout=120)
        path, cwd, isolated = client.submit(_where).result(timeout=60)
    assert str(workspace) not in path and "" not in path
    assert os.path.realpath(cwd) != os.path.realpath(workspace)
    assert isolated == 1
    assert sys.path[0] == str(workspace)  # (ours is as it was)


def _where() -> tuple[list[str], str, int]:
    return list(sys.path), os.getcwd(), sys.flags.isolated


@pytest.mark.slow
def test_ctrl_c_stops_a_sweep_in_one_line_and_keeps_its_rows(tmp_path):
    folder(tmp_path, simulation=SLOW, sweep=_slow_sweep(12))
    table = tmp_path / "out.csv"
    command = [str(BIN / "dcml"), "sweep", str(tmp_path / "sweep.toml"), "-o", str(table), "--workers", "2"]
    sweep = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: count_rows(table) >= 2, what="the first rows")
    sweep.send_signal(signal.SIGINT)
    out, err = sweep.communicate(timeout=120)
    assert sweep.returncode == 130 and err == "dcml sweep: interrupted\n" and out == ""
    kept = rows(table)
    assert 2 <= len(kept) < 12 and all(r["error"] == "" for r in kept)
