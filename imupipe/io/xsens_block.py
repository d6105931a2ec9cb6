"""The data block of an MT Manager export (the lines after the column names): a fast parser and a precise one.

Fast path: Arrow's strict CSV reader (it comes with rerun-sdk) with a fixed float dtype; it accepts a block only when
every line has exactly the header's field count and every value is a number, ``NaN`` or empty. Whatever it refuses
(or everything, without pyarrow) goes to the fallback: a vectorised field count on the raw bytes, then
``pandas.read_csv``, then, when pandas rejects a value, a line-by-line scan that names the line and column.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import re
from pathlib import Path

import numpy as np
import pandas as pd

from imupipe.errors import InputFormatError, XsensFormatError
from imupipe.io.record import signal_blocks
from imupipe.io.workers import beside
from imupipe.io.xsens_columns import COLUMN_GROUPS
from imupipe.io.xsens_header import DELIMITER_NAMES, ExportHeader, FileBytes

try:
    import pyarrow as pa
    import pyarrow.csv as pa_csv
except ImportError:  # pragma: no cover - exercised only without pyarrow
    pa = None

NA_VALUES = ["", "NaN", "nan", "-NaN", "-nan"]
_NON_SPACE = re.compile(rb"\S")
#: Arrow's parse block [bytes]: one block (one chunk per column) for files up to this size.
_ARROW_BLOCK_BYTES = 1 << 26
#: Arrow's block when it parses in its own threads [bytes]: pieces for its threads to share.
_ARROW_THREADED_BLOCK_BYTES = 1 << 23
#: Slice of a block compared at once by :func:`count_byte` [bytes]: its mask stays in the CPU cache.
_COUNT_SLICE_BYTES = 1 << 18
#: Blocks from this size [bytes] are counted in a thread beside pandas' parse (:func:`read_block_fast`).
_COUNT_BESIDE_BYTES = 1 << 20


def _line_bounds(arr: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""Start and end (index of the ``\n``) of every line of ``arr`` (bytes as uint8, ending with ``\n``)."""
    ends = np.flatnonzero(arr == 10)
    starts = np.empty_like(ends)
    starts[:1] = 0
    starts[1:] = ends[:-1] + 1
    return starts, ends


class LineNumbers:
    """1-based file line numbers of the data rows (blank lines skipped), computed only when an error needs one."""

    def __init__(self, raw: FileBytes, h: ExportHeader, known: np.ndarray | None = None) -> None:
        self._raw, self._h, self._known = raw, h, known

    def __getitem__(self, row: int) -> int:
        if self._known is None:
            data = self._raw[self._h.data_start : self._h.data_end]
            arr = np.frombuffer(data if data.endswith(b"\n") else data + b"\n", dtype=np.uint8)
            starts, ends = _line_bounds(arr)
            nonblank = (ends - starts > 1) | ((ends > starts) & (arr[np.maximum(ends - 1, 0)] != 13))
            self._known = self._h.names_line + 1 + np.flatnonzero(nonblank)
        return int(self._known[row])


def _only_crlf(raw: FileBytes) -> bool:
    """Every CR is part of a CRLF (a mapped file is not counted: it is read again as bytes)."""
    return isinstance(raw, bytes) and raw.count(b"\r") == raw.count(b"\r\n")


