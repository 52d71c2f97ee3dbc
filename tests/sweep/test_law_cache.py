"""A worker keeps the tracking laws it made (`dcml.sweep.law_cache`): a robustness run whose scenario
differs from an earlier one only in its [uncertainty] table takes that run's law, one that changes
what the law is made of makes its own, and a plan without a seed is never kept. Runs as a worker does
them (`tasks.run_task`), without Dask."""

from __future__ import annotations

import pytest

pytest.importorskip("scipy")

from dcml.sweep import law_cache, sweep_file, tasks

from .test_robustness_sweep import line_folder

SWEEP = """\
[sweep]
job = "robustness"
scenario = "line.toml"

[grid]
"uncertainty.seed" = [1, 2]
"uncertainty.runs" = [20]
"track.offset.y" = [0.0, 0.01]
"""


@pytest.fixture
def counted(monkeypatch):
    """law_cache, emptied, with the track job counted where the cache calls it."""
    from dcml.jobs import track as track_job

    law_cache.clear()
    made: list[str] = []
    real = track_job.track

    def track(scenario, model, **options):
        made.append(scenario.source)
        return real(scenario, model, **options)

    monkeypatch.setattr(track_job, "track", track)
    yield made
    law_cache.clear()


def test_a_second_run_with_the_same_law_inputs_does_not_make_the_law_again(tmp_path, counted):
    line_folder(tmp_path, SWEEP)
    sweep = sweep_file.read(tmp_path / "sweep.toml", tuple(tasks.JOBS))
    runs = sweep.runs()
    by_values = {(r.values["uncertainty.seed"], r.values["track.offset.y"]): r for r in runs}
    builds = law_cache.builds
    rows = {}
    for values in ((1, 0.0), (2, 0.0), (1, 0.01), (2, 0.01), (1, 0.0)):
        rows[values] = tasks.run_task("robustness", by_values[values], sweep.problems[0])
        assert rows[values]["error"] is None, rows[values]["error"]
    # one law per track offset: the other seed's run, and the first run again, take the kept one
    assert len(counted) == 2 and law_cache.builds - builds == 2
    assert rows[1, 0.0]["runs"] == 20 and rows[1, 0.0]["seed"] == 1 and rows[2, 0.0]["seed"] == 2
    assert rows[1, 0.0]["open.success_share"] != rows[2, 0.0]["open.success_share"]  # other draws, one law
    assert rows[1, 0.0]["tracked_final"] == rows[2, 0.0]["tracked_final"]
    assert rows[1, 0.0]["tracked_final"] != rows[1, 0.01]["tracked_final"]  # another offset: its own law


def test_a_kept_law_gives_the_row_a_law_made_again_gives(tmp_path, counted):
    line_folder(tmp_path, SWEEP)
    sweep = sweep_file.read(tmp_path / "sweep.toml", tuple(tasks.JOBS))
    first, second = (r for r in sweep.runs() if r.values["track.offset.y"] == 0.0)
    kept = (
        tasks.run_task("robustness", first, sweep.problems[0]),
        tasks.run_task("robustness", second, sweep.problems[0]),
    )
    law_cache.clear()
    fresh = tasks.run_task("robustness", second, sweep.problems[0])
    assert len(counted) == 2
    ignore = {"worker", "task_time", "open.seconds", "closed.seconds"}
    assert {k: v for k, v in kept[1].items() if k not in ignore} == {k: v for k, v in fresh.items() if k not in ignore}


def test_a_plan_without_a_seed_is_planned_again_by_each_run():
    """The key of the seeded BART plan's law, that of other uncertainty draws, another seed's, and none
    without a seed (such a plan cannot be repeated)."""
    import dataclasses

    from dcml import scenario as scenarios
    from dcml.jobs.plan import load

    from .helpers import EXAMPLES

    scenario, model = load(EXAMPLES / "bart-robust.toml")
    key = law_cache._key(scenario, model)
    assert key is not None
    drawn = dict(scenario.tables, uncertainty=dataclasses.replace(scenario.tables["uncertainty"], seed=7))
    assert law_cache._key(dataclasses.replace(scenario, tables=drawn), model) == key

    def with_plan_seed(seed) -> scenarios.Scenario:
        plan = dataclasses.replace(scenario.tables["plan"], seed=seed)
        return dataclasses.replace(scenario, tables=dict(scenario.tables, plan=plan))

    assert law_cache._key(with_plan_seed(2), model) not in (None, key)
    assert law_cache._key(with_plan_seed(None), model) is None
