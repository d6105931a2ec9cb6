"""One Xsens MT Manager text export (one sensor): read it into a :class:`SensorRecord`, or write one.

The formats are described in ``shared/notes/xsens-formats.md``: a ``//`` comment block (4/5-line MT Manager 4.x,
12-line MT Manager 2019-2022, old MTx ``// Sample rate:``, bare ``Key: value`` lines, the Movella DOT preamble
``sep=,`` / ``DeviceTag:,<tag>``, whose angular rate is in deg/s and SampleTimeFine in us), one line of column
names, then one line per packet,
separated by TAB, ``,``, ``;`` or a single space (never runs of whitespace). The jobs live beside this module:
:mod:`~imupipe.io.xsens_header` (comment block, column names), :mod:`~imupipe.io.xsens_block` (the fast Arrow and the
precise pandas parsers of the data rows), :mod:`~imupipe.io.xsens_columns` (column groups, on-board orientation),
:mod:`~imupipe.io.sync` (16-bit counter unwrap) and :mod:`~imupipe.io.xsens_write` (the writer).
"""

from __future__ import annotations

import gzip
import os
import re
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from imupipe.errors import XsensFormatError
from imupipe.io.plausible import mask_record
from imupipe.io.record import SensorRecord
from imupipe.io.sync import counter_from_column, unwrap_counter
from imupipe.io.workers import LARGE_READ_BYTES, map_ordered, worker_count
from imupipe.io.xsens_block import LineNumbers, drop_cut_last_line, read_with_arrow, read_with_pandas
from imupipe.io.xsens_columns import (
    COLUMN_GROUPS,
    COUNTER_NAMES,
    ORIENTATION_SOURCES,
    group_blocks,
    orientation_from_blocks,
)
from imupipe.io.xsens_header import (
    SNIFF_BYTES,
    ExportHeader,
    FileBytes,
    map_file,
    parse_header,
    read_bytes,
    read_columns,
)
from imupipe.io.xsens_write import write_mt_export

__all__ = [
    "COLUMN_GROUPS",
    "COUNTER_NAMES",
    "SensorRecord",
    "orientation_wxyz",
    "read_columns",
    "read_export",
    "read_exports",
    "unwrap_counter",
    "write_mt_export",
]

_DEVICE_ID_IN_NAME = re.compile(r"_([0-9A-Fa-f]{8})$")
#: Movella DOT file names: ``<tag>_<12 hex digits of the MAC address>_<date>_<time>``.
_DOT_ADDRESS_IN_NAME = re.compile(r"_([0-9A-Fa-f]{12})_")
#: Movella DOT exports: SampleTimeFine in microseconds, angular rate in deg/s.
_DOT_TICKS_PER_S = 1_000_000.0
_NON_SPACE = re.compile(rb"\S")
_NOT_IN_NAME = re.compile(r"[^A-Za-z0-9_.-]+")
_TEXT_SUFFIXES = (".txt", ".csv", ".tsv")


def orientation_wxyz(record: SensorRecord, source: str) -> np.ndarray:
    """(N, 4) sensor -> global quaternions (scalar first, w >= 0 for Mat/Euler) from one set of columns.

    Args:
        record: A record from :func:`read_export`.
        source: ``"Quat"`` (``Quat_q0..q3`` or ``Quat_w..z``), ``"Mat"`` (column-major ``Mat[r][c]``) or
            ``"Euler"`` (``Roll Pitch Yaw`` [deg], Z-Y'-X'').

    Raises:
        XsensFormatError: When the file has no such columns.
    """
    quat, _bad = orientation_from_blocks(group_blocks(record.data), source)
    if quat is None:
        raise XsensFormatError(
            f"{record.path}: no {source} orientation columns (columns: {', '.join(record.columns)})"
        )
    return quat


def _require_utf8(p: Path, raw: bytes, start: int = 0) -> None:
    """Raise when ``raw[start:]`` is not UTF-8 (the ``//`` comments before ``start`` may be anything)."""
    body = raw[start:]
    if body.isascii():
        return
    try:
        body.decode("utf-8")
    except UnicodeDecodeError as err:
        raise XsensFormatError(
            f"{p}: byte {start + err.start}: not UTF-8 text, expected an MT Manager text export"
        ) from err


def _comment_block_end(raw: bytes) -> int:
    """Byte offset just past the leading ``//`` lines (whose bytes need not be UTF-8)."""
    pos = 0
    while raw.startswith(b"//", pos):
        end = raw.find(b"\n", pos)
        if end < 0:
            return len(raw)
        pos = end + 1
    return pos


def file_stem(p: Path) -> str:
    """The file name without ``.gz`` and a ``.txt``/``.csv``/``.tsv`` suffix (``walking_lowerLeg.txt.gz`` ->
    ``walking_lowerLeg``)."""
    name = p.name[:-3] if p.name.lower().endswith(".gz") else p.name
    for suffix in _TEXT_SUFFIXES:
        if name.lower().endswith(suffix):
            return name[: -len(suffix)]
    return name