def read_with_arrow(
    raw: FileBytes, h: ExportHeader, *, threads: bool = False
) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]] | None:
    """Strict parse of the data block: (column name -> (N,) values, group -> (N, k) block), the columns of a group
    being views of its block and nothing referring to ``raw``; None when Arrow is unavailable or refuses the
    block.

    ``threads``: Arrow parses in its own thread pool, in blocks of :data:`_ARROW_THREADED_BLOCK_BYTES` (the
    values are the same; a file read alone on idle CPUs; off, one block in this thread, as when the files of a
    trial are read in threads of their own). Arrow allocates from its own memory pool, so its threads leave no
    malloc arenas behind (:data:`~imupipe.io.workers.LARGE_READ_BYTES`)."""
    if pa is None or (raw.find(b"\r", h.data_start) >= 0 and not _only_crlf(raw)):
        return None  # no Arrow, or a lone CR (Arrow would take it for a line break)
    try:
        table = pa_csv.read_csv(
            pa.py_buffer(memoryview(raw)[h.data_start : h.data_end]),
            read_options=pa_csv.ReadOptions(
                column_names=list(h.names),
                block_size=_ARROW_THREADED_BLOCK_BYTES if threads else _ARROW_BLOCK_BYTES,
                use_threads=threads,
            ),
            parse_options=pa_csv.ParseOptions(
                delimiter=h.delimiter, quote_char=False, ignore_empty_lines=True
            ),
            convert_options=pa_csv.ConvertOptions(
                column_types={n: pa.float64() for n in h.names},
                null_values=[""],  # Arrow reads NaN, nan, -nan itself
                strings_can_be_null=False,
            ),
        )
    except (pa.ArrowException, ValueError):
        return None  # the precise path names the line and column
    blocks: dict[str, np.ndarray] = {}
    columns: dict[str, np.ndarray] = {}
    groups = [(group, members) for group, members in COLUMN_GROUPS.items() if members[0] in h.names]
    store = signal_blocks(table.num_rows, [len(members) for _, members in groups])  # one buffer: huge pages
    for block, (group, members) in zip(store, groups, strict=True):
        for j, member in enumerate(members):  # filled chunk by chunk: one copy, no stacking
            row = 0
            for chunk in table.column(member).chunks:
                block[row : row + len(chunk), j] = chunk.to_numpy(zero_copy_only=False)
                row += len(chunk)
            columns[member] = block[:, j]
        blocks[group] = block
    for name in h.names:
        if name not in columns:
            columns[name] = np.asarray(table.column(name).to_numpy(), dtype=np.float64)
    return {n: columns[n] for n in h.names}, blocks


def _decimals(field: bytes) -> int:
    """Digits after the decimal point of a number as written (0 without a point; the exponent not counted)."""
    text = field.strip().lower().split(b"e")[0]
    point = text.find(b".")
    return len(text) - point - 1 if point >= 0 else 0


def _count_newlines(raw: FileBytes, start: int, end: int) -> int:
    count, pos = 0, raw.find(b"\n", start, end)
    while pos >= 0:
        count, pos = count + 1, raw.find(b"\n", pos + 1, end)
    return count


def _previous_line(raw: FileBytes, start: int, end: int) -> bytes | None:
    """The last non-blank line of ``raw[start:end]`` (which ends with a newline), CR stripped, or None."""
    pos = end - 1
    while pos > start:
        begin = max(raw.rfind(b"\n", start, pos) + 1, start)
        line = bytes(raw[begin:pos]).rstrip(b"\r")
        if line.strip():
            return line
        pos = begin - 1
    return None


def cut_last_line(raw: FileBytes, h: ExportHeader) -> tuple[int, int, str] | None:
    """The last data line when the file ends inside it, as (byte offset of its start, its 1-based line number,
    what shows the cut); None when the last line is complete.

    A file that does not end with a newline was cut while it was written when its last line has fewer fields than
    the column names, lost the trailing delimiter the line before it has, or ends in a number with fewer decimals
    than the same column on the line before (MT Manager writes fixed decimals: ``-0.48`` for ``-0.486764``). A last
    line without a final newline that shows none of these is complete and kept.
    """
    if h.data_end <= h.data_start or raw[h.data_end - 1 : h.data_end] == b"\n":
        return None
    start = max(raw.rfind(b"\n", h.data_start, h.data_end) + 1, h.data_start)
    last = bytes(raw[start : h.data_end]).rstrip(b"\r")
    if not last.strip():
        return None
    line_no = h.names_line + 1 + _count_newlines(raw, h.data_start, start)
    sep = h.delimiter.encode()
    n = len(h.names)
    fields = last.split(sep)
    if len(fields) < n:
        return start, line_no, f"{len(fields)} of {n} fields"
    previous = _previous_line(raw, h.data_start, start)
    if previous is None or len(fields) > n + 1:
        return None  # nothing to compare with; a line with too many fields is refused later
    before = previous.split(sep)
    if len(before) == n + 1 and before[-1] == b"" and not (len(fields) == n + 1 and fields[-1] == b""):
        return start, line_no, "no trailing delimiter where the line before has one"
    value, reference = fields[n - 1], before[n - 1] if len(before) >= n else b""
    if value.strip() and reference.strip() and _decimals(value) < _decimals(reference):
        column = h.names[n - 1]
        return (
            start,
            line_no,
            f"{column} {value.decode(errors='replace')!r} has fewer decimals than the line before",
        )
    return None


