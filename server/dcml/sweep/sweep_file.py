"""A sweep file (TOML): the base scenario or scenarios (the "problem" axis), the job every run does, and
the values that vary, as a grid and/or a random sample over scenario values by dotted key
(`params.r`, `plan.seed`, `initial.x`). Read and checked before anything runs; every mistake is a
`SweepError` naming the file, the key and the fix. Standard library only (the runs' random draws are
Python's own generator, so that a sweep's runs, and so their keys, are the same on every machine)."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import random
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..scenario import EXTENSIONS, TABLES

#: Bounds checked before any work: the runs of one sweep, an axis's values, a value's size.
MAX_RUNS = 100_000  # each run is held in memory with its values and their origins (about 1 kB)
MAX_VALUES = 100_000
MAX_PROBLEMS = 1_000
MAX_TEXT = 10_000_000  # bytes of a scenario or model file sent with the runs
KEYS = ("job", "scenario", "problems", "output", "name")
DISTRIBUTIONS = {
    "uniform": "uniform = [low, high]",
    "normal": "normal = [mean, sd]",
    "integers": "integers = [low, high]",
}
DISTRIBUTIONS["choice"] = 'choice = ["a", "b"]'
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class SweepError(Exception):
    """A mistake in a sweep file (or a file it names): one line, the place and the fix."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


