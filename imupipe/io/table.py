"""Column-mapped tables of any vendor (Shimmer, Delsys, APDM, Noraxon, Movella DOT, phones): one record per sensor.

The layout (:class:`~imupipe.io.table_layout.TableLayout`) names each sensor's columns, units and per-axis signs.
Any single-character delimiter and a ``.`` or ``,`` decimal mark; a preamble of ``skip_rows`` lines; gzip files.
Sample instants come from a time column (the rate is measured on it when not given, with its jitter reported) or a
counter column; either becomes the integer counter every sensor of the trial shares, so that the synchronisation of
:func:`imupipe.io.trial.synchronise` applies unchanged. Rows where all of a sensor's columns are empty are absent
samples of that sensor (dropped packets); impossible values are masked (:mod:`~imupipe.io.plausible`).
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from imupipe.errors import InputFormatError, XsensFormatError
from imupipe.io.plausible import mask_record, unit_quaternion_check
from imupipe.io.record import PlacedSignals, SensorRecord, signal_blocks
from imupipe.io.table_layout import (
    ACC_UNITS,
    GYR_UNITS,
    MAG_UNITS,
    TIME_UNITS,
    TableLayout,
    TableSensor,
    validate_layout,
)
from imupipe.io.timebase import Lines, counters_from_time, measure_rate
from imupipe.io.workers import map_ordered
from imupipe.io.xsens_block import LineNumbers, check_fields, drop_cut_last_line, read_block_fast
from imupipe.io.xsens_header import ExportHeader, FileBytes
from imupipe.io.xsens_text import map_or_read_file

__all__ = ["read_table", "validate_layout"]

_NA = ["", "NaN", "nan", "-NaN", "-nan", "NA", "n/a", "N/A", "NULL", "null", "None", "#N/A", "<NA>"]
_SNIFF = ("\t", ";", ",", " ")
_NON_SPACE = re.compile(rb"\S")


@dataclass(frozen=True)
class _Parsed:
    path: Path
    names: tuple[str, ...]
    delimiter: str
    values: dict[str, np.ndarray]
    lines: LineNumbers  # 1-based line number of each data row, computed when a message needs one
    warnings: tuple[str, ...]


def _line_end(raw: FileBytes, pos: int) -> int:
    end = raw.find(b"\n", pos)
    return len(raw) if end < 0 else end


def _names_line(p: Path, raw: FileBytes, layout: TableLayout) -> tuple[int, int, str]:
    """(1-based line number of the column names, byte offset after them, the line)."""
    pos, line_no = 0, 0
    for _ in range(layout.skip_rows):
        if pos >= len(raw):
            raise InputFormatError(f"{p}: fewer lines than input.table.skip_rows = {layout.skip_rows}")
        pos, line_no = _line_end(raw, pos) + 1, line_no + 1
    while pos < len(raw) and not raw[pos : _line_end(raw, pos)].strip():
        pos, line_no = _line_end(raw, pos) + 1, line_no + 1
    if pos >= len(raw):
        raise InputFormatError(
            f"{p}: no column names after line {line_no} (input.table.skip_rows = {layout.skip_rows})"
        )
    end = _line_end(raw, pos)
    try:
        line = raw[pos:end].decode("utf-8-sig").rstrip("\r")
    except UnicodeDecodeError as err:
        raise InputFormatError(
            f"{p}: line {line_no + 1}: column names are not UTF-8 text (byte {pos + err.start})"
        ) from err
    return line_no + 1, min(end + 1, len(raw)), line


def _locate_bad_value(
    p: Path,
    data: bytes,
    names: Sequence[str],
    delimiter: str,
    decimal: str,
    wanted: set[str],
    lines: np.ndarray,
) -> str | None:
    rows = [r for r in data.split(b"\n") if r.rstrip(b"\r").strip()]
    for row, line_no in zip(rows, lines, strict=False):
        text = row.rstrip(b"\r").decode("utf-8", errors="replace")
        for name, value in zip(names, text.split(delimiter), strict=False):
            if name not in wanted or value.strip() in _NA:
                continue
            try:
                float(value.replace(decimal, ".") if decimal != "." else value)
            except ValueError:
                return f"{p}: line {line_no}, column {name}: {value[:20]!r} is not a number"
    return None


def _parse(p: Path, layout: TableLayout, wanted: list[str]) -> _Parsed:
    raw = map_or_read_file(p)
    if _NON_SPACE.search(raw) is None:
        raise InputFormatError(f"{p}: empty file, expected a table with column names")
    names_line, data_start, line = _names_line(p, raw, layout)
    delimiter = layout.delimiter or next((d for d in _SNIFF if d in line.strip(" ")), ",")
    names = [n.strip().strip('"').strip() for n in line.split(delimiter)]
    if len(names) > 1 and names[-1] == "":
        names.pop()
    seen: set[str] = set()
    for i, name in enumerate(names):
        if not name:
            raise InputFormatError(f"{p}: line {names_line}: column {i + 1} has no name")
        if name in seen and name in wanted:
            raise InputFormatError(f"{p}: line {names_line}: column name {name!r} appears twice")
        seen.add(name)
    missing = [c for c in wanted if c not in names]
    if missing:
        shown = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
        raise InputFormatError(
            f"{p}: line {names_line}: no column {missing[0]!r} (delimiter {delimiter!r}; columns: {shown})"
        )
    h = ExportHeader({}, "table", None, tuple(names), delimiter, names_line, data_start, len(raw))
    h, warnings = drop_cut_last_line(p, raw, h, InputFormatError)
    if _NON_SPACE.search(raw, h.data_start, h.data_end) is None:
        raise InputFormatError(f"{p}: no data rows after the column names (line {names_line})")
    fast = read_block_fast(raw, h, decimal=layout.decimal, path=p)
    kinds = dict(zip(fast.columns, (d.kind for d in fast.dtypes), strict=True)) if fast is not None else {}
    if fast is not None and all(
        kinds[c] in "fiu" for c in wanted
    ):  # the dtypes at once: no Series per column
        values = {c: fast[c].to_numpy(dtype=np.float64) for c in wanted}
        return _Parsed(p, tuple(names), delimiter, values, LineNumbers(raw, h), tuple(warnings))
    data = raw[h.data_start : h.data_end]
    if not data.endswith(b"\n"):
        data += b"\n"
    try:
        lines, trailing = check_fields(p, data, h, final_newline=True)
    except XsensFormatError as err:
        raise InputFormatError(str(err)) from err
    columns = list(names) + (["__trailing__"] if trailing else [])
    try:
        # pandas' own NA set (it holds every spelling of _NA) and type inference: measured faster than a custom
        # NA list or a forced float dtype; a column that is not all numbers is located below.
        frame = pd.read_csv(
            io.BytesIO(data),
            sep=delimiter,
            decimal=layout.decimal,
            header=None,
            names=columns,
            usecols=wanted,
            quoting=csv.QUOTE_NONE,
            skip_blank_lines=True,
            skipinitialspace=f"{delimiter} ".encode() in data[: 1 << 16],
            engine="c",
        )
    except (ValueError, OverflowError, pd.errors.ParserError, UnicodeDecodeError) as err:
        located = _locate_bad_value(p, data, names, delimiter, layout.decimal, set(wanted), lines)
        raise InputFormatError(located or f"{p}: cannot parse the data rows ({err})") from err
    if any(frame[c].dtype.kind not in "fiu" for c in wanted):
        located = _locate_bad_value(p, data, names, delimiter, layout.decimal, set(wanted), lines)
        raise InputFormatError(located or f"{p}: a column of {', '.join(wanted)} is not all numbers")
    if len(frame) != lines.size:
        raise InputFormatError(
            f"{p}: {len(frame)} data rows parsed, {lines.size} lines found (stray characters)"
        )
    values = {c: frame[c].to_numpy(dtype=np.float64) for c in wanted}
    return _Parsed(p, tuple(names), delimiter, values, LineNumbers(raw, h, lines), tuple(warnings))


def _triad(
    out: np.ndarray,
    values: dict[str, np.ndarray],
    cols: tuple[str, ...],
    sign: tuple[float, ...],
    scale: float,
    rows: np.ndarray | slice,
) -> np.ndarray:
    """``out`` (N, k) filled with the columns at ``rows`` (row indices, or a slice), each times its sign and the
    unit's scale: one pass per column (gathered or sliced, times the factor, into the block)."""
    for j, c in enumerate(cols):
        column = values[c][rows]
        factor = float(sign[j]) * scale
        if factor != 1.0:
            np.multiply(column, factor, out=out[:, j])
        else:
            out[:, j] = column
    return out


