"""One Xsens MT Manager text export (one sensor): read it into a :class:`SensorRecord`, or write one.

The formats are described in ``shared/notes/xsens-formats.md``: a ``//`` comment block (4/5-line MT Manager 4.x,
12-line MT Manager 2019-2022, old MTx ``// Sample rate:``), one line of column names, then one line per packet,
separated by TAB, ``,``, ``;`` or a single space (never runs of whitespace). Reading uses a fast path: a cheap
header parse in Python, a vectorised field-count check on the raw bytes, then ``pandas.read_csv`` with a fixed
float dtype on the data block. When pandas rejects a value, a slow line-by-line scan names the line and column.
"""

from __future__ import annotations

import csv
import io
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from imupipe.errors import XsensFormatError
from imupipe.io.atomic import atomic_path
from imupipe.rotations import matrix_from_xsens_euler_deg, matrix_from_xsens_mat_columns, wxyz_from_rotation

try:  # The fast path uses Arrow's strict CSV reader when available (it comes with rerun-sdk); pandas otherwise.
    import pyarrow as pa
    import pyarrow.csv as pa_csv
except ImportError:  # pragma: no cover - exercised only without pyarrow
    pa = None

#: MT Manager 4.x header (``// Update Rate`` line inserted when the rate is known).
_MT4_HEADER = (
    "// Start Time: Unknown",
    "// Filter Profile: human (46.1)",
    "// Option Flags: AHS Disabled ICC Disabled ",
    "// Firmware Version: 4.0.2",
)
_MT2022_HEADER = (
    "// General information: ",
    "//  MT Manager version: 2022.2.0 ",
    "//  XDA version: 2022.2.0 build 7381 rev 124627 built on 2023-07-19",
    "// Device information: ",
    "//  DeviceId: {device_id}",
    "//  ProductCode: MTW2-3A7G6",
    "//  Firmware Version: 4.4.0",
    "//  Hardware Version: 1.1.0",
    "// Device settings: ",
    "//  Filter Profile: human(46.1)",
    "//  Option Flags: Orientation Smoother Disabled, Position/Velocity Smoother Disabled, Continuous Zero "
    "Rotation Update Disabled, AHS Disabled, ICC Disabled",
)
_DEVICE_ID_IN_NAME = re.compile(r"_([0-9A-Fa-f]{8})$")
_SNIFF_BYTES = 1 << 16
_NON_SPACE = re.compile(rb"\S")
_RATE_VALUE = re.compile(r"^\s*([0-9]+(?:\.[0-9]*)?)\s*Hz\s*$", re.IGNORECASE)
_DELIMITERS = ("\t", ",", ";", " ")
_DELIMITER_NAMES = {"\t": "TAB", ",": "comma", ";": "semicolon", " ": "space"}


@dataclass(frozen=True)
class SensorRecord:
    """The content of one MT Manager export, as in the file (no resampling, no gap filling).

    Attributes:
        path: The file read.
        device_id: Xsens device ID (8 upper-case hex digits), from the file name suffix or the header.
        counter_raw: (N,) the 16-bit PacketCounter as written.
        counter: (N,) the same counters unwrapped (int64, strictly increasing, starting at ``counter_raw[0]``).
        columns: Column names as in the file (stripped), the counter first.
        data: Column name -> (N,) float values, NaN where the field was empty or ``NaN``.
        rate_hz: Rate stated in the header [Hz], or None.
        header: Header key -> value (keys stripped, up to the first ``:``; values stripped).
        header_layout: ``"mt4"`` (4/5 lines), ``"mt2022"`` (12 lines), ``"mtx"`` (``Sample rate``) or ``"none"``.
        header_global_frame: ``"ENU"``/``"NWU"``/... from ``// Coordinate system:``, or None.
        delimiter: The field separator found.
        acc_in_sensor_mps2: (N, 3) specific force [m/s^2] or None.
        gyr_in_sensor_rad_s: (N, 3) angular rate [rad/s] or None.
        mag_in_sensor_au: (N, 3) magnetic field [a.u., ~1] or None.
        global_from_sensor_quat_wxyz: (N, 4) on-board orientation (sensor -> global), scalar first, or None.
        orientation_source: ``"Quat"``, ``"Mat"`` or ``"Euler"``: which columns gave the orientation, or None.
        warnings: Human-readable remarks (e.g. the file name and the header disagree on the device ID).
    """

    path: str
    device_id: str
    counter_raw: np.ndarray
    counter: np.ndarray
    columns: tuple[str, ...]
    data: dict[str, np.ndarray]
    rate_hz: float | None = None
    header: dict[str, str] = field(default_factory=dict)
    header_layout: str = "none"
    header_global_frame: str | None = None
    delimiter: str = "\t"
    acc_in_sensor_mps2: np.ndarray | None = None
    gyr_in_sensor_rad_s: np.ndarray | None = None
    mag_in_sensor_au: np.ndarray | None = None
    global_from_sensor_quat_wxyz: np.ndarray | None = None
    orientation_source: str | None = None
    warnings: tuple[str, ...] = ()

    @property
    def n_rows(self) -> int:
        return int(self.counter.shape[0])

    @property
    def sample_time_fine(self) -> np.ndarray | None:
        """(N,) SampleTimeFine [0.1 ms ticks, 32-bit, wraps] or None when the column is absent."""
        return self.data.get("SampleTimeFine")