@dataclass(frozen=True)
class Problem:
    """One base scenario, with the texts a remote worker needs (it reads no file of ours)."""

    name: str  # unique in the sweep: the scenario file's stem
    path: Path
    shown: str
    text: str  # the scenario's TOML
    model_text: str
    model_shown: str

    @property
    def digest(self) -> str:
        return hashlib.sha256(f"{self.text}\0{self.model_text}".encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Draw:
    """A value drawn at random for each run: `kind` one of DISTRIBUTIONS."""

    key: str
    kind: str
    args: tuple[Any, ...]

    def value(self, rng: random.Random) -> Any:
        if self.kind == "uniform":
            return rng.uniform(*self.args)
        if self.kind == "normal":
            return rng.normalvariate(*self.args)
        if self.kind == "integers":
            return rng.randint(*self.args)
        return rng.choice(self.args)


@dataclass(frozen=True)
class Run:
    """One run: its place in the sweep, its problem, its values (dotted key → value) and where each
    value was written (for messages), and its key (stable: the same run has it in every session)."""

    index: int
    problem: str
    values: dict[str, Any]
    origins: dict[str, str]
    key: str


@dataclass(frozen=True)
class Sweep:
    source: str  # the file as shown
    folder: Path
    name: str
    job: str
    problems: tuple[Problem, ...]
    grid: tuple[tuple[str, tuple[Any, ...]], ...] = ()
    sample: tuple[Draw, ...] = ()
    count: int = 0
    seed: int = 0
    output: Path | None = None
    keys: tuple[str, ...] = field(default=())  # the varied values' dotted keys, grid first

    @property
    def size(self) -> int:
        points = math.prod(len(values) for _, values in self.grid)
        return len(self.problems) * points * max(1, self.count)

    def runs(self) -> list[Run]:
        """Every run, in order: problem, then grid point, then draw (draw i has the same values at every
        grid point and problem: the comparison across them is not blurred by different draws)."""
        rng = random.Random(self.seed)
        draws = [{d.key: d.value(rng) for d in self.sample} for _ in range(self.count)] or [{}]
        runs = []
        for problem in self.problems:
            for point in itertools.product(*(enumerate(values) for _, values in self.grid)):
                for n, drawn in enumerate(draws):
                    values: dict[str, Any] = {}
                    origins: dict[str, str] = {}
                    for (key, _), (i, value) in zip(self.grid, point, strict=True):
                        values[key] = value
                        origins[key] = grid_origin(self.source, key, i, value)
                    for key, value in drawn.items():
                        values[key] = value
                        origins[key] = f'{self.source}: sample."{key}" (draw {n}: {shown(value)})'
                    runs.append(Run(len(runs), problem.name, values, origins, run_key(self.job, problem, values)))
        return runs


def grid_origin(source: str, key: str, index: int, value: Any) -> str:
    """Where a grid's value was written, as messages name it."""
    return f'{source}: grid."{key}"[{index}] = {shown(value)}'


def run_key(job: str, problem: Problem, values: dict[str, Any]) -> str:
    """The run's identity in the results table: its job, its problem's texts and its values."""
    text = json.dumps({"job": job, "problem": problem.name, "inputs": problem.digest, "values": values}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def shown(value: Any) -> str:
    return json.dumps(value) if isinstance(value, str | list | bool) else f"{value!r}"


def read(path: str | os.PathLike[str], jobs: tuple[str, ...]) -> Sweep:
    """Read and check the sweep file at `path` (`jobs`: the job names the table knows)."""
    shown_path = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise SweepError(f"{shown_path}: cannot read it: {e.strerror or e}") from None
    try:
        document = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise SweepError(f"{shown_path}: not UTF-8 text (byte {e.start}); save the file as UTF-8") from None
    except tomllib.TOMLDecodeError as e:
        raise SweepError(f"{shown_path}: not valid TOML: {e}; fix the syntax at that place") from None
    except RecursionError:
        raise SweepError(f"{shown_path}: nested too deeply to read; write the values flat") from None
    return _checked(document, shown_path, Path(path).resolve().parent, jobs)


def _fail(source: str, key: str | None, problem: str, fix: str) -> SweepError:
    return SweepError(f"{source}: {key}: {problem}; {fix}" if key else f"{source}: {problem}; {fix}")


def _checked(document: dict[str, Any], source: str, folder: Path, jobs: tuple[str, ...]) -> Sweep:
    for table in document:
        if table not in ("sweep", "grid", "sample"):
            raise _fail(source, table, "unknown table", "the tables of a sweep file are [sweep], [grid] and [sample]")
        if not isinstance(document[table], dict):
            raise _fail(source, table, "must be a table", f"write it as a [{table}] header")
    head = document.get("sweep", {})
    for key in head:
        if key not in KEYS:
            raise _fail(source, f"sweep.{key}", "unknown key in [sweep]", f"the keys are: {', '.join(KEYS)}")
    job = head.get("job")
    if job not in jobs:
        problem = "missing" if job is None else f"unknown job {shown(job)}"
        raise _fail(source, "sweep.job", problem, f"give the job of every run: {' or '.join(map(json.dumps, jobs))}")
    paths = _problem_paths(head, source)
    problems = _problems(paths, source, folder)
    grid = tuple(_axis(source, key, values) for key, values in document.get("grid", {}).items())
    sample_table = dict(document.get("sample", {}))
    count = seed = 0
    if sample_table:
        count = _integer(source, "sample.count", sample_table.pop("count", None), 1, MAX_RUNS)
        seed = _integer(source, "sample.seed", sample_table.pop("seed", 0), 0, 2**63 - 1)
    sample = tuple(_draw(source, key, spec) for key, spec in sample_table.items())
    if count and not sample:
        raise _fail(
            source, "sample", "draws nothing", 'give a value to draw, e.g. "params.r" = { uniform = [0.09, 0.11] }'
        )
    keys = tuple(key for key, _ in grid) + tuple(d.key for d in sample)
    twice = next((k for k in keys if keys.count(k) > 1), None)
    if twice is not None:
        raise _fail(source, f'"{twice}"', "is both in [grid] and in [sample]", "vary it in one of them")
    name = head.get("name", Path(source).stem)
    if not isinstance(name, str) or not name.strip() or "\n" in name:
        raise _fail(source, "sweep.name", "must be a line of text", 'write e.g. name = "bart corridor"')
    sweep = Sweep(source, folder, name, job, problems, grid, sample, count, seed, _output(head, source, folder), keys)
    if sweep.size > MAX_RUNS:
        raise _fail(
            source, None, f"{sweep.size} runs are more than {MAX_RUNS:,}", "vary fewer values or split the sweep"
        )
    return sweep


def _problem_paths(head: dict[str, Any], source: str) -> list[str]:
    if ("scenario" in head) == ("problems" in head):
        raise _fail(
            source,
            "sweep.scenario",
            "missing" if "scenario" not in head else "given with sweep.problems",
            'name the base scenario, scenario = "robot.toml", or several: problems = ["a.toml", "b.toml"]',
        )
    if "scenario" in head:
        if not isinstance(head["scenario"], str) or not head["scenario"]:
            raise _fail(source, "sweep.scenario", "must be a file name", 'write scenario = "robot.toml"')
        return [head["scenario"]]
    paths = head["problems"]
    if not isinstance(paths, list) or not paths or not all(isinstance(p, str) and p for p in paths):
        raise _fail(
            source, "sweep.problems", "must be a list of scenario files", 'write problems = ["a.toml", "b.toml"]'
        )
    if len(paths) > MAX_PROBLEMS:
        raise _fail(source, "sweep.problems", f"more than {MAX_PROBLEMS} scenarios", "split the sweep")
    return paths


def _problems(paths: list[str], source: str, folder: Path) -> tuple[Problem, ...]:
    """Each scenario and its model file read here, once: the runs carry their texts."""
    from .. import scenario as scenarios

    problems: list[Problem] = []
    for i, name in enumerate(paths):
        key = "sweep.scenario" if len(paths) == 1 and i == 0 else f"sweep.problems[{i}]"
        path = folder / name
        text = _text(path, source, key)
        try:
            scenario = scenarios.loads(text, str(path), path.parent)
            model_path = scenarios.locate_model(scenario)
        except scenarios.ScenarioError as e:
            raise SweepError(e.message) from None
        model_text = _text(model_path, str(path), "model.file")
        stem = path.stem
        taken = {p.name for p in problems}
        unique = (
            stem if stem not in taken else next(f"{stem}-{n}" for n in itertools.count(2) if f"{stem}-{n}" not in taken)
        )
        problems.append(Problem(unique, path, str(path), text, model_text, str(model_path)))
    return tuple(problems)


def _text(path: Path, source: str, key: str) -> str:
    try:
        if not path.is_file():
            raise _fail(
                source,
                key,
                f"no such file {path}" if not path.exists() else f"{path} is not a file",
                "name an existing file, relative to the sweep file",
            )
        if path.stat().st_size > MAX_TEXT:
            raise _fail(source, key, f"{path} is larger than {MAX_TEXT // 1_000_000} MB", "name a smaller file")
        return path.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        raise _fail(source, key, f"{path} is not UTF-8 text", "save it as UTF-8") from None
    except OSError as e:
        raise _fail(source, key, f"cannot read {path}: {e.strerror or e}", "check the file") from None


def _output(head: dict[str, Any], source: str, folder: Path) -> Path | None:
    """The table the file names: relative to the sweep file and inside its folder (a file someone else
    wrote does not choose where its results go outside it); the command line's -o names any place."""
    if "output" not in head:
        return None
    name = head["output"]
    if not isinstance(name, str) or not name or os.path.isabs(name) or ".." in Path(name).parts:
        raise _fail(
            source,
            "sweep.output",
            "must be a file name inside the sweep file's folder",
            'write output = "results.csv" (or give -o)',
        )
    return folder / name


def _key(source: str, key: str, table: str) -> str:
    parts = key.split(".")
    if key == "problem" or len(parts) < 2 or not all(_NAME.fullmatch(p) for p in parts):
        raise _fail(
            source, f'{table}."{key}"', "is not a dotted key of the scenario", 'write e.g. "params.r" or "plan.seed"'
        )
    known = [t for t in (*TABLES, *EXTENSIONS) if t != "model"]
    if parts[0] == "model":
        if key != "model.name":
            raise _fail(
                source,
                f'{table}."{key}"',
                "the model file is the problem's",
                "vary the scenario files instead: problems = [...]",
            )
    elif parts[0] not in known:
        raise _fail(
            source, f'{table}."{key}"', f"no table [{parts[0]}] in a scenario", f"the tables are: {', '.join(known)}"
        )
    return key


def _axis(source: str, key: str, values: Any) -> tuple[str, tuple[Any, ...]]:
    _key(source, key, "grid")
    where = f'grid."{key}"'
    if not isinstance(values, list) or not values:
        raise _fail(source, where, "must be a list of values", f'write e.g. "{key}" = [0.1, 0.2]')
    if len(values) > MAX_VALUES:
        raise _fail(source, where, f"more than {MAX_VALUES:,} values", "vary fewer values")
    for i, value in enumerate(values):
        _plain(source, f"{where}[{i}]", value)
    if len({json.dumps(v, sort_keys=True) for v in values}) != len(values):
        raise _fail(
            source, where, "names a value twice", "give each value once (repeat runs with a grid over plan.seed)"
        )
    return key, tuple(values)


def _plain(source: str, where: str, value: Any) -> None:
    """A value a scenario holds: a number, a string, a boolean, or a short flat list of them."""
    scalar = (str, int, float, bool)
    if isinstance(value, float) and not math.isfinite(value):
        raise _fail(source, where, f"must be a finite number, not {value}", "write e.g. 0.1")
    if isinstance(value, list) and len(value) <= 64 and all(isinstance(v, scalar) for v in value):
        return
    if not isinstance(value, scalar):
        raise _fail(source, where, "must be a number, a string or a short list", 'write e.g. 0.1 or "rrt"')


def _draw(source: str, key: str, spec: Any) -> Draw:
    _key(source, key, "sample")
    where = f'sample."{key}"'
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        forms = ", ".join(f"{{ {form} }}" for form in DISTRIBUTIONS.values())
        raise _fail(source, where, "must name one distribution", f"write one of {forms}")
    kind, args = next(iter(spec.items()))
    form = DISTRIBUTIONS[kind]
    if kind == "choice":
        if not isinstance(args, list) or not args or len(args) > MAX_VALUES:
            raise _fail(source, where, "must list the values to choose from", f"write {{ {form} }}")
        for i, value in enumerate(args):
            _plain(source, f"{where}.choice[{i}]", value)
        return Draw(key, kind, tuple(args))
    numbers = isinstance(args, list) and len(args) == 2
    numbers = numbers and all(isinstance(a, int | float) and not isinstance(a, bool) and math.isfinite(a) for a in args)
    if kind == "integers":
        numbers = numbers and all(isinstance(a, int) for a in args)
    if not numbers:
        raise _fail(
            source,
            where,
            f"must be {form.split(' = ')[1]} ({'whole ' if kind == 'integers' else ''}numbers)",
            f"write {{ {form} }}",
        )
    low, high = args
    if (kind == "normal" and high < 0) or (kind != "normal" and high < low):
        problem = "a negative standard deviation" if kind == "normal" else f"high {high} is below low {low}"
        raise _fail(source, where, problem, f"write {{ {form} }}")
    return Draw(key, kind, (low, high))


def _integer(source: str, key: str, value: Any, low: int, high: int) -> int:
    if value is None:
        raise _fail(source, key, "missing", "give the number of random draws: count = 100")
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise _fail(
            source,
            key,
            f"must be a whole number from {low} to {high:,}, not {shown(value)}",
            f"write e.g. {key.split('.')[-1]} = 10",
        )
    return value