def _record(
    parsed: _Parsed,
    s: TableSensor,
    layout: TableLayout,
    counter: np.ndarray,
    rate_hz: float | None,
    rate_source: str | None,
    timing: dict[str, float],
    file_warnings: tuple[str, ...],
    placed: bool,
) -> SensorRecord:
    """One sensor's record; its signals on the counter axis (``placed`` asked and its rows, from its first to its
    last sample, consecutive counters) or per row."""
    p, values = parsed.path, parsed.values
    empty = np.isnan(values[s.columns()[0]])
    for c in s.columns()[1:]:
        empty &= np.isnan(values[c])
    if empty.all():
        raise InputFormatError(
            f"{p}: sensor {s.name}: every row of its columns ({', '.join(s.columns())}) is empty"
        )
    present = np.flatnonzero(~empty) if empty.any() else None  # None: every row
    r0 = int(present[0]) if present is not None else 0
    r1 = int(present[-1]) + 1 if present is not None else empty.size
    # Placed: block row i = file row r0 + i (counters increase: consecutive iff the span matches); else block row
    # i = file row present[i].
    on_axis = placed and int(counter[r1 - 1]) - int(counter[r0]) == r1 - 1 - r0
    rows: np.ndarray | slice = slice(r0, r1) if on_axis or present is None else present
    streams = [
        (name, cols, sign, scale)
        for name, cols, sign, scale in (
            ("Acc", s.acc, s.acc_sign, ACC_UNITS[layout.acc_unit]),
            ("Gyr", s.gyr, s.gyr_sign, GYR_UNITS[layout.gyr_unit]),
            ("Mag", s.mag, s.mag_sign, MAG_UNITS[layout.mag_unit]),
            ("Quat", s.quat_wxyz, (1.0, 1.0, 1.0, 1.0), 1.0),
        )
        if cols
    ]
    size = r1 - r0 if on_axis or present is None else present.size
    store = signal_blocks(size, [len(cols) for _, cols, _, _ in streams])
    blocks = {
        name: _triad(out, values, cols, sign, scale, rows)
        for out, (name, cols, sign, scale) in zip(store, streams, strict=True)
    }

    def line_of(row: int) -> int:
        return parsed.lines[r0 + row if on_axis or present is None else int(present[row])]

    quat = blocks.pop("Quat", None)
    bad = unit_quaternion_check(
        quat,
        lambda row: f"{p}: line {line_of(row)}",
        f"sensor {s.name}: columns {', '.join(s.quat_wxyz)} are not a unit quaternion",
    )
    labels = {"Acc": s.acc, "Gyr": s.gyr, "Mag": s.mag}
    masked_rows, warnings = mask_record(
        p, blocks, quat, bad, line_of, who=f"sensor {s.name}: ", labels=labels
    )
    clock = layout.time_column or layout.counter_column
    kept = counter if present is None else counter[present]
    signals = {"Acc": blocks.get("Acc"), "Gyr": blocks.get("Gyr"), "Mag": blocks.get("Mag"), "Quat": quat}
    on: PlacedSignals | None = None
    if on_axis:
        if present is not None:  # masked rows as rows of the record (its present rows)
            masked_rows = np.searchsorted(present, r0 + masked_rows).astype(np.intp)
        on = PlacedSignals(int(counter[r0]), signals["Acc"], signals["Gyr"], signals["Mag"], signals["Quat"])
        signals = dict.fromkeys(signals)
    return SensorRecord(
        path=str(p),
        device_id=s.name,
        counter_raw=kept,
        counter=kept,
        columns=(clock, *s.columns()),
        data={},
        rate_hz=rate_hz,
        header={},
        header_layout="table",
        delimiter=parsed.delimiter,
        acc_in_sensor_mps2=signals["Acc"],
        gyr_in_sensor_rad_s=signals["Gyr"],
        mag_in_sensor_au=signals["Mag"],
        global_from_sensor_quat_wxyz=signals["Quat"],
        orientation_source="Quat" if quat is not None else None,
        warnings=(*file_warnings, *warnings),
        device_id_source="table",
        counter_wraps=False,
        rate_source=rate_source,
        timing=timing,
        masked_rows=masked_rows,
        placed=on,
    )


