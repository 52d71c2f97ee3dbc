"""A bad sweep file gives one clear line naming the place and the fix (exit 1), before any run and
before any table is written; no traceback."""

from __future__ import annotations

import pytest
from dcml.cli.main import main

from .helpers import SWEEP, folder

CASES = [
    ('job = "simulate"', 'job = "simulat"', 'sweep.toml: sweep.job: unknown job "simulat"; give the job of every run'),
    ('scenario = "s-curve.toml"', 'scenario = "s-curv.toml"', "sweep.toml: sweep.scenario: no such file"),
    ("[0.097, 0.1, 0.103]", "[0.097, 0.1, 5]", 'sweep.toml: grid."params.tt_wheel_radius"[2] = 5:'),
    ('"params.tt_wheel_radius"', '"params.tt_wheel_radiuss"', 'grid."params.tt_wheel_radiuss"[0] = 0.097:'),
    ('"params.tt_wheel_radius"', '"param.tt_wheel_radius"', 'grid."param.tt_wheel_radius": no table [param]'),
    ('"params.tt_wheel_radius"', '"model.file"', 'grid."model.file": the model file is the problem\'s'),
    ("normal = [0.0, 0.02]", "normal = [0.0, -0.02]", 'sample."initial.phi_rear": a negative standard deviation'),
    ("normal = [0.0, 0.02]", "normall = [0.0, 0.02]", 'sample."initial.phi_rear": must name one distribution'),
    ("count = 4", "count = 0", "sample.count: must be a whole number from 1 to"),
    ("[sweep]", "[swep]", "sweep.toml: swep: unknown table"),
    ("[sweep]", "[sweep", "sweep.toml: not valid TOML"),
]


@pytest.mark.parametrize(("old", "new", "expected"), CASES)
def test_a_bad_sweep_file_is_one_line_naming_its_place(tmp_path, capsys, old, new, expected):
    assert old in SWEEP
    folder(tmp_path, sweep=SWEEP.replace(old, new, 1))
    status = main(["sweep", str(tmp_path / "sweep.toml"), "-o", str(tmp_path / "out.csv")])
    err = capsys.readouterr().err
    assert status == 1
    assert err.startswith("dcml sweep: error: ") and err.count("\n") == 1, err
    assert expected in err
    assert "Traceback" not in err
    assert not (tmp_path / "out.csv").exists()


def test_a_value_outside_the_models_limits_names_the_grid_value(tmp_path, capsys):
    folder(tmp_path, sweep=SWEEP.replace("[0.097, 0.1, 0.103]", "[0.1, 0.6]"))
    assert main(["sweep", str(tmp_path / "sweep.toml")]) == 1
    err = capsys.readouterr().err
    assert 'grid."params.tt_wheel_radius"[1] = 0.6' in err and "0.5" in err, err


def test_a_plan_value_is_checked_by_the_plan_tables_reader(tmp_path, capsys):
    from .helpers import plan_folder

    sweep = '[sweep]\njob = "plan"\nscenario = "room.toml"\n[grid]\n"plan.planner" = ["rrt", "rtt"]\n'
    plan_folder(tmp_path, sweep)
    assert main(["sweep", str(tmp_path / "sweep.toml")]) == 1
    err = capsys.readouterr().err
    assert err.startswith("dcml sweep: error: ") and 'grid."plan.planner"[1] = "rtt": unknown value `rtt`' in err, err
    assert not (tmp_path / "sweep.csv").exists()


def test_an_output_named_by_the_file_stays_in_its_folder(tmp_path, capsys):
    folder(tmp_path, sweep=SWEEP.replace("[sweep]\n", '[sweep]\noutput = "../elsewhere.csv"\n'))
    assert main(["sweep", str(tmp_path / "sweep.toml")]) == 1
    assert "sweep.output: must be a file name inside the sweep file's folder" in capsys.readouterr().err


def test_an_input_is_never_the_table(tmp_path, capsys):
    folder(tmp_path)
    assert main(["sweep", str(tmp_path / "sweep.toml"), "-o", str(tmp_path / "s-curve.toml")]) == 1
    assert "refusing to overwrite an input of this sweep" in capsys.readouterr().err


def test_without_dask_the_sweep_extra_is_named(tmp_path, capsys, monkeypatch):
    import dcml.jobs.needs as needs

    real = needs.first_missing
    monkeypatch.setattr(needs, "first_missing", lambda names: "dask" if "dask" in names else real(names))
    folder(tmp_path)
    assert main(["sweep", str(tmp_path / "sweep.toml")]) == 2
    err = capsys.readouterr().err
    assert (
        "dcml sweep needs the `sweep` extra" in err
        and "pip install -e '.[sweep]'" in err
        and "(dask is missing)" in err
    )
    assert err.count("\n") == 1 and not (tmp_path / "sweep.csv").exists()