def _device_id(p: Path, h: ExportHeader) -> tuple[str, str, list[str]]:
    """The device ID and where it came from: the file name suffix, else the header, else the file stem (any
    character that cannot stand in an OpenSense column name replaced by ``_``); a warning when name and header
    disagree."""
    stem = file_stem(p)
    match = _DEVICE_ID_IN_NAME.search(stem)
    header_id = h.header.get("DeviceId", "").strip().upper() or None
    if h.layout == "dot":
        address = _DOT_ADDRESS_IN_NAME.search(stem + "_")
        if address is not None:
            return address.group(1).upper(), "file name", []
        tag = _NOT_IN_NAME.sub("_", h.header.get("DeviceTag", "")).strip("_")
        if tag:
            return tag, "header", []
    if match is not None:
        device_id = match.group(1).upper()
        if header_id is not None and header_id != device_id:
            return (
                device_id,
                "file name",
                [f"{p.name}: file name says device {device_id}, header DeviceId says {header_id}"],
            )
        return device_id, "file name", []
    if header_id is not None:
        return header_id, "header", []
    return _NOT_IN_NAME.sub("_", stem).strip("_") or "sensor", "file stem", []


def read_file_bytes(p: Path) -> bytes:
    """The file's bytes, decompressed when its name ends ``.gz``.

    Raises:
        XsensFormatError: The file cannot be read, or is not a whole gzip stream.
    """
    raw = read_bytes(p)
    if not p.name.lower().endswith(".gz"):
        return raw
    try:
        return gzip.decompress(raw)
    except (OSError, EOFError, zlib.error) as err:
        raise XsensFormatError(f"{p}: not a complete gzip file ({err})") from err


def map_or_read_file(p: Path) -> FileBytes:
    """The file mapped read-only (:func:`~imupipe.io.xsens_header.map_file`: no copy of it in memory) when it is a
    plain, non-empty file; otherwise its bytes (:func:`read_file_bytes`: decompressed ``.gz``, every error named).

    A mapped 34 MB table is checked in 10 ms where reading it first costs 25 ms; the map goes with the last
    reference to it. A file truncated while it is mapped and read ends the process with SIGBUS: recordings are
    finished files.
    """
    if not p.name.lower().endswith(".gz"):
        mapped = map_file(p)
        if mapped is not None:
            return mapped
    return read_file_bytes(p)


def read_export(path: str | os.PathLike[str], *, arrow_threads: bool = False) -> SensorRecord:
    """Read one MT Manager text export (``arrow_threads``: Arrow parses it in its own threads, see
    :func:`~imupipe.io.xsens_block.read_with_arrow`; the record is the same).

    The file may be gzip-compressed (``.txt.gz``). A last line cut while the file was written (no final newline)
    is dropped with a warning naming the line; rows with an impossible value (:mod:`~imupipe.io.plausible`) are
    masked (NaN, listed in ``masked_rows``) with a warning. Without a device ID in the file name
    (``_<8 hex digits>``) or the header, the sensor is named after the file stem (``device_id_source``).

    Raises:
        XsensFormatError: One line naming the file (and line/column) on any departure from the format: empty or
            binary file, a cut only data row, non-numeric value, incomplete column group, no counter column,
            counter out of 16-bit range or running backwards, orientation columns that are mostly not rotations.
    """
    p = Path(path)
    gzipped = p.name.lower().endswith(".gz")
    fast = None if gzipped else _read_mapped(p, arrow_threads)
    if fast is not None:
        return fast
    raw = read_file_bytes(p)
    if not raw or raw.isspace():
        raise XsensFormatError(f"{p}: empty file, expected an MT Manager text export")
    nul = raw.find(0, 0, SNIFF_BYTES)  # the rest is checked by the strict parse (NUL is not a number)
    if nul >= 0:
        raise XsensFormatError(f"{p}: binary data (NUL byte at {nul}), expected a text export")
    try:
        record = _read_text(p, raw, arrow_threads)
    except (XsensFormatError, UnicodeDecodeError) as err:
        # A file that reads is valid UTF-8 past its comments (names decoded, data all numbers), so the text check
        # is needed only here; a file that is not text is reported as such, whatever else is wrong with it.
        _require_utf8(p, raw, _comment_block_end(raw))
        if isinstance(err, UnicodeDecodeError):  # pragma: no cover - the check above raises first
            raise XsensFormatError(f"{p}: not UTF-8 text, expected an MT Manager text export") from err
        raise
    assert record is not None  # bytes are never refused: the pandas path reads them or raises
    return record


