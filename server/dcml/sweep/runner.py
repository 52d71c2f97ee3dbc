"""Running a sweep: read and check it, skip the runs already in its table, run the others as Dask
tasks (one task per run), append each row as it arrives, and write the OMPL logs of a plan sweep.

A worker that dies mid-sweep loses nothing: Dask runs its tasks again elsewhere (a Nanny also starts
it again), and a row is written once per run key whatever happens, as the table's keys are checked
before each append.
"""

from __future__ import annotations

import datetime
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import outputs
from .. import scenario as scenarios
from ..extras import missing_extra
from . import ompl_log, sweep_file
from .sweep_file import Problem, Run, Sweep, SweepError
from .table import Table
from .tasks import JOBS, Job, columns, run_tasks, scenario_and_model

#: How long to wait for the workers of a local cluster to start, and for a scheduler to answer.
START_TIMEOUT = 180.0
CONNECT_TIMEOUT = 20.0


@dataclass
class Outcome:
    """What a sweep did: its table (and logs), its runs, those done before, run now, failed."""

    sweep: str
    table: Path
    runs: int
    done_before: int
    ran: int
    errors: int
    solved: int | None  # of a plan sweep's rows
    workers: int
    scheduler: str
    logs: list[Path] = field(default_factory=list)
    seconds: float = 0.0
    run_seconds: float = 0.0  # from the first task submitted to the last row written (no start-up)

    def summary(self) -> dict[str, Any]:
        return {**self.__dict__, "table": str(self.table), "logs": [str(p) for p in self.logs]}


def problem_data(problem: Problem) -> Problem:
    """A task holding a problem's texts: sent to the scheduler once, fetched once per worker, and
    recomputed (from the scheduler's copy) if the worker holding it dies."""
    return problem


