"""Append-only text streams of a recording, and their tolerant reading.

A row is written whole, ending in a newline; buffered rows reach the file at a flush or when the
buffer fills, so a killed writer can leave its last row cut anywhere. A reader therefore takes the
text up to its last complete row and drops the torn rest (with a warning); anything malformed
before that is a real error and names its line.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

from perception.errors import CollabError


class AppendStream:
    """A text file opened for appending, one row per `write_line`, flushed on request."""

    def __init__(self, path: Path, *, header: str | None = None) -> None:
        self.path = path
        self.rows = 0
        self._file: TextIO | None = open(path, "a", encoding="utf-8", newline="")  # noqa: SIM115
        if header is not None:
            self._file.write(header + "\n")
            self._file.flush()

    def write_line(self, line: str) -> None:
        if self._file is None:
            raise ValueError(f"{self.path}: the stream is closed")
        self._file.write(line)
        self.rows += 1

    def flush(self) -> None:
        if self._file is not None:
            self._file.flush()

    def close(self) -> None:
        if self._file is None:
            return
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        self._file = None


class CsvStream(AppendStream):
    """An `AppendStream` of comma-separated rows with a header line (RFC 4180 quoting)."""

    def __init__(self, path: Path, *, columns: Sequence[str]) -> None:
        super().__init__(path, header=",".join(columns))
        self.columns = tuple(columns)

    def write_row(self, fields: Sequence[str]) -> None:
        out = io.StringIO()
        csv.writer(out, lineterminator="\n").writerow(fields)
        self.write_line(out.getvalue())


@dataclass(frozen=True)
class Rows:
    """The complete rows of a stream file, each with the number of the line it starts on."""

    lines: tuple[int, ...]
    fields: tuple[tuple[str, ...], ...]


def read_text(path: Path) -> str:
    try:
        return path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise CollabError(f"cannot read {path}: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise CollabError(f"{path}: not a text file (byte {exc.start} is not UTF-8)") from exc


def read_lines(path: Path, warnings: list[str]) -> list[tuple[int, str]]:
    """The complete, non-empty lines of a text stream, numbered; a torn last one dropped."""
    text = read_text(path)
    lines = text.split("\n")
    if lines[-1]:
        warnings.append(f"{path}: line {len(lines)} is cut short (a torn write); dropped it")
    return [(number, line) for number, line in enumerate(lines[:-1], start=1) if line.strip()]


def read_csv(path: Path, columns: Sequence[str], warnings: list[str]) -> Rows:
    """The rows of a CSV stream under the given header; a torn last row dropped with a warning."""
    text = read_text(path)
    header = ",".join(columns)
    if not text.strip():
        warnings.append(f"{path}: empty (no header yet); read as no rows")
        return Rows((), ())
    first = text.split("\n", 1)[0].rstrip("\r")
    if first != header:
        raise CollabError(f"{path}: line 1 is {first[:80]!r}; the header must be {header!r}")
    torn = not text.endswith("\n")
    reader = csv.reader(io.StringIO(text, newline=""), strict=True)
    starts: list[int] = []
    records: list[tuple[str, ...]] = []
    start = 1
    try:
        for parsed in reader:
            starts.append(start)
            records.append(tuple(parsed))
            start = reader.line_num + 1
    except csv.Error as exc:
        if "unexpected end of data" not in str(exc):
            raise CollabError(f"{path}: line {start}: {exc}") from exc
        torn = True  # an open quote at the end: the row was cut inside a field
        starts.append(start)
        records.append(())
    if torn:
        warnings.append(f"{path}: line {starts[-1]} is cut short (a torn write); dropped it")
        starts, records = starts[:-1], records[:-1]
    lines: list[int] = []
    fields: list[tuple[str, ...]] = []
    for line, record in zip(starts[1:], records[1:], strict=True):
        if not record:
            continue  # a blank line
        if len(record) != len(columns):
            raise CollabError(
                f"{path}: line {line} has {len(record)} fields; the columns are {header!r}"
            )
        lines.append(line)
        fields.append(record)
    return Rows(tuple(lines), tuple(fields))