def read_exports(paths: Sequence[str | os.PathLike[str]]) -> list[SensorRecord]:
    """:func:`read_export` of each file, in the order given, read in threads (:mod:`~imupipe.io.workers`: Arrow's
    parse and most of numpy's work release the GIL), as ``pandas.read_csv`` parses with threads of its own. When
    the files together exceed :data:`~imupipe.io.workers.LARGE_READ_BYTES` they are read one after the other in
    this thread, each parsed by Arrow in its own threads (whose memory pool keeps no malloc arenas): the parse
    stays parallel and its cost linear in the recording's length. Each file is read alone, so the records are
    those of one thread.

    Raises:
        XsensFormatError: As :func:`read_export`, for the first file in ``paths`` that fails.
    """
    n_bytes = sum(_size_bytes(p) for p in paths)
    if n_bytes > LARGE_READ_BYTES:
        arrow_threads = worker_count(2) > 1
        return [read_export(p, arrow_threads=arrow_threads) for p in paths]
    return map_ordered(read_export, paths, n_bytes=n_bytes)


def _size_bytes(path: str | os.PathLike[str]) -> int:
    """The file's size [bytes], 0 when it cannot be read (reading it names the problem)."""
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


def _read_mapped(p: Path, arrow_threads: bool) -> SensorRecord | None:
    """The fast path on the file mapped into memory (no copy of it): header, Arrow parse and checks. None when
    the file cannot be mapped or anything is off (including errors): :func:`read_export` then reads it again as
    bytes, so that every error is found and worded in one place. The map goes with the last reference to it; the
    record holds none (Arrow copies what it parses). A file truncated while it is parsed ends the process with
    SIGBUS: exports are finished files."""
    raw = map_file(p)
    if raw is None or raw.find(b"\0", 0, SNIFF_BYTES) >= 0 or _NON_SPACE.search(raw) is None:
        return None
    try:
        return _read_text(p, raw, arrow_threads)
    except (XsensFormatError, UnicodeDecodeError):
        return None


def _read_text(p: Path, raw: FileBytes, arrow_threads: bool = False) -> SensorRecord | None:
    """The record, or None when ``raw`` is a mapped file that Arrow refused (read it again as bytes)."""
    h = parse_header(p, raw)
    h, warnings = drop_cut_last_line(p, raw, h, XsensFormatError)
    if _NON_SPACE.search(raw, h.data_start, h.data_end) is None:
        raise XsensFormatError(f"{p}: no data rows after the column names (line {h.names_line})")
    parsed = read_with_arrow(raw, h, threads=arrow_threads)
    if parsed is not None:
        values, blocks = parsed
        lines = LineNumbers(raw, h)
    elif not isinstance(raw, bytes):
        return None
    else:
        _require_utf8(p, raw, h.data_start)
        values, lines = read_with_pandas(p, raw, h)
        blocks = group_blocks(values)
    counter_name = next(n for n in COUNTER_NAMES if n in values)
    counter_raw, counter = counter_from_column(p, counter_name, values[counter_name], lines)
    device_id, id_source, id_warnings = _device_id(p, h)
    warnings += id_warnings
    quat, source, quat_bad = None, None, np.zeros(0, dtype=np.intp)
    for candidate in ORIENTATION_SOURCES:
        q, bad = orientation_from_blocks(blocks, candidate)
        if q is None or quat is not None:
            continue
        quat, source, quat_bad = q, candidate, bad
        finite = int(np.sum(np.all(np.isfinite(q), axis=1))) + bad.size
        if bad.size and 2 * bad.size >= finite:
            raise XsensFormatError(
                f"{p}: line {lines[int(bad[0])]}: {candidate} columns are not a rotation ({bad.size} of {finite} rows)"
            )
    dot = h.layout == "dot"
    if dot and "Gyr" in blocks:
        blocks["Gyr"] = np.radians(blocks["Gyr"])  # DOT writes deg/s; the columns in ``data`` stay as written
    signal_blocks: dict[str, np.ndarray] = {g: blocks[g] for g in ("Acc", "Gyr", "Mag") if g in blocks}
    masked_rows, mask_warnings = mask_record(
        p,
        signal_blocks,
        quat,
        quat_bad,
        lines.__getitem__,
        who=f"{source} columns: " if quat_bad.size else "",
    )
    warnings += mask_warnings
    frame_value = h.header.get("Coordinate system", "").strip().upper() or None
    return SensorRecord(
        path=str(p),
        device_id=device_id,
        counter_raw=counter_raw,
        counter=counter,
        columns=h.names,
        data=values,
        rate_hz=h.rate_hz,
        header=h.header,
        header_layout=h.layout,
        header_global_frame=frame_value,
        delimiter=h.delimiter,
        acc_in_sensor_mps2=blocks.get("Acc"),
        gyr_in_sensor_rad_s=blocks.get("Gyr"),
        mag_in_sensor_au=blocks.get("Mag"),
        global_from_sensor_quat_wxyz=quat,
        orientation_source=source,
        warnings=tuple(warnings),
        device_id_source=id_source,
        rate_source="header" if h.rate_hz is not None else None,
        masked_rows=masked_rows,
        sample_time_fine_hz=_DOT_TICKS_PER_S if dot else 10_000.0,
    )