def run(
    sweep_path: str | os.PathLike[str],
    *,
    output: str | os.PathLike[str] | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    chunk: int = 1,
    on_start: Callable[[int, int], None] | None = None,
) -> Outcome:
    """Run the sweep at `sweep_path` (`dcml sweep`): `output` the table (default: the sweep file's
    `output`, else SWEEP.csv beside it; `.parquet` for Parquet), `workers` processes of a local
    cluster (default: the processors available), or `scheduler` the address of an existing cluster;
    `progress` a bar on standard error (default: when it is a terminal); `chunk` runs per task (1:
    each run a task; more, for runs of a few milliseconds, where Dask's cost per task would count).
    SweepError for a mistake, before any run."""
    from ..jobs.needs import first_missing

    started_at = time.perf_counter()
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 1024):
        raise SweepError(f"--workers {workers}: give from 1 to 1024 worker processes")
    if isinstance(chunk, bool) or not isinstance(chunk, int) or not 1 <= chunk <= 10_000:
        raise SweepError(f"--chunk {chunk}: give from 1 to 10000 runs per task")
    sweep = sweep_file.read(sweep_path, tuple(JOBS))
    job = JOBS[sweep.job]
    missing = first_missing(("dask", "distributed", *job.needs))
    if missing is not None:
        raise SweepError(f"{missing_extra('dcml sweep', 'sweep')} ({missing} is missing)")
    models = check_problems(sweep, job)
    path = Path(output) if output is not None else sweep.output or Path(sweep.source).with_suffix(".csv")
    logs = {p.name: log_path(path, p.name) for p in sweep.problems} if job.ompl_log else {}
    check_outputs(sweep, path, list(logs.values()))
    runs = sweep.runs()
    table = Table(path, columns(job, sweep.keys, models))
    done = table.open()
    todo = [r for r in runs if r.key not in done]
    wanted = {r.key for r in runs}
    ran, run_seconds = 0, 0.0
    count = min(-(-len(todo) // chunk), available_processors()) if workers is None else workers
    started = datetime.datetime.now().astimezone()
    try:
        if on_start is not None:
            on_start(len(runs), len(runs) - len(todo))
        if todo:
            ran, count, run_seconds = execute(
                sweep, job, todo, table, done, count, scheduler, progress, len(runs), chunk
            )
    finally:
        table.close()
    rows = [r for r in table.rows if r["key"] in wanted]
    written = write_logs(sweep, rows, logs, started, time.perf_counter() - started_at) if job.ompl_log else []
    return Outcome(
        sweep=sweep.source,
        table=path,
        runs=len(runs),
        done_before=len(runs) - len(todo),
        ran=ran,
        errors=sum(1 for r in rows if r["error"] is not None),
        solved=sum(1 for r in rows if r.get("solved")) if sweep.job == "plan" else None,
        workers=count if todo else 0,
        scheduler=scheduler or ("local" if todo else "none"),
        logs=written,
        seconds=time.perf_counter() - started_at,
        run_seconds=run_seconds,
    )


def available_processors() -> int:
    from .cluster import available_processors as processors

    return processors()


def check_problems(sweep: Sweep, job: Job) -> list[Any]:
    """Each problem's model and base scenario, and each value of the grid alone over it, checked
    here before any run (a typo fails at once, in one line); the problems' models."""
    models = []
    for problem in sweep.problems:
        trials: list[tuple[dict[str, Any], dict[str, str]]] = [({}, {})]
        for key, axis in sweep.grid:
            trials += [({key: v}, {key: sweep_file.grid_origin(sweep.source, key, i, v)}) for i, v in enumerate(axis)]
        for values, origins in trials:
            trial = Run(0, problem.name, values, origins, "")
            try:
                scenario, model = scenario_and_model(trial, problem)
                if job.check is not None:
                    job.check(scenario, model)
            except scenarios.ScenarioError as e:
                raise SweepError(e.message) from None
        models.append(model)
    return models


def log_path(table: Path, problem: str) -> Path:
    return table.with_name(f"{table.stem}.{problem}.log")


def check_outputs(sweep: Sweep, table: Path, logs: list[Path]) -> None:
    """The table and logs: never an input of the sweep, never through a link (checked before any run)."""
    inputs = {os.path.realpath(sweep.source)}
    for problem in sweep.problems:
        inputs |= {os.path.realpath(problem.path), os.path.realpath(problem.model_shown)}
    for path in [table, *logs]:
        if os.path.realpath(path) in inputs:
            raise SweepError(f"{path}: refusing to overwrite an input of this sweep with its results")
        if not path.parent.is_dir():
            raise SweepError(f"cannot write {path}: no folder {path.parent}")
        try:
            outputs.check(path, strict=True)
        except OSError as e:
            raise SweepError(f"cannot write {path}: {e.strerror or e}") from None


def execute(
    sweep: Sweep,
    job: Job,
    todo: list[Run],
    table: Table,
    done: set[str],
    workers: int,
    scheduler: str | None,
    progress: bool | None,
    total: int,
    chunk: int = 1,
) -> tuple[int, int, float]:
    """Run `todo` on the cluster, appending each row as it arrives; (rows written, workers used, the
    seconds from the first submission to the last row)."""
    from distributed import Client, as_completed

    from .cluster import local_cluster

    show = sys.stderr is not None and sys.stderr.isatty() if progress is None else progress
    cluster = None
    try:
        if scheduler is None:
            cluster = local_cluster(workers)
            client = Client(cluster, set_as_default=False)
            client.wait_for_workers(workers, timeout=START_TIMEOUT)
        else:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False)
    except OSError as e:
        if cluster is not None:
            cluster.close()
        where = f"--scheduler {scheduler}" if scheduler else "the local cluster"
        raise SweepError(f"{where}: cannot start the sweep's cluster: {e}") from None
    except Exception as e:  # Dask's TimeoutError and friends
        if cluster is not None:
            cluster.close()
        where = f"--scheduler {scheduler}: cannot connect" if scheduler else "the local workers did not start"
        raise SweepError(f"{where} ({type(e).__name__}: {e})") from None
    written = 0
    bar = _bar(show, total, total - len(todo))
    try:
        used = len(client.scheduler_info(n_workers=-1)["workers"]) if scheduler else workers
        began = time.perf_counter()
        data = {
            p.name: client.submit(problem_data, p, key=f"dcml-problem-{p.name}-{p.digest}", pure=False)
            for p in sweep.problems
        }
        groups = chunks(todo, chunk)
        futures = client.map(
            run_tasks,
            [job.name] * len(groups),
            groups,
            [data[group[0].problem] for group in groups],
            key=[f"dcml-runs-{group[0].key}-{len(group)}" for group in groups],
            pure=False,
        )
        given = {f.key: group for f, group in zip(futures, groups, strict=True)}
        finished = as_completed(futures, loop=client.loop, with_results=True, raise_errors=False)
        del futures  # as_completed holds each until it is done; then it is released
        for batch in finished.batches():  # the results that came meanwhile, gathered together
            for future, result in batch:
                if future.status == "error" or not isinstance(result, list):
                    result = [failed(run, future.exception()) for run in given[future.key]]
                future.release()
                for row in result:
                    if row["key"] in done:
                        continue  # a run Dask gave twice (recomputed after a worker died): its row is there
                    table.append(row)
                    done.add(row["key"])
                    written += 1
                if bar is not None:
                    bar.update(len(result))
    finally:
        if bar is not None:
            bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    return written, used, time.perf_counter() - began


def chunks(runs: list[Run], size: int) -> list[list[Run]]:
    """The runs in tasks of `size` runs of one problem each."""
    groups: list[list[Run]] = []
    for run in runs:
        if groups and len(groups[-1]) < size and groups[-1][0].problem == run.problem:
            groups[-1].append(run)
        else:
            groups.append([run])
    return groups


def failed(run: Run, error: BaseException | None) -> dict[str, Any]:
    """The row of a run whose task Dask gave up on (it killed its workers again and again)."""
    return {
        "key": run.key,
        "run": run.index,
        "problem": run.problem,
        **run.values,
        "error": f"the task failed: {error}",
    }


def _bar(show: bool, total: int, initial: int) -> Any:
    if not show:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", file=sys.stderr, dynamic_ncols=True, desc="sweep")


def write_logs(
    sweep: Sweep, rows: list[dict[str, Any]], logs: dict[str, Path], started: datetime.datetime, seconds: float
) -> list[Path]:
    """One OMPL benchmark log per problem, each written atomically."""
    written = []
    for problem in sweep.problems:
        scenario, _ = scenario_and_model(Run(0, problem.name, {}, {}, ""), problem)
        table = scenario.tables.get("plan")
        text = ompl_log.text(
            f"{sweep.name}-{problem.name}",
            problem.text,
            [r for r in rows if r["problem"] == problem.name],
            sweep.keys,
            started=started,
            total_time=seconds,
            time_limit=table.time_limit if table is not None else 0.0,
            seed=sweep.seed,
        )
        try:
            outputs.write(logs[problem.name], text.encode("utf-8"), strict=True)
        except OSError as e:
            raise SweepError(f"cannot write {logs[problem.name]}: {e.strerror or e}") from None
        written.append(logs[problem.name])
    return written