def check_fields(p: Path, data: bytes, h: ExportHeader, final_newline: bool) -> tuple[np.ndarray, bool]:
    """Vectorised field count per line: returns the 1-based line numbers of the data rows, and whether any line
    carries a trailing delimiter (one extra empty field)."""
    arr = np.frombuffer(data, dtype=np.uint8)
    starts, ends = _line_bounds(arr)
    has_cr = np.zeros(ends.shape, dtype=bool)
    nonempty = ends > starts
    has_cr[nonempty] = arr[ends[nonempty] - 1] == 13
    ends = ends - has_cr
    blank = ends <= starts
    # Delimiters per line: the delimiter mask summed over each line's bytes (its CR and LF are no delimiters), in
    # one pass; measured cheaper than locating every delimiter, or a numba loop.
    if starts.size:
        mask = (arr == ord(h.delimiter)).view(np.uint8)
        fields = np.add.reduceat(mask, starts, dtype=np.uint32).astype(np.int64) + 1
    else:
        fields = np.zeros(0, dtype=np.int64)
    n = len(h.names)
    last_is_delim = np.zeros(ends.shape, dtype=bool)
    last_is_delim[~blank] = arr[ends[~blank] - 1] == ord(h.delimiter)
    trailing = (fields == n + 1) & last_is_delim
    bad = np.flatnonzero(~blank & (fields != n) & ~trailing)
    line_numbers = h.names_line + 1 + np.arange(ends.size)
    if bad.size:
        i = int(bad[0])
        k = int(fields[i])
        if i == int(np.flatnonzero(~blank)[-1]) and not final_newline and k < n:
            raise XsensFormatError(
                f"{p}: line {line_numbers[i]}: truncated last line ({k} of {n} fields, no final newline)"
            )
        sep = DELIMITER_NAMES.get(h.delimiter, repr(h.delimiter))
        raise XsensFormatError(f"{p}: line {line_numbers[i]}: {k} {sep}-separated fields, expected {n}")
    return line_numbers[~blank], bool(trailing.any())


def _locate_bad_value(
    p: Path, data: bytes, h: ExportHeader, line_numbers: np.ndarray
) -> XsensFormatError | None:
    """Slow path after pandas refused the block: the first field that is not a number."""
    rows = [r for r in data.split(b"\n") if r.rstrip(b"\r")]
    for row, line_no in zip(rows, line_numbers, strict=False):
        for name, value in zip(h.names, row.rstrip(b"\r").decode("utf-8").split(h.delimiter), strict=False):
            if value.strip() in NA_VALUES:
                continue
            try:
                float(value)
            except ValueError:
                return XsensFormatError(f"{p}: line {line_no}, column {name}: {value[:20]!r} is not a number")
    return None


def read_with_pandas(p: Path, raw: bytes, h: ExportHeader) -> tuple[dict[str, np.ndarray], LineNumbers]:
    """Precise parse of the data block: column name -> (N,) values, and the line numbers of the rows.

    Raises:
        XsensFormatError: A line with the wrong field count (or truncated last line), a value that is not a
            number (line and column), stray characters.
    """
    data = raw[h.data_start : h.data_end]
    final_newline = data.endswith(b"\n")
    data += b"" if final_newline else b"\n"
    lines, trailing = check_fields(p, data, h, final_newline)
    names = list(h.names) + (["__trailing__"] if trailing else [])
    try:
        frame = pd.read_csv(
            io.BytesIO(data),
            sep=h.delimiter,
            header=None,
            names=names,
            usecols=list(h.names),
            dtype=np.float64,
            quoting=csv.QUOTE_NONE,
            keep_default_na=False,
            na_values=NA_VALUES,
            skip_blank_lines=True,
            engine="c",
        )
    except (ValueError, OverflowError, pd.errors.ParserError, UnicodeDecodeError) as err:
        located = _locate_bad_value(p, data, h, lines)
        raise (located or XsensFormatError(f"{p}: cannot parse the data rows ({err})")) from err
    if len(frame) != lines.size:
        raise XsensFormatError(
            f"{p}: {len(frame)} data rows parsed, {lines.size} lines found (stray characters)"
        )
    return {name: frame[name].to_numpy() for name in h.names}, LineNumbers(raw, h, lines)


