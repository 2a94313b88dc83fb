"""Input files read safely: regular files only, bounded in size, UTF-8 text without NUL, numeric CSV."""

from __future__ import annotations

import csv
import io
import os
import stat
from pathlib import Path

import numpy as np

from synth.errors import ProblemError

#: Largest data file read, bytes.
MAX_DATA_BYTES = 64 * 1024 * 1024


def read_text_file(path, what: str = "text file", max_bytes: int = MAX_DATA_BYTES) -> str:
    """The text of a regular UTF-8 file of at most ``max_bytes`` (a leading BOM dropped).

    A missing, special (FIFO, device, directory: refused before opening), oversized, binary or
    non-UTF-8 file is a one-line ProblemError naming it.
    """

    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise ProblemError(p, None, f"an existing {what}", "no such file") from None
    except OSError as err:
        raise ProblemError(p, None, f"a readable {what}", err.strerror or str(err)) from None
    except ValueError:  # a NUL character in the path
        raise ProblemError(repr(str(path))[:80], None, f"a {what} path", "a NUL character in it") from None
    if stat.S_ISDIR(st.st_mode):
        raise ProblemError(p, None, f"a {what}", "a directory")
    if not stat.S_ISREG(st.st_mode):
        raise ProblemError(p, None, f"a regular {what}", "a FIFO, socket or device")
    if st.st_size > max_bytes:
        raise ProblemError(p, None, f"a {what} of at most {max_bytes} bytes", f"{st.st_size} bytes")
    try:
        raw = p.read_bytes()
    except OSError as err:
        raise ProblemError(p, None, f"a readable {what}", err.strerror or str(err)) from None
    if b"\x00" in raw:
        raise ProblemError(p, None, f"a text {what}", "binary content")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise ProblemError(p, None, f"a UTF-8 {what}", f"undecodable bytes at offset {err.start}") from None


def read_numeric_csv(path, min_columns: int = 2, min_rows: int = 2, max_rows: int | None = None):
    """Read a CSV of numbers with an optional header row (``#`` lines are comments).

    Returns (header as lower-case names or None, data as a 2-D float array). Refused with a
    one-line ProblemError naming the file: a missing, special, binary or non-UTF-8 file, rows of
    different lengths, fewer than ``min_columns`` columns or ``min_rows`` rows, text or non-finite
    numbers in the data.
    """

    p = Path(path)
    text = read_text_file(p, "CSV file", MAX_DATA_BYTES)
    rows = []
    try:  # rows read one by one, so a file far beyond max_rows is refused before it is all in memory
        for r in csv.reader(io.StringIO(text)):
            if r and not r[0].lstrip().startswith("#"):
                rows.append(r)
                if max_rows is not None and len(rows) > max_rows + 1:
                    raise ProblemError(p, None, f"at most {max_rows} rows of data", f"more than {max_rows} rows")
    except csv.Error as err:  # a field beyond the csv module's limit (131,072 characters), a bad quote
        raise ProblemError(p, f"line {len(rows) + 1}", "CSV cells of numbers", str(err)[:80]) from None
    header = None
    if rows and not _is_number(rows[0][0]):
        header = [c.strip().lower() for c in rows[0]]
        rows = rows[1:]
    width = len(header) if header else (len(rows[0]) if rows else 0)
    if width < min_columns:
        raise ProblemError(p, "header" if header else None, f"at least {min_columns} columns", f"{width}")
    for n, r in enumerate(rows, 2 if header else 1):
        if len(r) != width:
            raise ProblemError(p, f"line {n}", f"{width} columns", f"{len(r)}")
    try:
        data = np.array([[float(x) for x in r] for r in rows], float).reshape(-1, width)
    except ValueError as err:
        raise ProblemError(p, None, "numbers below the header", str(err)[:80]) from None
    if not np.all(np.isfinite(data)):
        bad = int(np.argwhere(~np.isfinite(data))[0][0]) + (2 if header else 1)
        raise ProblemError(p, f"line {bad}", "finite numbers", "NaN or infinity")
    if len(data) < min_rows:
        raise ProblemError(p, None, f"at least {min_rows} rows of data", f"{len(data)}")
    return header, data


def _is_number(s) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False
