"""A trial: the MT Manager exports of one recording (one file per sensor), synchronised by packet counter.

Equal counter values across the sensors of one Awinda station are the same sample instant, so sensors are aligned
by their unwrapped 16-bit counters, never by row. The common time base is the intersection of the sensors'
counter ranges; rows absent from a file (dropped packets) become NaN with ``valid = False``. The rate comes from
the header, else from ``SampleTimeFine`` (0.1 ms ticks, 32-bit wrap), else from the caller. The global frame (NWU
or ENU) is checked against the data: the on-board orientation rotates the measured magnetic field into the global
frame, where its horizontal part points north, i.e. along +x in NWU and along +y in ENU.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from imupipe.errors import XsensFormatError
from imupipe.io.atomic import atomic_path
from imupipe.io.mappings import read_opensense_settings
from imupipe.io.streams import SensorGapReport, SyncedSensor, SyncedTrial
from imupipe.io.xsens_text import SensorRecord, read_columns, read_export
from imupipe.rotations import rotation_from_wxyz, wxyz_from_rotation

_EXPORT_NAME = re.compile(r"^(?P<prefix>.*)_(?P<id>[0-9A-Fa-f]{8})\.txt$")
_SIGNALS = ("acc_in_sensor_mps2", "gyr_in_sensor_rad_s", "mag_in_sensor_au", "global_from_sensor_quat_wxyz")
_STF_TICKS_PER_S = 10_000.0
_FRAME_CHECK_SAMPLES = 2000

Source = str | os.PathLike[str] | Sequence[str | os.PathLike[str]]


def find_exports(source: Source, *, prefix: str | None = None) -> list[Path]:
    """The export files of a trial: a folder (all ``*_<ID>.txt`` sharing one prefix), a prefix path, one file or a
    list of files.

    Raises:
        XsensFormatError: When nothing matches, or a folder holds several trials and no prefix selects one.
    """
    if not isinstance(source, str | os.PathLike):
        files = [Path(s) for s in source]
        if not files:
            raise XsensFormatError("input: empty list of files, expected MT Manager exports")
        return files
    p = Path(source)
    if p.is_file():
        return [p]
    if p.is_dir():
        folder, wanted = p, prefix
    else:
        folder, wanted = p.parent, p.name
    if not folder.is_dir():
        raise XsensFormatError(f"{p}: no such file, folder or trial prefix")
    groups: dict[str, list[Path]] = {}
    for f in sorted(folder.iterdir()):
        m = _EXPORT_NAME.match(f.name)
        if m and f.is_file() and (wanted is None or m.group("prefix") == wanted.rstrip("_")):
            groups.setdefault(m.group("prefix"), []).append(f)
    if not groups:
        what = f"with prefix {wanted!r} " if wanted else ""
        raise XsensFormatError(
            f"{p}: no MT Manager exports {what}(expected files named <prefix>_<8 hex ID>.txt)"
        )
    if len(groups) > 1:
        raise XsensFormatError(
            f"{p}: exports of {len(groups)} trials ({', '.join(sorted(groups))}); pass a prefix path "
            f"such as {folder / sorted(groups)[0]}"
        )
    return next(iter(groups.values()))


def _rate(records: Sequence[SensorRecord], rate_hz: float | None) -> tuple[float, str, list[str]]:
    warnings: list[str] = []
    stated = {r.rate_hz for r in records if r.rate_hz is not None}
    if len(stated) > 1:
        raise XsensFormatError(
            f"{records[0].path}: the files state different rates ({', '.join(f'{v:g} Hz' for v in sorted(stated))})"
        )
    if stated:
        rate = stated.pop()
        if rate_hz is not None and abs(rate_hz - rate) > 1e-9 * rate:
            warnings.append(f"rate_hz={rate_hz:g} ignored: the file headers say {rate:g} Hz")
        return rate, "header", warnings
    per_packet: list[np.ndarray] = []
    for r in records:
        stf = r.sample_time_fine
        if stf is None:
            continue
        ok = np.isfinite(stf[:-1]) & np.isfinite(stf[1:])
        ticks = np.mod(np.diff(stf)[ok], 2.0**32)
        per_packet.append(ticks / np.diff(r.counter)[ok])
    ticks_per_packet = np.concatenate(per_packet) if per_packet else np.zeros(0)
    if ticks_per_packet.size and np.median(ticks_per_packet) > 0:
        rate = float(np.round(_STF_TICKS_PER_S / np.median(ticks_per_packet), 6))
        if rate_hz is not None and abs(rate_hz - rate) > 1e-3 * rate:
            warnings.append(f"rate_hz={rate_hz:g} ignored: SampleTimeFine gives {rate:g} Hz")
        return rate, "SampleTimeFine", warnings
    if rate_hz is not None:
        if not rate_hz > 0:
            raise XsensFormatError(f"input.rate_hz: must be > 0, got {rate_hz}")
        return float(rate_hz), "config", warnings
    raise XsensFormatError(
        f"{records[0].path}: no way to know the sample rate: no '// Update Rate:' header line and SampleTimeFine "
        "is empty; give it (config input.rate_hz, or --rate)"
    )


def _align(records: Sequence[SensorRecord]) -> list[np.ndarray]:
    """Unwrapped counters of all sensors on one axis: each file's start is put within half a wrap of the first's."""
    ref = int(records[0].counter[0])
    out = []
    for r in records:
        shift = round((ref - int(r.counter[0])) / 65536.0) * 65536
        out.append(r.counter + shift)
    return out


def _gap_report(rec: SensorRecord, counter: np.ndarray) -> SensorGapReport:
    step = np.diff(counter)
    at = np.flatnonzero(step > 1)
    gaps = tuple(zip(counter[at].tolist(), counter[at + 1].tolist(), (step[at] - 1).tolist(), strict=True))
    return SensorGapReport(
        device_id=rec.device_id,
        path=rec.path,
        rows=rec.n_rows,
        first_counter=int(counter[0]),
        last_counter=int(counter[-1]),
        dropped_packets=int(np.sum(step[at] - 1)),
        gaps=gaps,
    )


def _interpolate(values: np.ndarray, present: np.ndarray, fill: np.ndarray, quat: bool) -> np.ndarray:
    """Fill rows ``fill`` of ``values`` (M, k) from the nearest present rows on each side (linear / slerp)."""
    out = values.copy()
    idx = np.flatnonzero(present)
    target = np.flatnonzero(fill)
    hi = np.searchsorted(idx, target)
    left, right = idx[hi - 1], idx[hi]
    frac = ((target - left) / (right - left))[:, None]
    if not quat:
        out[target] = (1.0 - frac) * values[left] + frac * values[right]
        return out
    ok = np.all(np.isfinite(values[left]), axis=1) & np.all(np.isfinite(values[right]), axis=1)
    r0, r1 = rotation_from_wxyz(values[left[ok]]), rotation_from_wxyz(values[right[ok]])
    delta = (r0.inv() * r1).as_rotvec()
    out[target[ok]] = wxyz_from_rotation(r0 * type(r0).from_rotvec(delta * frac[ok]))
    out[target[~ok]] = np.nan
    return out


def _place(values: np.ndarray, target: np.ndarray, n: int) -> np.ndarray:
    """(n, k) NaN array with ``values[i]`` at row ``target[i]`` (``target`` increasing): slice copies per run of
    consecutive rows when the runs are few (much faster than fancy indexing), fancy indexing otherwise."""
    out = np.full((n, values.shape[1]), np.nan)
    if target.size == 0:
        return out
    breaks = np.flatnonzero(np.diff(target) != 1) + 1
    if breaks.size > target.size // 16:
        out[target] = values
        return out
    starts = np.concatenate([[0], breaks]).tolist()
    ends = np.concatenate([breaks, [target.size]]).tolist()
    for a, b, t in zip(starts, ends, target[starts].tolist(), strict=True):
        out[t : t + b - a] = values[a:b]
    return out


def _synced_sensor(
    rec: SensorRecord, counter: np.ndarray, lo: int, hi: int, max_interp_gap: int
) -> SyncedSensor:
    n = hi - lo + 1
    i0, i1 = int(np.searchsorted(counter, lo)), int(np.searchsorted(counter, hi, side="right"))
    contiguous = i1 - i0 == n  # every counter of the common span present: use the rows themselves
    first = int(counter[0])
    full_n = int(counter[-1]) - first + 1
    fill = np.zeros(full_n, dtype=bool)
    if max_interp_gap > 0:
        step = np.diff(counter)
        for i in np.flatnonzero((step > 1) & (step - 1 <= max_interp_gap)):
            fill[counter[i] - first + 1 : counter[i + 1] - first] = True
    present = np.zeros(full_n, dtype=bool)
    present[counter - first] = True
    crop = slice(lo - first, hi - first + 1)
    signals: dict[str, np.ndarray | None] = {}
    for name in _SIGNALS:
        values = getattr(rec, name)
        if values is None:
            signals[name] = None
        elif contiguous:
            signals[name] = values[i0:i1]
        elif fill.any():
            full = np.full((full_n, values.shape[1]), np.nan)
            full[counter - first] = values
            signals[name] = _interpolate(full, present, fill, quat=name.endswith("quat_wxyz"))[crop]
        else:
            signals[name] = _place(values[i0:i1], counter[i0:i1] - lo, n)
    return SyncedSensor(
        device_id=rec.device_id,
        valid=present[crop].copy(),
        interpolated=fill[crop].copy(),
        acc_in_sensor_mps2=signals["acc_in_sensor_mps2"],
        gyr_in_sensor_rad_s=signals["gyr_in_sensor_rad_s"],
        mag_in_sensor_au=signals["mag_in_sensor_au"],
        global_from_sensor_quat_wxyz=signals["global_from_sensor_quat_wxyz"],
    )


def detect_global_frame(sensor: SyncedSensor) -> str:
    """``"NWU"``, ``"ENU"`` or ``"unknown"`` from one sensor's on-board orientation and magnetometer.

    The measured field rotated into the global frame, ``mag_in_global = global_from_sensor @ mag_in_sensor``,
    has its horizontal part along north: +x in NWU, +y in ENU. The frame is told when the mean horizontal
    direction is within 30 degrees of one of them, and gravity (the rotated specific force) points along +z.
    """
    q, mag, acc = sensor.global_from_sensor_quat_wxyz, sensor.mag_in_sensor_au, sensor.acc_in_sensor_mps2
    if q is None or mag is None:
        return "unknown"
    every = max(1, q.shape[0] // _FRAME_CHECK_SAMPLES)  # the mean direction needs no more samples
    q, mag = q[::every], mag[::every]
    acc = acc[::every] if acc is not None else None
    ok = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(mag), axis=1)
    if acc is not None:
        ok &= np.all(np.isfinite(acc), axis=1)
    if ok.sum() < 1:
        return "unknown"
    rot = rotation_from_wxyz(q[ok])
    if acc is not None and np.mean(rot.apply(acc[ok])[:, 2]) < 0.5 * 9.81:
        return "unknown"  # gravity not along +z: orientation not sensor -> global z-up
    horizontal = np.mean(rot.apply(mag[ok]), axis=0)[:2]
    if np.linalg.norm(horizontal) < 1e-3:
        return "unknown"
    heading_deg = float(np.degrees(np.arctan2(horizontal[1], horizontal[0])))
    if abs(heading_deg) < 30.0:
        return "NWU"
    if abs(heading_deg - 90.0) < 30.0:
        return "ENU"
    return "unknown"


def _frames(
    records: Sequence[SensorRecord], sensors: Mapping[str, SyncedSensor]
) -> tuple[str, str | None, list[str]]:
    warnings: list[str] = []
    stated = sorted({r.header_global_frame for r in records if r.header_global_frame is not None})
    if len(stated) > 1:
        warnings.append(f"the headers state different coordinate systems: {', '.join(stated)}")
    header_frame = stated[0] if len(stated) == 1 else None
    detected = {dev: detect_global_frame(s) for dev, s in sensors.items()}
    told = sorted({f for f in detected.values() if f != "unknown"})
    if len(told) > 1:
        warnings.append(f"sensors disagree on the global frame: {detected}")
        return "unknown", header_frame, warnings
    frame = told[0] if told else "unknown"
    if frame != "unknown" and header_frame is not None and header_frame != frame:
        warnings.append(
            f"header says coordinate system {header_frame} but the data show north along "
            f"{'+x' if frame == 'NWU' else '+y'} ({frame}); using {frame}"
        )
    return frame, header_frame, warnings


def read_trial(
    source: Source,
    *,
    rate_hz: float | None = None,
    sensors: Mapping[str, str] | None = None,
    mapping_xml: str | os.PathLike[str] | None = None,
    max_interp_gap: int = 0,
) -> SyncedTrial:
    """Read and synchronise the MT Manager exports of one trial.

    Args:
        source: A folder of exports (one trial), a prefix path (``folder/MT_012005D6_009-001``), one file or a
            list of files.
        rate_hz: Sample rate [Hz], used only when neither the headers nor SampleTimeFine give it.
        sensors: Device ID -> segment (``shank``...). Only these sensors are kept; each must have a file.
        mapping_xml: OpenSense ``myIMUMappings.xml``: its ``trial_prefix`` selects the files in a folder and its
            ``name_in_model`` entries fill ``segment_of_sensor`` for sensors not in ``sensors``.
        max_interp_gap: Gaps of up to this many missing packets are filled (linear, slerp for quaternions) and
            marked in ``interpolated``; 0 leaves every gap NaN.

    Raises:
        XsensFormatError: Unreadable files, no exports, a configured sensor without a file, two files of one
            device, no common span, or no way to know the rate.
    """
    if max_interp_gap < 0:
        raise XsensFormatError(f"max_interp_gap: must be >= 0, got {max_interp_gap}")
    segment_of: dict[str, str] = {k.upper(): v for k, v in (sensors or {}).items()}
    prefix = None
    if mapping_xml is not None:
        settings = read_opensense_settings(mapping_xml)
        prefix = settings.trial_prefix
        for dev, name in settings.name_of_sensor.items():
            segment_of.setdefault(dev, name)
    files = find_exports(source, prefix=prefix)
    records: dict[str, SensorRecord] = {}
    for f in files:
        rec = read_export(f)  # sequential: measured faster than threads on a busy machine, and batch-friendly
        if rec.device_id in records:
            raise XsensFormatError(
                f"{f}: device {rec.device_id} already read from {records[rec.device_id].path}"
            )
        records[rec.device_id] = rec
    if segment_of:
        missing = [dev for dev in segment_of if dev not in records]
        if missing:
            raise XsensFormatError(
                f"sensors: configured device {missing[0]} has no export among {len(files)} file(s) "
                f"(found {', '.join(sorted(records))})"
            )
        records = {dev: rec for dev, rec in records.items() if dev in segment_of}
    ordered = [records[dev] for dev in sorted(records)]
    rate, rate_source, warnings = _rate(ordered, rate_hz)
    counters = _align(ordered)
    lo = max(int(c[0]) for c in counters)
    hi = min(int(c[-1]) for c in counters)
    if lo > hi:
        raise XsensFormatError(
            f"{ordered[0].path}: the sensors' counter ranges do not overlap (latest start {lo}, earliest end {hi})"
        )
    synced = {
        r.device_id: _synced_sensor(r, c, lo, hi, max_interp_gap)
        for r, c in zip(ordered, counters, strict=True)
    }
    frame, header_frame, frame_warnings = _frames(ordered, synced)
    common = np.arange(lo, hi + 1, dtype=np.int64)
    return SyncedTrial(
        rate_hz=rate,
        rate_source=rate_source,
        counter=common,
        time_s=(common - common[0]) / rate,
        sensors=synced,
        segment_of_sensor={dev: segment_of[dev] for dev in synced if dev in segment_of},
        global_frame=frame,
        header_global_frame=header_frame,
        reports=tuple(_gap_report(r, c) for r, c in zip(ordered, counters, strict=True)),
        warnings=tuple([w for r in ordered for w in r.warnings] + warnings + frame_warnings),
        source_files=tuple(r.path for r in ordered),
    )


def summarise(trial: SyncedTrial) -> dict[str, object]:
    """A JSON-able summary for ``imupipe ingest --json``: sensors, rows, rate and its source, common span,
    dropped packets, gaps, columns (as in each file, re-read from its header) and the streams built from them,
    global frame and warnings."""
    per_sensor = []
    for report in trial.reports:
        s = trial.sensors[report.device_id]
        per_sensor.append(
            {
                "device_id": report.device_id,
                "segment": trial.segment_of_sensor.get(report.device_id),
                "path": report.path,
                "rows": report.rows,
                "first_counter": report.first_counter,
                "last_counter": report.last_counter,
                "dropped_packets": report.dropped_packets,
                "gaps": [list(g) for g in report.gaps],
                "columns": list(read_columns(report.path)),
                "streams": [name for name in _SIGNALS if getattr(s, name) is not None],
                "valid_in_common_span": int(s.valid.sum()),
                "interpolated": int(s.interpolated.sum()) if s.interpolated is not None else 0,
            }
        )
    n = trial.n_samples
    return {
        "sensors": per_sensor,
        "n_sensors": len(per_sensor),
        "rate_hz": trial.rate_hz,
        "rate_source": trial.rate_source,
        "common_span": {
            "first_counter": int(trial.counter[0]),
            "last_counter": int(trial.counter[-1]),
            "samples": n,
            "duration_s": (n - 1) / trial.rate_hz if n else 0.0,
        },
        "n_samples": n,
        "duration_s": (n - 1) / trial.rate_hz if n else 0.0,
        "dropped_packets": sum(r.dropped_packets for r in trial.reports),
        "global_frame": trial.global_frame,
        "header_global_frame": trial.header_global_frame,
        "warnings": list(trial.warnings),
    }


_CSV_COLUMNS = {
    "acc_in_sensor_mps2": ("acc_x_mps2", "acc_y_mps2", "acc_z_mps2"),
    "gyr_in_sensor_rad_s": ("gyr_x_rad_s", "gyr_y_rad_s", "gyr_z_rad_s"),
    "mag_in_sensor_au": ("mag_x_au", "mag_y_au", "mag_z_au"),
    "global_from_sensor_quat_wxyz": ("quat_w", "quat_x", "quat_y", "quat_z"),
}


def write_streams(trial: SyncedTrial, out_dir: str | os.PathLike[str]) -> list[Path]:
    """One CSV per sensor, ``<out_dir>/<device_id>.csv``, on the common time base, written atomically.

    Columns: ``counter, time_s, valid, interpolated`` then the streams present (``acc_x_mps2``...,
    ``gyr_x_rad_s``..., ``mag_x_au``..., ``quat_w..quat_z``: sensor -> global). NaN is written as an empty field.
    """
    out = Path(out_dir)
    written = []
    for dev, s in trial.sensors.items():
        names = ["counter", "time_s", "valid", "interpolated"]
        cols: list[np.ndarray] = [trial.counter.astype(float), trial.time_s, s.valid.astype(float)]
        cols.append((s.interpolated if s.interpolated is not None else np.zeros_like(s.valid)).astype(float))
        for attr, labels in _CSV_COLUMNS.items():
            values = getattr(s, attr)
            if values is not None:
                names.extend(labels)
                cols.extend(values.T)
        frame = pd.DataFrame(dict(zip(names, cols, strict=True)))
        for name in ("counter", "valid", "interpolated"):
            frame[name] = frame[name].astype(np.int64)
        path = out / f"{dev}.csv"
        with atomic_path(path) as tmp, open(tmp, "w", encoding="ascii", newline="\n") as fh:
            frame.to_csv(fh, index=False, na_rep="", float_format="%.9g", lineterminator="\n")
        written.append(path)
    return written