def read_block_fast(
    raw: FileBytes,
    h: ExportHeader,
    *,
    decimal: str = ".",
    path: Path | None = None,
) -> pd.DataFrame | None:
    """Every column of the data block as pandas parses it (its own NA set, inferred types), when the parse proves
    the block well formed; None otherwise (the caller then checks each line and names the bad one).

    Proof: pandas refuses a row with more fields than columns, and the delimiter count of the block equals
    (columns - 1) per row only when no row has fewer. A trailing delimiter (an extra empty field, as old exports
    write) is allowed when the first row has one; the extra column must then be empty throughout.

    ``path``: the file ``raw`` was read from. When the block runs to its end and the file is not compressed,
    pandas reads the file itself (skipping the header's lines): its C reader parses a path 1.5-1.7x faster than
    the same bytes from memory. The proof still counts the delimiters of ``raw``.
    """
    head = bytes(raw[h.data_start : min(h.data_start + (1 << 16), h.data_end)])
    first = next((line.rstrip(b"\r") for line in head.split(b"\n") if line.strip()), b"")
    sep = h.delimiter.encode()
    trailing = first.endswith(sep) and first.count(sep) == len(h.names)
    names = list(h.names) + (["__trailing__"] if trailing else [])
    skiprows = 0
    source: io.BytesIO | str
    if path is not None and h.data_end == len(raw) and _plain_file_of(path, len(raw)):
        source, skiprows = str(path), bytes(raw[: h.data_start]).count(b"\n")
    elif isinstance(raw, bytes) and h.data_end == len(raw):
        source = io.BytesIO(raw)  # shares the bytes: no copy of the block
        source.seek(h.data_start)
    else:
        source = io.BytesIO(bytes(raw[h.data_start : h.data_end]))

    def parse() -> pd.DataFrame | None:
        try:
            return pd.read_csv(
                source,
                skiprows=skiprows,
                sep=h.delimiter,
                decimal=decimal,
                header=None,
                names=names,
                quoting=csv.QUOTE_NONE,
                skip_blank_lines=True,
                skipinitialspace=f"{h.delimiter} ".encode() in head,
                engine="c",
            )
        except (ValueError, OverflowError, pd.errors.ParserError, UnicodeDecodeError):
            return None

    def count() -> int:
        return count_byte(raw, h.data_start, h.data_end, sep[0])

    # A large block is counted while pandas parses it (numpy's compare releases the GIL): the count then costs
    # no wall time where pandas leaves a CPU idle (its serial phases).
    if h.data_end - h.data_start >= _COUNT_BESIDE_BYTES:
        frame, delimiters = beside(count, parse)
    else:
        frame = parse()
        delimiters = count() if frame is not None else 0
    if frame is None or delimiters != (len(names) - 1) * len(frame):
        return None
    if trailing:
        if not frame["__trailing__"].isna().all():
            return None
        frame = frame.drop(columns="__trailing__")
    return frame


def count_byte(raw: FileBytes, start: int, end: int, byte: int) -> int:
    """How many times ``byte`` occurs in ``raw[start:end]``: compared in slices of :data:`_COUNT_SLICE_BYTES`
    into one reused mask, so no mask of the whole block is allocated (a 34 MB block: 4 ms instead of 7 ms in
    memory, 10 ms instead of 12 ms mapped)."""
    arr = np.frombuffer(raw, dtype=np.uint8, count=end - start, offset=start)
    mask = np.empty(min(_COUNT_SLICE_BYTES, arr.size), dtype=bool)
    count = 0
    for i in range(0, arr.size, _COUNT_SLICE_BYTES):
        piece = arr[i : i + _COUNT_SLICE_BYTES]
        out = mask[: piece.size]
        np.equal(piece, byte, out=out)
        count += int(np.count_nonzero(out))
    return count


def _plain_file_of(path: Path, size: int) -> bool:
    """True when ``path`` is an uncompressed file of ``size`` bytes (the bytes a reader holds are the file's)."""
    try:
        return not path.name.lower().endswith(".gz") and path.stat().st_size == size
    except OSError:
        return False


def drop_cut_last_line(
    p: Path, raw: FileBytes, h: ExportHeader, error: type[XsensFormatError] | type[InputFormatError]
) -> tuple[ExportHeader, list[str]]:
    """The header with ``data_end`` before a cut last line (:func:`cut_last_line`) and the warning that names it;
    ``h`` and no warning when the last line is whole.

    Raises:
        error: The cut line is the only data row.
    """
    cut = cut_last_line(raw, h)
    if cut is None:
        return h, []
    start, line_no, why = cut
    if _NON_SPACE.search(bytes(raw[h.data_start : start])) is None:
        raise error(f"{p}: line {line_no}: the only data row is cut (no final newline, {why})")
    warning = f"{p}: line {line_no}: last line cut while written (no final newline, {why}): dropped"
    return dataclasses.replace(h, data_end=start), [warning]
