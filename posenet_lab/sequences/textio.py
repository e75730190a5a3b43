"""Reading the text tables of flight datasets with errors that name the file and the line."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from .sequence import SequenceError


def read_table(path: Path, columns: int, delimiter: str | None = None, what: str = "table",
               numeric: int | None = None) -> tuple[list[list[str]], list[int]]:
    """Rows of a text table (``#`` comments and blank lines skipped) and their line numbers.

    Args:
        columns: the number of fields every row must have.
        delimiter: ``None`` for whitespace, ``","`` for CSV (spaces around fields are stripped).
        numeric: how many leading fields must parse as finite numbers (default all): a NaN or inf is refused,
            naming the file and the line.
    """
    path = Path(path)
    if not path.is_file():
        raise SequenceError(f"{what} {str(path)!r} does not exist")
    rows, lines = [], []
    numeric = columns if numeric is None else numeric
    with open(path, encoding="utf-8", errors="replace") as handle:
        for number, line in enumerate(handle, start=1):
            text = line.strip()
            if not text or text.startswith("#"):
                continue
            fields = [f.strip() for f in (text.split(delimiter) if delimiter else text.split())]
            if len(fields) != columns:
                raise SequenceError(f"{path}:{number}: expected {columns} fields in this {what}, got {len(fields)}: "
                                    f"{text[:80]!r}")
            for field in fields[:numeric]:
                try:
                    value = float(field)
                except ValueError:
                    raise SequenceError(f"{path}:{number}: {field!r} is not a number ({what})") from None
                if not math.isfinite(value):
                    raise SequenceError(f"{path}:{number}: {field!r} is not a finite number ({what})")
            rows.append(fields)
            lines.append(number)
    if not rows:
        raise SequenceError(f"{what} {str(path)!r} holds no rows")
    return rows, lines


def numbers(rows: list[list[str]], start: int, stop: int) -> np.ndarray:
    """Fields ``start:stop`` of every row as float64 ``(N, stop - start)``."""
    return np.array([[float(f) for f in row[start:stop]] for row in rows], dtype=np.float64)


def nanoseconds(rows: list[list[str]], lines: list[int], path: Path, what: str, column: int = 0) -> np.ndarray:
    """Field ``column`` of every row as integer nanoseconds ``(N,)`` int64 (EuRoC's timestamps). A value written
    as a float (``1.0011e11``, ``100015000000.5``) is refused, naming the file and the line: float64 holds whole
    nanoseconds exactly only below 2**53 ns (104 days), so a float-written clock of today's epoch has lost digits."""
    values = []
    for row, line in zip(rows, lines):
        field = row[column]
        if not re.fullmatch(r"[+-]?[0-9]+", field) or not -2**63 <= int(field) < 2**63:
            raise SequenceError(f"{path}:{line}: {what} timestamp {field!r} is not written as an integer "
                                "(this column holds whole nanoseconds, e.g. 1403636579763555584)")
        values.append(int(field))
    return np.array(values, dtype=np.int64)


def check_quaternions(q: np.ndarray, path: Path, lines: list[int], what: str) -> None:
    """Orientation quaternions ``(N, 4)`` must have a length; the error names the first line whose has none."""
    norms = np.linalg.norm(q, axis=1)
    if (norms < 1e-9).any():
        i = int(np.argmax(norms < 1e-9))
        raise SequenceError(f"{path}:{lines[i]}: the orientation quaternion {q[i].tolist()} has zero length "
                            f"({what}): no rotation")


def check_increasing(t: np.ndarray, path: Path, lines: list[int], what: str) -> None:
    """Timestamps must increase strictly; the error names the first line that does not."""
    bad = np.flatnonzero(np.diff(t) <= 0)
    if len(bad):
        i = int(bad[0]) + 1
        raise SequenceError(f"{path}:{lines[i]}: {what} timestamp {float(t[i])!r} does not come after the previous one "
                            f"({float(t[i - 1])!r} at line {lines[i - 1]}): timestamps out of order or repeated")


def check_gaps(t: np.ndarray, path: Path, lines: list[int], max_gap_s: float, setting: str) -> None:
    """No two consecutive samples further apart than ``max_gap_s``; the error names the line and the setting."""
    gaps = np.diff(t)
    if len(gaps) and gaps.max() > max_gap_s:
        i = int(np.argmax(gaps > max_gap_s)) + 1
        raise SequenceError(f"{path}:{lines[i]}: a gap of {gaps[i - 1]:.4f} s in the IMU samples (after line "
                            f"{lines[i - 1]}) is longer than {setting}={max_gap_s} s")


def natural_key(name: str) -> list:
    """Sort key that orders ``image_2`` before ``image_10``."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]