# ----------------------------------------------------------------------------------------------------- writing
def _format_column(values: np.ndarray, *, integer: bool) -> pd.Series:
    """Strings of one column: ``%.6f`` (or integers), empty where NaN."""
    v = np.asarray(values, dtype=float)
    finite = np.isfinite(v)
    out = np.full(v.shape, "", dtype=object)
    if integer:
        out[finite] = [str(int(x)) for x in v[finite]]
    else:
        out[finite] = np.char.mod("%.6f", v[finite])
    return pd.Series(out)


def write_mt_export(
    path: str | os.PathLike[str],
    *,
    device_id: str,
    counter: np.ndarray,
    columns: Mapping[str, np.ndarray],
    rate_hz: float | None = 100.0,
    header: Literal["mt4", "mt2022"] = "mt4",
    delimiter: str = "\t",
    coordinate_system: str | None = None,
) -> None:
    """Write one sensor's MT Manager text export as real files look, atomically.

    Args:
        path: Output file, conventionally ``<prefix>_<device_id>.txt``.
        device_id: 8 hex digits (written in the ``mt2022`` header).
        counter: (N,) unwrapped packet counters, strictly increasing; absent values are dropped packets. Written
            modulo 65536, zero-padded to 5 digits.
        columns: Xsens column name -> (N,) values in file order (``Acc_X``..., ``Gyr_X``..., ``Mag_X``...,
            ``Quat_q0``..``Quat_q3``, ``Mat[1][1]``..., ``Roll``/``Pitch``/``Yaw`` [deg]). NaN is written as an empty
            field. A ``SampleTimeFine`` entry (0.1 ms ticks) is written as integers; otherwise the column is empty.
        rate_hz: Rate for the ``// Update Rate:`` line of the ``mt4`` header [Hz]; None leaves the line out (the
            ``mt2022`` header never has one).
        header: ``"mt4"`` (5-line MT Manager 4.x block) or ``"mt2022"`` (12-line block with ``DeviceId``).
        delimiter: TAB, ``,``, ``;`` or a single space.
        coordinate_system: ``"ENU"``/``"NWU"``... written as ``// Coordinate system:`` (``mt2022`` only).

    Raises:
        ValueError: On inconsistent arguments (lengths, decreasing counters, unknown delimiter/header).
    """
    if delimiter not in _DELIMITERS:
        raise ValueError(f"delimiter must be one of {_DELIMITERS!r}, got {delimiter!r}")
    if header not in ("mt4", "mt2022"):
        raise ValueError(f"header must be 'mt4' or 'mt2022', got {header!r}")
    cnt = np.asarray(counter)
    if cnt.ndim != 1 or (cnt.size and (np.any(np.diff(cnt) <= 0) or cnt.min() < 0)):
        raise ValueError("counter must be a 1-D strictly increasing array of non-negative integers")
    names = [n for n in columns if n != "SampleTimeFine"]
    for name, vals in columns.items():
        if np.asarray(vals).shape != cnt.shape:
            raise ValueError(f"column {name!r} has shape {np.asarray(vals).shape}, expected {cnt.shape}")
        if name in ("PacketCounter", "Counter"):
            raise ValueError(f"column {name!r}: the counter is the `counter` argument")
        if delimiter in name or not name:
            raise ValueError(f"column name {name!r} is empty or contains the delimiter")
    if header == "mt4":
        lines = [_MT4_HEADER[0]]
        if rate_hz is not None:
            rate = float(rate_hz)
            lines.append(
                f"// Update Rate: {rate:.1f}Hz"
                if rate * 10 == round(rate * 10)
                else f"// Update Rate: {rate!r}Hz"
            )
        lines.extend(_MT4_HEADER[1:])
    else:
        lines = [h.format(device_id=device_id) for h in _MT2022_HEADER]
        if coordinate_system is not None:
            lines.append(f"// Coordinate system: {coordinate_system}")
    lines.append(delimiter.join(["PacketCounter", "SampleTimeFine", *names]))
    table = {
        "PacketCounter": pd.Series(np.char.mod("%05d", np.asarray(cnt, dtype=np.int64) % 65536)),
        "SampleTimeFine": (
            _format_column(np.asarray(columns["SampleTimeFine"], dtype=float) % 2**32, integer=True)
            if "SampleTimeFine" in columns
            else pd.Series([""] * cnt.size, dtype=object)
        ),
    }
    for name in names:
        table[name] = _format_column(np.asarray(columns[name]), integer=False)
    frame = pd.DataFrame(table)
    with atomic_path(path) as tmp, open(tmp, "w", encoding="ascii", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
        frame.to_csv(
            fh, sep=delimiter, header=False, index=False, quoting=csv.QUOTE_NONE, lineterminator="\n"
        )


# ----------------------------------------------------------------------------------------------------- columns
COUNTER_NAMES = ("PacketCounter", "Counter")
#: Column groups that must be complete when any member is present.
COLUMN_GROUPS: dict[str, tuple[str, ...]] = {
    "Acc": ("Acc_X", "Acc_Y", "Acc_Z"),
    "Gyr": ("Gyr_X", "Gyr_Y", "Gyr_Z"),
    "Mag": ("Mag_X", "Mag_Y", "Mag_Z"),
    "FreeAcc": ("FreeAcc_X", "FreeAcc_Y", "FreeAcc_Z"),
    "VelInc": ("VelInc_X", "VelInc_Y", "VelInc_Z"),
    "OriInc": ("OriInc_q0", "OriInc_q1", "OriInc_q2", "OriInc_q3"),
    "Quat": ("Quat_q0", "Quat_q1", "Quat_q2", "Quat_q3"),
    "Quat_wxyz": ("Quat_w", "Quat_x", "Quat_y", "Quat_z"),
    #: Column-major, as MT Manager writes it: Mat[1][1] Mat[2][1] Mat[3][1] Mat[1][2] ...
    "Mat": tuple(f"Mat[{r}][{c}]" for c in (1, 2, 3) for r in (1, 2, 3)),
    "Euler": ("Roll", "Pitch", "Yaw"),
}
_NA_VALUES = ["", "NaN", "nan", "-NaN", "-nan"]
#: Arrow's parse block [bytes] and threading: single-threaded measured faster on a loaded 2-CPU machine (and it
#: leaves the cores to ``imupipe batch`` workers).
_ARROW_BLOCK_BYTES = 1 << 20
_ARROW_THREADS = False


def orientation_wxyz(record: SensorRecord, source: str) -> np.ndarray:
    """(N, 4) sensor -> global quaternions (scalar first, w >= 0 for Mat/Euler) from one set of columns.

    Args:
        record: A record from :func:`read_export`.
        source: ``"Quat"`` (``Quat_q0..q3`` or ``Quat_w..z``), ``"Mat"`` (column-major ``Mat[r][c]``) or
            ``"Euler"`` (``Roll Pitch Yaw`` [deg], Z-Y'-X'').

    Raises:
        XsensFormatError: When the file has no such columns.
    """
    quat, _bad = _orientation(_group_blocks(record.data), source)
    if quat is None:
        raise XsensFormatError(
            f"{record.path}: no {source} orientation columns (columns: {', '.join(record.columns)})"
        )
    return quat


def _group_blocks(columns: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Column group -> (N, k) array of its members in ``COLUMN_GROUPS`` order, for the groups present."""
    return {
        g: np.column_stack([columns[m] for m in members])
        for g, members in COLUMN_GROUPS.items()
        if members[0] in columns
    }


def _orientation(blocks: Mapping[str, np.ndarray], source: str) -> tuple[np.ndarray | None, int | None]:
    """Quaternions from one column group, and the first row that is not a rotation (or None)."""
    if source == "Quat":
        quat = blocks.get("Quat", blocks.get("Quat_wxyz"))
        if quat is None:
            return None, None
        norm2 = np.einsum("ij,ij->i", quat, quat)
        bad = np.flatnonzero(np.abs(norm2 - 1.0) > 2e-2)  # NaN rows compare False
        return quat, (int(bad[0]) if bad.size else None)
    if source == "Mat" and "Mat" in blocks:
        mats = matrix_from_xsens_mat_columns(blocks["Mat"])
    elif source == "Euler" and "Euler" in blocks:
        angles = blocks["Euler"]
        mats = np.full((angles.shape[0], 3, 3), np.nan)
        ok = np.all(np.isfinite(angles), axis=1)
        mats[ok] = matrix_from_xsens_euler_deg(angles[ok, 0], angles[ok, 1], angles[ok, 2])
    else:
        return None, None
    quat = np.full((mats.shape[0], 4), np.nan)
    ok = np.all(np.isfinite(mats), axis=(1, 2))
    err = np.abs(np.einsum("nij,nkj->nik", mats[ok], mats[ok]) - np.eye(3)).max(axis=(1, 2), initial=0.0)
    det = np.linalg.det(mats[ok]) if ok.any() else np.ones(0)
    bad = np.flatnonzero(ok)[(err > 1e-2) | (det <= 0.0)]
    if bad.size:
        return quat, int(bad[0])
    if ok.any():
        quat[ok] = wxyz_from_rotation(Rotation.from_matrix(mats[ok]))
    return quat, None


# ----------------------------------------------------------------------------------------------------- reading
@dataclass(frozen=True)
class _Header:
    header: dict[str, str]
    layout: str
    rate_hz: float | None
    names: tuple[str, ...]
    delimiter: str
    names_line: int  # 1-based line number of the column names
    data_start: int  # byte offset of the first data line


def _parse_header(p: Path, raw: bytes) -> _Header:
    pos, line_no = 0, 0
    header: dict[str, str] = {}
    rate: float | None = None
    layout = "none"
    while True:
        line_no += 1
        end = raw.find(b"\n", pos)
        end = len(raw) if end < 0 else end
        line = raw[pos:end].decode("utf-8").rstrip("\r")
        pos = end + 1
        if not line.startswith("//"):
            if not line.strip() and pos < len(raw):
                continue  # blank line before the column names
            break
        key, _, value = line[2:].partition(":")
        key, value = key.strip(), value.strip()
        header[key] = value
        if key.lower() in ("update rate", "sample rate"):
            match = _RATE_VALUE.match(value)
            if match is None or float(match.group(1)) <= 0.0:
                raise XsensFormatError(f"{p}: line {line_no}: expected '// {key}: <rate>Hz', got {value!r}")
            rate = float(match.group(1))
            layout = "mt4" if key.lower() == "update rate" else "mtx"
        elif key in ("General information", "DeviceId") and layout == "none":
            layout = "mt2022"
        elif layout == "none":
            layout = "mt4"
    if pos > len(raw) and not line.strip():
        raise XsensFormatError(f"{p}: no column names line after the '//' header (expected PacketCounter...)")
    delimiter = next((d for d in _DELIMITERS if d in line.strip(" ")), " ")
    names = [n.strip() for n in line.split(delimiter)]
    if len(names) > 1 and names[-1] == "":
        names.pop()  # trailing delimiter
    for i, name in enumerate(names):
        if not name:
            raise XsensFormatError(f"{p}: line {line_no}: column {i + 1} has no name")
        if names.index(name) != i:
            raise XsensFormatError(f"{p}: line {line_no}: column name {name!r} appears twice")
    if not any(n in names for n in COUNTER_NAMES):
        shown = ", ".join(names[:6]) + (", ..." if len(names) > 6 else "")
        raise XsensFormatError(f"{p}: line {line_no}: no PacketCounter (or Counter) column; found {shown}")
    for group, members in COLUMN_GROUPS.items():
        have = [m for m in members if m in names]
        if have and len(have) != len(members):
            missing = [m for m in members if m not in names]
            raise XsensFormatError(
                f"{p}: line {line_no}: incomplete {group} columns: {', '.join(missing)} missing "
                f"while {', '.join(have)} present"
            )
    return _Header(header, layout, rate, tuple(names), delimiter, line_no, min(pos, len(raw)))


def _check_fields(p: Path, data: bytes, h: _Header, final_newline: bool) -> tuple[np.ndarray, bool]:
    """Vectorised field count per line: returns the 1-based line numbers of the data rows, and whether any line
    carries a trailing delimiter (one extra empty field)."""
    arr = np.frombuffer(data, dtype=np.uint8)
    ends = np.flatnonzero(arr == 10)
    starts = np.concatenate([[0], ends[:-1] + 1])
    has_cr = np.zeros(ends.shape, dtype=bool)
    nonempty = ends > starts
    has_cr[nonempty] = arr[ends[nonempty] - 1] == 13
    ends = ends - has_cr
    blank = ends <= starts
    delimiters = np.flatnonzero(arr == ord(h.delimiter))
    fields = np.searchsorted(delimiters, ends) - np.searchsorted(delimiters, starts) + 1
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
        sep = _DELIMITER_NAMES[h.delimiter]
        raise XsensFormatError(f"{p}: line {line_numbers[i]}: {k} {sep}-separated fields, expected {n}")
    return line_numbers[~blank], bool(trailing.any())


def _locate_bad_value(p: Path, data: bytes, h: _Header, line_numbers: np.ndarray) -> XsensFormatError | None:
    """Slow path after pandas refused the block: the first field that is not a number."""
    rows = [r for r in data.split(b"\n") if r.rstrip(b"\r")]
    for row, line_no in zip(rows, line_numbers, strict=False):
        for name, value in zip(h.names, row.rstrip(b"\r").decode("utf-8").split(h.delimiter), strict=False):
            if value.strip() in _NA_VALUES:
                continue
            try:
                float(value)
            except ValueError:
                return XsensFormatError(f"{p}: line {line_no}, column {name}: {value[:20]!r} is not a number")
    return None


def _read_block(p: Path, data: bytes, h: _Header, trailing: bool, lines: np.ndarray) -> dict[str, np.ndarray]:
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
            na_values=_NA_VALUES,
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
    return {name: frame[name].to_numpy() for name in h.names}


class _LineNumbers:
    """1-based file line numbers of the data rows (blank lines skipped), computed only when an error needs one."""

    def __init__(self, raw: bytes, h: _Header, known: np.ndarray | None = None) -> None:
        self._raw, self._h, self._known = raw, h, known

    def __getitem__(self, row: int) -> int:
        if self._known is None:
            data = self._raw[self._h.data_start :]
            arr = np.frombuffer(data if data.endswith(b"\n") else data + b"\n", dtype=np.uint8)
            ends = np.flatnonzero(arr == 10)
            starts = np.concatenate([[0], ends[:-1] + 1])
            nonblank = (ends - starts > 1) | ((ends > starts) & (arr[np.maximum(ends - 1, 0)] != 13))
            self._known = self._h.names_line + 1 + np.flatnonzero(nonblank)
        return int(self._known[row])


def _read_with_arrow(raw: bytes, h: _Header) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]] | None:
    """Strict parse of the data block (every line exactly the header's field count, every value a number, NaN
    or empty), or None when Arrow is unavailable or refuses the block."""
    if pa is None or (raw.find(b"\r", h.data_start) >= 0 and raw.count(b"\r") != raw.count(b"\r\n")):
        return None  # no Arrow, or a lone CR (Arrow would take it for a line break)
    try:
        table = pa_csv.read_csv(
            pa.py_buffer(memoryview(raw)[h.data_start :]),
            read_options=pa_csv.ReadOptions(
                column_names=list(h.names), block_size=_ARROW_BLOCK_BYTES, use_threads=_ARROW_THREADS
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
    for group, members in COLUMN_GROUPS.items():
        if members[0] not in h.names:
            continue
        block = np.empty((table.num_rows, len(members)))  # filled chunk by chunk: one copy, no stacking
        for j, member in enumerate(members):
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


def unwrap_counter(p: Path, raw: np.ndarray, lines: np.ndarray | _LineNumbers) -> np.ndarray:
    """Unwrap a 16-bit counter: a step is the difference modulo 65536 taken in [-32768, 32767]; it must be > 0.

    A drop of more than 32768 followed by counting upward is a wrap; a smaller drop (or a repeat) is an error.
    """
    step = ((np.diff(raw) + 32768) % 65536) - 32768
    bad = np.flatnonzero(step <= 0)
    if bad.size:
        i = int(bad[0])
        what = "repeats" if step[i] == 0 else "jumps backwards (not a 16-bit wrap)"
        raise XsensFormatError(
            f"{p}: line {lines[i + 1]}: PacketCounter {what}: {int(raw[i])} then {int(raw[i + 1])}"
        )
    return np.concatenate([raw[:1], raw[0] + np.cumsum(step)]).astype(np.int64)


def read_columns(path: str | os.PathLike[str]) -> tuple[str, ...]:
    """The column names of an export, from its header alone (the first 64 KiB are read).

    Raises:
        XsensFormatError: As :func:`read_export` for the header part.
    """
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            head = fh.read(_SNIFF_BYTES)
    except OSError as err:
        raise XsensFormatError(f"{p}: cannot read ({err.strerror})") from err
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as err:
        head = head[: err.start]  # a multi-byte character cut at the end of the sniffed block
    return _parse_header(p, head).names


def read_export(path: str | os.PathLike[str]) -> SensorRecord:
    """Read one MT Manager text export.

    Raises:
        XsensFormatError: One line naming the file (and line/column) on any departure from the format: empty or
            binary file, truncated last line, non-numeric value, incomplete column group, no counter column,
            counter out of 16-bit range or running backwards, no device ID, orientation that is not a rotation.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as err:
        raise XsensFormatError(f"{p}: cannot read ({err.strerror})") from err
    if not raw or raw.isspace():
        raise XsensFormatError(f"{p}: empty file, expected an MT Manager text export")
    nul = raw.find(0, 0, _SNIFF_BYTES)  # the rest is checked by the strict parse (NUL is not a number)
    if nul >= 0:
        raise XsensFormatError(f"{p}: binary data (NUL byte at {nul}), expected a text export")
    try:
        if not raw.isascii():
            raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise XsensFormatError(
            f"{p}: byte {err.start}: not UTF-8 text, expected an MT Manager text export"
        ) from err
    h = _parse_header(p, raw)
    if _NON_SPACE.search(raw, h.data_start) is None:
        raise XsensFormatError(f"{p}: no data rows after the column names (line {h.names_line})")
    parsed = _read_with_arrow(raw, h)
    lines = _LineNumbers(raw, h)
    if parsed is not None:
        values, blocks = parsed
    else:
        final_newline = raw.endswith(b"\n")
        data = raw[h.data_start :] + (b"" if final_newline else b"\n")
        line_numbers, trailing = _check_fields(p, data, h, final_newline)
        values = _read_block(p, data, h, trailing, line_numbers)
        lines = _LineNumbers(raw, h, line_numbers)
        blocks = _group_blocks(values)
    counter_name = next(n for n in COUNTER_NAMES if n in values)
    c = values[counter_name]
    bad = np.flatnonzero(~np.isfinite(c) | (c < 0) | (c > 65535) | (c != np.round(c)))
    if bad.size:
        i = int(bad[0])
        raise XsensFormatError(f"{p}: line {lines[i]}: {counter_name} must be an integer 0-65535, got {c[i]}")
    counter_raw = c.astype(np.int64)
    counter = unwrap_counter(p, counter_raw, lines)
    warnings: list[str] = []
    match = _DEVICE_ID_IN_NAME.search(p.stem)
    header_id = h.header.get("DeviceId", "").strip().upper() or None
    if match is not None:
        device_id = match.group(1).upper()
        if header_id is not None and header_id != device_id:
            warnings.append(f"{p.name}: file name says device {device_id}, header DeviceId says {header_id}")
    elif header_id is not None:
        device_id = header_id
    else:
        raise XsensFormatError(
            f"{p}: no device ID: expected a file name ending _<8 hex digits> or a '//  DeviceId:' header line"
        )
    quat, source = None, None
    for candidate in ("Quat", "Mat", "Euler"):
        q, bad_row = _orientation(blocks, candidate)
        if bad_row is not None:
            raise XsensFormatError(f"{p}: line {lines[bad_row]}: {candidate} columns are not a rotation")
        if q is not None and quat is None:
            quat, source = q, candidate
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
    )
