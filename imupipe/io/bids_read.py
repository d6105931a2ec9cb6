"""Motion-BIDS (BIDS 1.9 ``motion``, BEP029) recordings: ``*_motion.tsv`` with its ``*_channels.tsv`` and
``*_motion.json``, read into one :class:`~imupipe.io.record.SensorRecord` per tracked point.

``*_channels.tsv`` has one row per column of ``*_motion.tsv`` (same order) with at least ``name``, ``component``,
``type``, ``tracked_point`` and ``units``. Types read: ``ACCEL`` (m/s^2 or g), ``GYRO`` / ``ANGVEL`` (rad/s or deg/s),
``MAGN`` (T, mT, uT, nT, G or arbitrary; stored in Gauss), ``ORNT`` with components ``quat_w..quat_z`` (the
orientation quaternion); ``LATENCY`` (s from the first sample) gives the sample instants when present, otherwise row
``k`` is at ``k / SamplingFrequency``. Other types (POS, JNTANG, Euler ``ORNT``...) are kept in the channel table and
not used. ``n/a`` is a missing value; a row where all of a tracked point's channels are missing is an absent sample.
The ``*_motion.tsv`` has no header row (a first row repeating the channel names is skipped).
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import io
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from imupipe.constants import RAD_PER_DEG, STANDARD_GRAVITY_MPS2
from imupipe.errors import InputFormatError, XsensFormatError
from imupipe.io.bids_sidecars import MotionChannel, find_motion_tsv, read_channels, read_sidecar, sibling
from imupipe.io.plausible import mask_record, unit_quaternion_check
from imupipe.io.record import PlacedSignals, SensorRecord, signal_blocks
from imupipe.io.timebase import Lines, counters_from_time
from imupipe.io.workers import map_ordered
from imupipe.io.xsens_block import LineNumbers, check_fields, drop_cut_last_line, read_block_fast
from imupipe.io.xsens_header import ExportHeader
from imupipe.io.xsens_text import map_or_read_file

__all__ = ["MotionChannel", "MotionRecording", "find_motion_tsv", "read_bids_records", "read_motion_tsv"]

_ACC_UNITS = {"m/s^2": 1.0, "m/s2": 1.0, "m s-2": 1.0, "m/s/s": 1.0, "g": STANDARD_GRAVITY_MPS2}
_GYR_UNITS = {
    "rad/s": 1.0,
    "rad s-1": 1.0,
    "deg/s": RAD_PER_DEG,
    "°/s": RAD_PER_DEG,
    "deg s-1": RAD_PER_DEG,
}
#: Magnetic field -> Gauss (1 G = 100 uT); arbitrary units kept as they are.
_MAG_UNITS = {"t": 1e4, "mt": 10.0, "ut": 1e-2, "µt": 1e-2, "μt": 1e-2, "nt": 1e-5, "g": 1.0, "gauss": 1.0}
_ARBITRARY = {"n/a", "a.u.", "au", "arbitrary", "arb", ""}
_QUAT = ("quat_w", "quat_x", "quat_y", "quat_z")
_AXES = ("x", "y", "z")
_NOT_IN_NAME = re.compile(r"[^A-Za-z0-9_.-]+")
_NA = ["n/a", "N/A", "NaN", "nan", "", "NA", "NULL", "null", "None"]
_NON_SPACE = re.compile(rb"\S")


@dataclass(frozen=True)
class MotionRecording:
    """A Motion-BIDS recording as stored.

    Attributes:
        path: The ``*_motion.tsv``.
        channels: Its channels, in column order.
        values: (N,) values of each channel, in column order, NaN where ``n/a`` (the columns as pandas parsed
            them: no copy into one array).
        sampling_frequency_hz: ``SamplingFrequency`` of ``*_motion.json`` [Hz].
        sidecar: The whole ``*_motion.json``.
        lines: 1-based line of each data row in ``*_motion.tsv`` (``lines[k]``, computed when first asked).
        warnings: Remarks naming the file (a cut last line dropped).
    """

    path: Path
    channels: tuple[MotionChannel, ...]
    values: tuple[np.ndarray, ...]
    sampling_frequency_hz: float
    sidecar: dict[str, object] = field(default_factory=dict)
    lines: Lines = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    warnings: tuple[str, ...] = ()

    @property
    def n_rows(self) -> int:
        """Number of data rows N."""
        return int(self.values[0].shape[0]) if self.values else 0

    @functools.cached_property
    def data(self) -> np.ndarray:
        """(N, C) values, NaN where ``n/a`` (assembled from :attr:`values` when first asked)."""
        out = np.empty((len(self.values), self.n_rows)).T
        for j, v in enumerate(self.values):
            out[:, j] = v
        return out

    def column(self, name: str) -> np.ndarray:
        """(N,) values of the channel called ``name``."""
        for j, ch in enumerate(self.channels):
            if ch.name == name:
                return self.values[j]
        raise KeyError(name)


def read_motion_tsv(path: str | os.PathLike[str]) -> MotionRecording:
    """Read a ``*_motion.tsv`` (``.tsv.gz`` too) with its ``*_channels.tsv`` and ``*_motion.json``.

    Raises:
        InputFormatError: A missing sidecar, a channels file without the required columns, a row whose field count
            differs from the channel count, a value that is neither a number nor ``n/a`` (naming line and channel).
    """
    p = Path(path)
    if not p.name.endswith(("_motion.tsv", "_motion.tsv.gz")):
        raise InputFormatError(f"{p}: expected a Motion-BIDS file named *_motion.tsv")
    channels = read_channels(sibling(p, "_channels.tsv"))
    sidecar, rate = read_sidecar(sibling(p, "_motion.json"))
    raw = map_or_read_file(p)
    names = [c.name for c in channels]
    pos, line_no = 0, 0
    while pos < len(raw):  # blank lines, then an optional header row (the standard has none)
        end = raw.find(b"\n", pos)
        end = len(raw) if end < 0 else end
        line = raw[pos:end].decode("utf-8", errors="replace").rstrip("\r")
        if line.strip() and [c.strip() for c in line.split("\t")] != names:
            break
        pos, line_no = end + 1, line_no + 1
        if line.strip():
            break
    h = ExportHeader({}, "bids", None, tuple(names), "\t", line_no, min(pos, len(raw)), len(raw))
    h, warnings = drop_cut_last_line(p, raw, h, InputFormatError)
    if _NON_SPACE.search(raw, h.data_start, h.data_end) is None:
        raise InputFormatError(f"{p}: no data rows")
    fast = read_block_fast(raw, h, path=p)
    if fast is not None and all(
        d.kind in "fiu" for d in fast.dtypes
    ):  # the dtypes at once: no Series per column
        values = tuple(fast[c].to_numpy(dtype=np.float64) for c in fast.columns)  # pandas' own arrays
        return MotionRecording(p, channels, values, rate, sidecar, LineNumbers(raw, h), tuple(warnings))
    data = raw[h.data_start : h.data_end]
    if not data.endswith(b"\n"):
        data += b"\n"
    try:
        lines, trailing = check_fields(p, data, h, final_newline=True)
    except XsensFormatError as err:
        raise InputFormatError(f"{err} (one field per row of *_channels.tsv)") from err
    try:
        # pandas' own NA set (it holds n/a) and type inference: measured faster than a custom NA list or a forced
        # float dtype; a channel that is not all numbers is located below.
        frame = pd.read_csv(io.BytesIO(data), sep="\t", header=None, names=names + (["__t__"] if trailing else []),
                            usecols=names, quoting=csv.QUOTE_NONE, engine="c")  # fmt: skip
        if any(frame[n].dtype.kind not in "fiu" for n in names):
            raise ValueError("a channel is not all numbers")
    except (ValueError, OverflowError, pd.errors.ParserError, UnicodeDecodeError) as err:
        rows = [r.rstrip(b"\r") for r in data.split(b"\n") if r.rstrip(b"\r").strip()]
        for row, row_line in zip(rows, lines, strict=False):
            for ch, value in zip(channels, row.decode("utf-8", errors="replace").split("\t"), strict=False):
                if value.strip() in _NA:
                    continue
                try:
                    float(value)
                except ValueError:
                    raise InputFormatError(
                        f"{p}: line {row_line}, channel {ch.name}: {value[:20]!r} is not a number or n/a"
                    ) from err
        raise InputFormatError(f"{p}: cannot parse the data rows ({err})") from err
    if len(frame) != lines.size:
        raise InputFormatError(
            f"{p}: {len(frame)} data rows parsed, {lines.size} lines found (stray characters)"
        )
    values = tuple(frame[n].to_numpy(dtype=np.float64) for n in names)
    return MotionRecording(p, channels, values, rate, sidecar, LineNumbers(raw, h, lines), tuple(warnings))


def _scale(ch: MotionChannel, table: dict[str, float], what: str, path: Path) -> float:
    unit = ch.units.strip()
    if unit in table:
        return table[unit]
    if unit.lower() in table:
        return table[unit.lower()]
    raise InputFormatError(
        f"{path}: channel {ch.name}: {what} units {ch.units!r}, expected one of {', '.join(table)}"
    )


def _group(rec: MotionRecording, channels_path: Path) -> dict[str, dict[str, dict[str, int]]]:
    """tracked point -> stream (``Acc``, ``Gyr``, ``Mag``, ``Quat``) -> component -> column index."""
    out: dict[str, dict[str, dict[str, int]]] = {}
    kind = {"ACCEL": "Acc", "GYRO": "Gyr", "ANGVEL": "Gyr", "MAGN": "Mag", "ORNT": "Quat"}
    for j, ch in enumerate(rec.channels):
        stream = kind.get(ch.type)
        comp = ch.component.strip().lower()
        if (
            stream is None
            or (stream == "Quat") != (comp in _QUAT)
            or (stream != "Quat" and comp not in _AXES)
        ):
            continue
        slot = out.setdefault(ch.tracked_point, {}).setdefault(stream, {})
        if comp in slot:
            raise InputFormatError(
                f"{channels_path}: tracked point {ch.tracked_point}: two {ch.type} channels with component {comp}"
            )
        slot[comp] = j
    return out


def read_bids_records(source: str | os.PathLike[str], *, placed: bool = False) -> list[SensorRecord]:
    """One record per tracked point of a Motion-BIDS recording (its ACCEL, GYRO, MAGN and quaternion ORNT
    channels), on the sample axis of ``SamplingFrequency`` (or of the LATENCY channel when there is one).

    Args:
        source: A ``*_motion.tsv`` or a folder holding one (:func:`find_motion_tsv`).
        placed: Records for the synchronisation: a tracked point whose rows between its first and last sample
            are consecutive counters gets its signals on the counter axis
            (:class:`~imupipe.io.record.PlacedSignals`, one pass per channel) instead of per row.

    Raises:
        InputFormatError: As :func:`read_motion_tsv`; an incomplete triad or quaternion (naming the tracked point
            and the missing components), unknown units, no tracked point with a usable stream, a LATENCY channel
            that does not increase.
    """
    path = find_motion_tsv(source)
    rec = read_motion_tsv(path)
    channels_path = sibling(path, "_channels.tsv")
    groups = _group(rec, channels_path)
    if not groups:
        raise InputFormatError(
            f"{channels_path}: no tracked point with ACCEL, GYRO, MAGN or quaternion ORNT channels (x, y, z; quat_w..z)"
        )
    n = rec.n_rows
    lines = rec.lines
    latency = [j for j, ch in enumerate(rec.channels) if ch.type == "LATENCY"]
    rate = rec.sampling_frequency_hz
    timing: dict[str, float] = {}
    if latency:
        t = rec.values[latency[0]]
        counter, timing = counters_from_time(path, t, lines, rec.channels[latency[0]].name, rate, float(t[0]))
    else:
        counter = np.arange(n, dtype=np.int64)
    header = {k: str(v) for k, v in rec.sidecar.items() if isinstance(v, str | int | float)}

    def point_record(item: tuple[str, dict[str, dict[str, int]]]) -> SensorRecord | None:
        return _point_record(rec, item[0], item[1], counter, lines, channels_path, header, timing, placed)

    # Tracked points in threads (numpy releases the GIL): each alone, as in one thread (:mod:`~imupipe.io.workers`).
    n_bytes = sum(v.nbytes for v in rec.values)
    out = [r for r in map_ordered(point_record, list(groups.items()), n_bytes=n_bytes) if r is not None]
    if out and rec.warnings:  # the file's own warnings (a cut last line) go with its first record, once
        out[0] = dataclasses.replace(out[0], warnings=(*rec.warnings, *out[0].warnings))
    if not out:
        raise InputFormatError(f"{path}: every row of every tracked point is n/a")
    return out


def _point_record(
    rec: MotionRecording,
    point: str,
    streams: dict[str, dict[str, int]],
    counter: np.ndarray,
    lines: Lines,
    channels_path: Path,
    header: dict[str, str],
    timing: dict[str, float],
    placed: bool,
) -> SensorRecord | None:
    """One tracked point's record (None when every row of its channels is n/a); its signals on the counter axis
    (``placed`` asked and its rows consecutive counters) or per row."""
    path, n, values = rec.path, rec.n_rows, rec.values
    columns = [j for comps in streams.values() for j in comps.values()]
    empty = np.isnan(values[columns[0]])
    for j in columns[1:]:
        empty &= np.isnan(values[j])
    if empty.all():
        return None
    present = np.flatnonzero(~empty)
    r0, r1 = int(present[0]), int(present[-1]) + 1
    # Placed: rows r0..r1-1 are counters counter[r0]..counter[r1-1] (counters increase: consecutive iff the
    # span matches), block row i = file row r0 + i; else block row i = file row present[i].
    on_axis = placed and int(counter[r1 - 1]) - int(counter[r0]) == r1 - 1 - r0
    rows: slice | np.ndarray = slice(r0, r1) if on_axis else slice(0, n) if present.size == n else present
    for stream, comps in streams.items():
        missing = [c for c in (_QUAT if stream == "Quat" else _AXES) if c not in comps]
        if missing:
            raise InputFormatError(
                f"{channels_path}: tracked point {point}: {stream} channels lack component(s) {', '.join(missing)}"
            )
    size = r1 - r0 if on_axis else present.size
    store = signal_blocks(size, [len(comps) for comps in streams.values()])
    blocks: dict[str, np.ndarray] = {}
    for block, (stream, comps) in zip(store, streams.items(), strict=True):
        want = _QUAT if stream == "Quat" else _AXES
        scale = 1.0
        if stream != "Quat":
            ch = rec.channels[comps["x"]]
            if stream == "Mag":
                scale = (
                    1.0
                    if ch.units.strip().lower() in _ARBITRARY
                    else _scale(ch, _MAG_UNITS, "MAGN", channels_path)
                )
            else:
                scale = _scale(ch, _ACC_UNITS if stream == "Acc" else _GYR_UNITS, ch.type, channels_path)
        for k, c in enumerate(want):  # one pass per channel: gathered (or sliced) and scaled
            column = values[comps[c]][rows]
            if stream == "Quat":
                block[:, k] = column
            else:
                np.multiply(column, scale, out=block[:, k])
        blocks[stream] = block

    def line_of(row: int) -> int:
        return lines[r0 + row if on_axis else int(present[row])]

    quat = blocks.pop("Quat", None)
    bad = unit_quaternion_check(
        quat,
        lambda row: f"{path}: line {line_of(row)}",
        f"tracked point {point}: ORNT quat_w..z is not a unit quaternion",
    )
    labels = {k: [rec.channels[streams[k][c]].name for c in _AXES] for k in blocks}
    masked_rows, warnings = mask_record(
        path, blocks, quat, bad, line_of, who=f"tracked point {point}: ", labels=labels
    )
    names = tuple(rec.channels[j].name for s in streams.values() for j in s.values())
    signals = {"Acc": blocks.get("Acc"), "Gyr": blocks.get("Gyr"), "Mag": blocks.get("Mag"), "Quat": quat}
    kept = counter[present]
    on: PlacedSignals | None = None
    if on_axis:  # masked rows as rows of the record (its present rows), as the per-row form gives them
        masked_rows = np.searchsorted(present, r0 + masked_rows).astype(np.intp)
        on = PlacedSignals(int(counter[r0]), signals["Acc"], signals["Gyr"], signals["Mag"], signals["Quat"])
        signals = dict.fromkeys(signals)
    return SensorRecord(
        path=str(path),
        device_id=_NOT_IN_NAME.sub("_", point).strip("_") or "point",
        counter_raw=kept,
        counter=kept,
        columns=names,
        data={},
        rate_hz=rec.sampling_frequency_hz,
        header=dict(header),
        header_layout="bids",
        delimiter="\t",
        acc_in_sensor_mps2=signals["Acc"],
        gyr_in_sensor_rad_s=signals["Gyr"],
        mag_in_sensor_au=signals["Mag"],
        global_from_sensor_quat_wxyz=signals["Quat"],
        orientation_source="Quat" if quat is not None else None,
        warnings=tuple(warnings),
        device_id_source="tracked point",
        counter_wraps=False,
        rate_source="sidecar",
        timing=timing,
        masked_rows=masked_rows,
        placed=on,
    )
