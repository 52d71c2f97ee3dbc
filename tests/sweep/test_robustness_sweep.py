"""The sweep's `robustness` job: a tracking law's Monte Carlo per run (`dcml track` with an
`[uncertainty]` table), on a local cluster of 2 worker processes; its figures are the study's
(success shares and tracking errors, open loop and closed loop), and a bad uncertainty value in the
grid is named before any run."""

from __future__ import annotations

import shutil

import pytest

pytest.importorskip("distributed")

import dcml.sweep
from control.straight_line import LINE_SCENARIO  # tests/ is on sys.path (pytest: the first folder without __init__.py)
from dcml.cli.main import main
from dcml.sweep.tasks import JOBS

from .helpers import EXAMPLES, rows

#: The differential drive's 2 m line (tests/control/straight_line.py) with ±3 % wheel radius and 0.02 rad of
#: heading at the start (the open loop misses in about half the runs, the LQR in none).
LINE = (
    LINE_SCENARIO
    + """\
[uncertainty]
runs = 100
[uncertainty.params]
r = { uniform = [0.97, 1.03], relative = true }
[uncertainty.initial]
theta = { normal = 0.02 }
"""
)
SWEEP = """\
[sweep]
job = "robustness"
scenario = "line.toml"

[grid]
"uncertainty.seed" = [1, 2, 3]
"track.engine" = ["numpy", "native"]
"""


def line_folder(tmp, sweep: str = SWEEP):
    shutil.copy(EXAMPLES / "differential-drive.dcml", tmp / "differential-drive.dcml")
    (tmp / "line.toml").write_text(LINE, encoding="utf-8")
    (tmp / "sweep.toml").write_text(sweep, encoding="utf-8")
    return tmp


def test_a_robustness_sweep_on_two_local_workers_gives_each_study_s_figures(tmp_path):
    from dcml.simulation import native

    sweep = SWEEP if native.unavailable() is None else SWEEP.replace(', "native"', "")
    line_folder(tmp_path, sweep)
    outcome = dcml.sweep.run(tmp_path / "sweep.toml", output=tmp_path / "out.csv", workers=2, chunk=2)
    table = rows(tmp_path / "out.csv")
    assert (outcome.errors, len(table)) == (0, outcome.runs), table[0]["error"]
    for row in table:
        assert row["runs"] == "100" and row["reference"] == "schedule"
        assert float(row["closed.success_share"]) == 1.0
        assert float(row["open.success_share"]) < 0.8 and "missed the goal region" in row["open.failures"]
        assert float(row["closed.final_error.p95"]) < 0.2 * float(row["open.final_error.p95"])
        assert row["engine"] == row["track.engine"]
    by_draw: dict[str, set[str]] = {}
    for row in table:  # the same draws on either engine, other draws for another seed
        by_draw.setdefault(row["uncertainty.seed"], set()).add(f"{float(row['open.success_share']):.6f}")
    assert all(len(shares) == 1 for shares in by_draw.values())
    assert len({next(iter(s)) for s in by_draw.values()}) > 1
    assert list(table[0])[-len(JOBS["robustness"].columns([])) :] == JOBS["robustness"].columns([])


def test_a_bad_uncertainty_value_in_the_grid_is_named_before_any_run(tmp_path, capsys):
    line_folder(tmp_path, SWEEP.replace('"track.engine" = ["numpy", "native"]', '"uncertainty.noise.u_x" = [0.1]'))
    assert main(["sweep", str(tmp_path / "sweep.toml"), "-o", str(tmp_path / "out.csv")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("dcml sweep: error: ") and err.count("\n") == 1, err
    assert "uncertainty.noise.u_x" in err and "Traceback" not in err
    assert not (tmp_path / "out.csv").exists()
