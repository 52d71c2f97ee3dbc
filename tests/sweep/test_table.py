"""The results table on disk: a line cut short by a kill is dropped and its run done again; a table of
another sweep, a link or a hard-linked file is refused; Parquet by the suffix, resumed from its journal."""

from __future__ import annotations

import os

import pytest
from dcml.sweep.sweep_file import SweepError
from dcml.sweep.table import Table, decode, encode

COLUMNS = ["key", "run", "problem", "params.r", "error", "solved", "final.x"]


def row(key: str, run: int, r: float = 0.1) -> dict:
    return {"key": key, "run": run, "problem": "p", "params.r": r, "error": None, "solved": True, "final.x": 1.5}


def test_cells_read_back_as_written():
    for value in (None, True, False, 3, -2, 0.1, 1e-300, "rrt", [2, 10], "a, b"):
        assert decode(encode(value)) == value


def test_a_line_cut_short_by_a_kill_is_dropped(tmp_path):
    path = tmp_path / "t.csv"
    table = Table(path, COLUMNS)
    assert table.open() == set()
    table.append(row("a", 0))
    table.append(row("b", 1))
    table.close()
    with path.open("a") as f:
        f.write("c,2,p,0.1,,Tr")  # a kill in the middle of a line
    again = Table(path, COLUMNS)
    assert again.open() == {"a", "b"}
    again.append(row("c", 2))
    again.close()
    lines = path.read_text().splitlines()
    assert lines[0] == ",".join(COLUMNS) and [x.split(",")[0] for x in lines[1:]] == ["a", "b", "c"]
    assert Table(path, COLUMNS).open() == {"a", "b", "c"}


def test_another_sweeps_table_is_refused(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("key,run,other\nx,0,1\n")
    with pytest.raises(SweepError, match="holds the results of another sweep"):
        Table(path, COLUMNS).open()
    assert path.read_text() == "key,run,other\nx,0,1\n"


def test_a_link_or_a_hard_linked_file_is_never_written(tmp_path):
    target = tmp_path / "precious"
    target.write_text("mine\n")
    (tmp_path / "link.csv").symlink_to(target)
    with pytest.raises(SweepError, match="symbolic link"):
        Table(tmp_path / "link.csv", COLUMNS).open()
    os.link(target, tmp_path / "hard.csv")
    with pytest.raises(SweepError, match="hard links"):
        Table(tmp_path / "hard.csv", COLUMNS).open()
    assert target.read_text() == "mine\n"


def test_parquet_is_written_at_the_end_and_resumed_from_its_journal(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    path = tmp_path / "t.parquet"
    table = Table(path, COLUMNS)
    table.open()
    table.append(row("a", 0))
    # killed here: the journal holds the row, no Parquet file yet
    table.appender.close()
    assert not path.exists()
    again = Table(path, COLUMNS)
    assert again.open() == {"a"}
    again.append(row("b", 1, 0.2))
    again.close()
    assert not again.journal.exists()
    read = pq.read_table(path).to_pylist()
    assert [r["key"] for r in read] == ["a", "b"] and read[1]["params.r"] == 0.2 and read[0]["solved"] is True
    third = Table(path, COLUMNS)
    assert third.open() == {"a", "b"}  # from the Parquet file itself
    third.append(row("c", 2))
    third.appender.close()  # killed again: the journal has the Parquet file's rows too
    assert Table(path, COLUMNS).open() == {"a", "b", "c"}