def read_table(
    source: Path, layout: TableLayout, *, rate_hz: float | None = None, placed: bool = False
) -> list[SensorRecord]:
    """One :class:`SensorRecord` per sensor of ``layout``, on one counter axis shared by every file.

    Args:
        source: The table (when no sensor names a ``file``), or the folder the sensors' files are relative to.
        layout: Columns, units, signs, delimiter, decimal mark, time or counter column.
        rate_hz: Sample rate [Hz]; None: measured on the time column (``rate_source`` ``"time column"``, with
            ``timing`` ``jitter_rms_s`` / ``jitter_max_s``); required with a counter column.
        placed: Records for the synchronisation: a sensor whose rows between its first and last sample are
            consecutive counters gets its signals on the counter axis (:class:`~imupipe.io.record.PlacedSignals`,
            one pass per column) instead of per row.

    Raises:
        InputFormatError: A bad layout (:func:`validate_layout`), a missing file or column (naming the file, the
            line and the columns found), a value that is not a number (line and column), a time column that is
            empty, not increasing or too irregular for one rate (naming the line).
    """
    validate_layout(layout)
    src = Path(source)
    rate: float | None
    rate_source: str | None
    by_file: dict[Path, list[TableSensor]] = {}
    for s in layout.sensors:
        if s.file:
            base = src if src.is_dir() else src.parent
            path = base / s.file
        elif src.is_dir():
            raise InputFormatError(
                f"input.table.sensors.{s.name}.file: {src} is a folder; name the sensor's file"
            )
        else:
            path = src
        by_file.setdefault(path, []).append(s)
    clock = layout.time_column or layout.counter_column
    parsed: dict[Path, _Parsed] = {}
    for path, sensors in by_file.items():
        wanted = [clock, *dict.fromkeys(c for s in sensors for c in s.columns())]
        parsed[path] = _parse(path, layout, wanted)
    if layout.time_column:
        times = {path: t.values[clock] * TIME_UNITS[layout.time_unit] for path, t in parsed.items()}
        if rate_hz is None:
            rates = [measure_rate(f, times[f], parsed[f].lines, clock) for f in parsed]
            rate, rate_source = float(np.median(rates)), "time column"
        else:
            rate, rate_source = float(rate_hz), "config"
        t0 = min(float(np.nanmin(t)) for t in times.values())
        counters: dict[Path, np.ndarray] = {}
        timings: dict[Path, dict[str, float]] = {}
        for f, t in times.items():
            counters[f], timings[f] = counters_from_time(f, t, parsed[f].lines, clock, rate, t0)
    else:
        rate_source = "config" if rate_hz is not None else None
        rate = float(rate_hz) if rate_hz is not None else None
        counters = {f: _integer_counter(f, t.values[clock], t.lines, clock) for f, t in parsed.items()}
        timings = {f: {} for f in parsed}
    # The file's own warnings (a cut last line) go with its first sensor, once. Sensors in threads (numpy releases
    # the GIL): each alone, as in one thread (:mod:`~imupipe.io.workers`).
    jobs = [(path, i, s) for path, sensors in by_file.items() for i, s in enumerate(sensors)]
    return map_ordered(
        lambda job: _record(
            parsed[job[0]],
            job[2],
            layout,
            counters[job[0]],
            rate,
            rate_source,
            timings[job[0]],
            parsed[job[0]].warnings if job[1] == 0 else (),
            placed,
        ),
        jobs,
        n_bytes=sum(v.nbytes for t in parsed.values() for v in t.values.values()),
    )


def _integer_counter(p: Path, values: np.ndarray, lines: Lines, name: str) -> np.ndarray:
    ok = np.isfinite(values) & (values >= 0) & (values == np.round(values))
    if not ok.all():
        i = int(np.flatnonzero(~ok)[0])
        raise InputFormatError(
            f"{p}: line {lines[i]}: {name} must be a non-negative integer, got {values[i]}"
        )
    counter = values.astype(np.int64)
    step = np.diff(counter)
    if step.size and step.min() <= 0:
        i = int(np.flatnonzero(step <= 0)[0])
        raise InputFormatError(
            f"{p}: line {lines[i + 1]}: {name} does not increase: {counter[i]} then {counter[i + 1]}"
        )
    return counter
