"""The long-format result file of a sweep: one CSV row per trial, keyed by (kind, config id, seed).

Rows are appended as trials finish, so an interrupted sweep keeps what it measured.  Columns are the
union of every row's keys: when a row brings a column the file does not have yet, the file is
rewritten once with the wider header (older rows get empty cells), atomically via a temporary file.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from rip_opt.output_paths import check_file, output_folder, writing
from rip_opt.sweep.errors import SweepError

KEY_COLUMNS = ("kind", "config_id", "seed")
"""Columns that identify a trial."""

RowKey = tuple[str, str, int]


def row_key(row: Mapping[str, object]) -> RowKey:
    """``(kind, config_id, seed)`` of a row (``seed`` as an integer)."""
    try:
        return str(row["kind"]), str(row["config_id"]), int(str(row["seed"]))
    except (KeyError, ValueError) as exc:
        raise SweepError(f"result row {dict(row)!r} lacks a valid kind/config_id/seed: {exc}") from exc


def read_rows(path: Path) -> list[dict[str, str]]:
    """Every row of the CSV at ``path`` as string dicts ([] if the file does not exist)."""
    if not path.exists():
        return []
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.DictReader(handle)
        missing = [c for c in KEY_COLUMNS if c not in (reader.fieldnames or ())]
        if missing:
            raise SweepError(f"{path} is not a sweep result file (missing columns {missing}); "
                             "choose another output path or delete it")
        return [dict(row) for row in reader]


def _write_all(path: Path, columns: Sequence[str], rows: Iterable[Mapping[str, object]]) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns))
        writer.writeheader()
        for row in rows:
            writer.writerow({c: row.get(c, "") for c in columns})
    os.replace(tmp, path)


class ResultFile:
    """Appender of result rows to one CSV (not shared between processes: only the parent writes)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        output_folder(self.path.parent)
        check_file(self.path, what="result file")
        rows = read_rows(self.path)
        self._columns: list[str] = list(rows[0].keys()) if rows else []
        if self.path.exists() and not self._columns:
            with open(self.path, newline="", encoding="utf-8") as handle:
                self._columns = next(csv.reader(handle), [])

    def keys(self) -> set[RowKey]:
        """Keys of the rows already in the file."""
        return {row_key(row) for row in read_rows(self.path)}

    def drop(self, keys: set[RowKey]) -> int:
        """Remove the rows with these keys (for a rerun); return how many were removed."""
        rows = read_rows(self.path)
        kept = [row for row in rows if row_key(row) not in keys]
        if len(kept) != len(rows):
            with writing(self.path, "result file"):
                _write_all(self.path, self._columns, kept)
        return len(rows) - len(kept)

    def append(self, row: Mapping[str, object]) -> None:
        """Append one row, widening the header first if the row has new columns
        (:class:`~rip_opt.errors.OutputError` when the file cannot be written)."""
        new = [c for c in row if c not in self._columns]
        with writing(self.path, "result file"):
            if new or not self.path.exists():
                old = read_rows(self.path)
                base = self._columns or list(KEY_COLUMNS)
                self._columns = base + [c for c in new if c not in base]
                _write_all(self.path, self._columns, [*old, row])
                return
            with open(self.path, "a", newline="", encoding="utf-8") as handle:
                csv.DictWriter(handle, fieldnames=self._columns).writerow(
                    {c: row.get(c, "") for c in self._columns})
