"""A sweep's results on disk, one row per run, written as the rows arrive, so that a killed sweep
resumes from what is there (the rows already in it are the runs it skips).

CSV (any suffix but `.parquet`): the header, then one line per row, each appended by one `write` to a
file opened with O_APPEND and never through a link (`O_NOFOLLOW`) nor onto a file with other hard
links, as `dcml.outputs` has it for every output. A line cut short by a kill is dropped when the table
is opened again (the good rows are written back at once, atomically). Parquet (`.parquet`, with
pyarrow): the rows are appended to a journal beside it (`.NAME.rows.jsonl`) the same way, and the
Parquet file is written from all of them, atomically, when the sweep ends or stops; the journal is
then removed (a killed sweep leaves it, and the next one reads it).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
import re
import stat
from pathlib import Path
from typing import Any

from .. import outputs
from .sweep_file import SweepError

_INT = re.compile(r"-?\d+")


def encode(value: Any) -> str:
    """A cell of the CSV: empty for none, Python's words for booleans, the shortest exact float."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else str(value)
    if isinstance(value, list | tuple | dict):
        return json.dumps(value)
    return str(value)


def decode(text: str) -> Any:
    """A CSV cell read back (`encode`'s inverse for what a sweep writes)."""
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    if _INT.fullmatch(text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        pass
    if text[0] in "[{":
        try:
            return json.loads(text)
        except ValueError:
            pass
    return text


class Appender:
    """A file that only grows, a whole line per `write`; never through a link, never a file with
    other names."""

    def __init__(self, path: Path) -> None:
        flags = os.O_WRONLY | os.O_APPEND | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
        try:
            outputs.check(path, strict=True)
            self.fd = os.open(path, flags, 0o666)
        except OSError as e:
            raise SweepError(f"cannot write {path}: {e.strerror or e}") from None
        st = os.fstat(self.fd)
        if not stat.S_ISREG(st.st_mode) or st.st_nlink > 1:
            os.close(self.fd)
            raise SweepError(f"cannot write {path}: not a regular file of one name; choose another output")
        self.path, self.size = path, st.st_size

    def write(self, text: str) -> None:
        view = memoryview(text.encode("utf-8"))
        while view:
            view = view[os.write(self.fd, view) :]

    def close(self) -> None:
        if self.fd >= 0:
            os.fsync(self.fd)
            os.close(self.fd)
            self.fd = -1


class Table:
    """The results table at `path`, with these `columns` (its rows: plain dicts)."""

    def __init__(self, path: Path, columns: list[str]) -> None:
        self.path, self.columns = path, columns
        self.parquet = path.suffix.lower() == ".parquet"
        self.journal = path.with_name(f".{path.name}.rows.jsonl") if self.parquet else path
        self.rows: list[dict[str, Any]] = []
        self.appender: Appender | None = None

    # -- opening: what is on disk already ----------------------------------------------------------
    def open(self) -> set[str]:
        """Read the rows already on disk; the keys of the runs done."""
        if self.parquet:
            self._need_pyarrow()
            if self.journal.exists():
                self.rows = self._read_journal()
            elif self.path.exists():
                self.rows = self._read_parquet()
        elif self.path.exists():
            self.rows = self._read_csv()
        self.appender = Appender(self.journal)
        if self.appender.size == 0 and not self.parquet:
            self.appender.write(self._line(self.columns))
        elif self.appender.size == 0:  # the journal holds every row: the Parquet file's too
            self.appender.write("".join(json.dumps(r, default=str) + "\n" for r in [self.columns, *self.rows]))
        return {row["key"] for row in self.rows}

    def _read_csv(self) -> list[dict[str, Any]]:
        try:
            outputs.check(self.path, strict=True)
            text = self.path.read_bytes().decode("utf-8")
        except (OSError, UnicodeDecodeError) as e:
            raise SweepError(f"cannot read the table {self.path}: {getattr(e, 'strerror', None) or e}") from None
        if not text:
            return []
        complete = text.endswith("\n")
        lines = list(csv.reader(io.StringIO(text)))
        header = lines[0] if lines else []
        self._same_columns(header)
        body = lines[1:] if complete else lines[1:-1]  # the last line cut short by a kill
        rows, kept = [], True
        for cells in body:
            if len(cells) != len(self.columns) or not cells[0]:
                kept = False
                continue
            rows.append({name: decode(cell) for name, cell in zip(self.columns, cells, strict=True)})
        if not complete or not kept or len(body) != len(lines) - 1:
            data = self._line(self.columns) + "".join(self._line([encode(r[c]) for c in self.columns]) for r in rows)
            outputs.write(self.path, data.encode("utf-8"), strict=True)
        return rows

    def _read_journal(self) -> list[dict[str, Any]]:
        try:
            outputs.check(self.journal, strict=True)
            text = self.journal.read_bytes().decode("utf-8", errors="replace")
        except OSError as e:
            raise SweepError(f"cannot read {self.journal}: {e.strerror or e}") from None
        rows = []
        lines = text.split("\n")
        for i, line in enumerate(lines[:-1]):  # the last piece has no newline: cut short, or empty
            try:
                row = json.loads(line)
            except ValueError:
                continue
            if i == 0 and isinstance(row, list):
                self._same_columns(row)
            elif isinstance(row, dict) and list(row) == self.columns:
                rows.append(row)
        if lines[-1]:
            data = json.dumps(self.columns) + "\n" + "".join(json.dumps(r) + "\n" for r in rows)
            outputs.write(self.journal, data.encode("utf-8"), strict=True)
        return rows

    def _read_parquet(self) -> list[dict[str, Any]]:
        import pyarrow.parquet as pq

        try:
            outputs.check(self.path, strict=True)
            table = pq.read_table(self.path)
        except Exception as e:  # pyarrow's errors are of several kinds: any means it cannot be read
            raise SweepError(f"cannot read the table {self.path}: {e}") from None
        self._same_columns(table.column_names)
        return table.to_pylist()

    def _same_columns(self, header: list[str]) -> None:
        if header != self.columns:
            raise SweepError(
                f"{self.path} holds the results of another sweep (its columns differ from this sweep's); "
                "choose another output (-o) or remove it"
            )

    # -- writing ----------------------------------------------------------------------------------
    def append(self, row: dict[str, Any]) -> None:
        full = {name: row.get(name) for name in self.columns}
        self.rows.append(full)
        assert self.appender is not None
        if self.parquet:
            self.appender.write(json.dumps(full, default=str) + "\n")
        else:
            self.appender.write(self._line([encode(full[c]) for c in self.columns]))

    def close(self) -> None:
        """Everything on disk: the Parquet file written from all rows, its journal removed."""
        if self.appender is not None:
            self.appender.close()
            self.appender = None
        if self.parquet:
            outputs.write(self.path, self._parquet_bytes(), strict=True)
            self.journal.unlink(missing_ok=True)

    def _parquet_bytes(self) -> bytes:
        import pyarrow as pa
        import pyarrow.parquet as pq

        columns = {}
        for name in self.columns:
            values = [row[name] for row in self.rows]
            try:
                columns[name] = pa.array(values)
            except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError):  # mixed kinds: kept as text
                columns[name] = pa.array([None if v is None else encode(v) for v in values], pa.string())
        buffer = io.BytesIO()
        pq.write_table(pa.table(columns) if self.rows else pa.table({c: pa.array([]) for c in self.columns}), buffer)
        return buffer.getvalue()

    @staticmethod
    def _line(cells: list[str]) -> str:
        text = io.StringIO()
        csv.writer(text, lineterminator="\n").writerow(cells)
        return text.getvalue()

    def _need_pyarrow(self) -> None:
        from ..extras import missing_extra
        from ..jobs.needs import first_missing

        if first_missing(("pyarrow",)) is not None:
            raise SweepError(f"{self.path}: {missing_extra('a Parquet table', 'sweep')} (or write a .csv table)")
