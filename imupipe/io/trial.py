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
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from imupipe.conventions import SEGMENTS
from imupipe.errors import XsensFormatError
from imupipe.io.atomic import atomic_path
from imupipe.io.discover import Source, discover, find_exports
from imupipe.io.frames import detect_global_frame, global_frame_of
from imupipe.io.mappings import read_opensense_settings, segment_of_model_frame
from imupipe.io.record import SIGNALS, SensorRecord, without_masked_rows
from imupipe.io.streams import SyncedTrial
from imupipe.io.sync import align_counters, gap_report, synced_sensor
from imupipe.io.timebase import NOMINAL_REL_TOL
from imupipe.io.workers import map_ordered
from imupipe.io.xsens_text import read_exports

__all__ = [
    "assign_segments",
    "detect_global_frame",
    "find_exports",
    "read_trial",
    "summarise",
    "synchronise",
    "write_streams",
]

#: Rates stated or measured by the files of one trial that differ by less than this fraction are one rate.
_RATE_REL_TOL = 1e-4


def _rate(records: Sequence[SensorRecord], rate_hz: float | None) -> tuple[float, str, list[str]]:
    warnings: list[str] = []
    stated = sorted({r.rate_hz for r in records if r.rate_hz is not None})
    if stated and stated[-1] - stated[0] > _RATE_REL_TOL * stated[0]:
        raise XsensFormatError(
            f"{records[0].path}: the files state different rates ({', '.join(f'{v:g} Hz' for v in stated)})"
        )
    if stated:
        first = next(r for r in records if r.rate_hz is not None)
        rate = float(first.rate_hz or 0.0)
        source: str = first.rate_source or "header"
        if rate_hz is not None and abs(rate_hz - rate) > 1e-9 * rate and source != "config":
            said = "the file headers say" if source == "header" else f"the files' {source} says"
            warnings.append(f"rate_hz={rate_hz:g} ignored: {said} {rate:g} Hz")
        return rate, source, warnings
    per_packet: list[np.ndarray] = []
    for r in records:
        stf = r.sample_time_fine
        if stf is None:
            continue
        ok = np.isfinite(stf[:-1]) & np.isfinite(stf[1:])
        ticks = np.mod(np.diff(stf)[ok], 2.0**32)
        per_packet.append(ticks / np.diff(r.counter)[ok] / r.sample_time_fine_hz)
    seconds_per_packet = np.concatenate(per_packet) if per_packet else np.zeros(0)
    if seconds_per_packet.size and np.median(seconds_per_packet) > 0:
        rate = float(np.round(1.0 / np.median(seconds_per_packet), 6))
        if abs(rate - round(rate)) <= NOMINAL_REL_TOL * rate:
            rate = float(round(rate))  # the timestamp's quantisation (8333 us for 120 Hz), not the rate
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


def assign_segments(
    device_ids: Sequence[str],
    sensors: Mapping[str, str] | None,
    model_frames: Mapping[str, str] | None,
    side: str = "r",
    *,
    source: str = "sensors",
) -> dict[str, str]:
    """Device ID -> segment (or OpenSim model frame name) of the sensors read, one sensor per segment.

    Args:
        device_ids: The sensors read (device IDs, file stems, table sensor names, tracked points).
        sensors: ``[input.sensors]``: sensor name -> segment, matched to ``device_ids`` without regard to case.
        model_frames: An OpenSense mapping's device ID -> ``name_in_model``; a frame of a modelled body on
            ``side`` becomes its segment unless ``sensors`` already gives that segment to another sensor (then the
            sensor keeps its frame name).
        side: ``"r"`` or ``"l"``.
        source: Name of the config key for the messages.

    Raises:
        XsensFormatError: A configured sensor that was not read, or two sensors on one segment (naming both).
    """
    by_upper = {dev.upper(): dev for dev in device_ids}
    segment_of: dict[str, str] = {}
    for name, segment in (sensors or {}).items():
        dev = by_upper.get(name.upper())
        if dev is None:
            raise XsensFormatError(
                f"{source}: configured device {name} has no export among {len(device_ids)} file(s) "
                f"(found {', '.join(sorted(device_ids))})"
            )
        segment_of[dev] = segment
    explicit = {seg: dev for dev, seg in segment_of.items()}
    for dev, seg in segment_of.items():
        if seg in SEGMENTS and explicit[seg] != dev:
            raise XsensFormatError(
                f"{source}: sensors {explicit[seg]} and {dev} are both mapped to segment {seg!r}; one sensor per "
                "segment"
            )
    for name, frame in (model_frames or {}).items():
        dev = by_upper.get(name.upper(), name)
        if dev in segment_of:
            continue
        body = segment_of_model_frame(frame, side)
        if body is None or body in explicit:
            segment_of[dev] = frame
            continue
        segment_of[dev] = body
        explicit[body] = dev
    taken: dict[str, str] = {}
    for dev, seg in segment_of.items():
        if seg in SEGMENTS and taken.setdefault(seg, dev) != dev:
            raise XsensFormatError(
                f"mapping: sensors {taken[seg]} and {dev} are both mapped to segment {seg!r}; one sensor per segment"
            )
    return segment_of


def _by_device(records: Sequence[SensorRecord]) -> dict[str, SensorRecord]:
    """Device ID -> record, in reading order; two records of one device are an error naming both files."""
    by_id: dict[str, SensorRecord] = {}
    for rec in records:
        if rec.device_id in by_id:
            raise XsensFormatError(
                f"{rec.path}: device {rec.device_id} already read from {by_id[rec.device_id].path}"
            )
        by_id[rec.device_id] = rec
    return by_id


def _record_bytes(rec: SensorRecord) -> int:
    """The bytes of a record's streams (what placing it on the common time base reads and writes)."""
    if rec.placed is not None:
        return rec.placed.nbytes
    arrays = (
        rec.acc_in_sensor_mps2,
        rec.gyr_in_sensor_rad_s,
        rec.mag_in_sensor_au,
        rec.global_from_sensor_quat_wxyz,
    )
    return sum(a.nbytes for a in arrays if a is not None)


def synchronise(
    records: Sequence[SensorRecord],
    *,
    rate_hz: float | None = None,
    segment_of: Mapping[str, str] | None = None,
    max_interp_gap: int = 0,
    warnings: Sequence[str] = (),
    model_frames: Mapping[str, str] | None = None,
) -> SyncedTrial:
    """Put the records of one trial on their common span by counter (:mod:`~imupipe.io.sync`).

    Rows a reader masked as impossible are absent samples (``valid`` False; interpolated like a dropped packet
    when ``max_interp_gap`` allows), and are counted in the reports, not as dropped packets.

    Raises:
        XsensFormatError: Two records of one device, no way to know the rate, or no common span (naming the
            two files whose ranges do not meet).
    """
    by_id = _by_device(records)
    ordered = [by_id[dev] for dev in sorted(by_id)]
    rate, rate_source, rate_warnings = _rate(ordered, rate_hz)
    counters = align_counters(ordered)
    usable = [without_masked_rows(r) for r in ordered]
    usable_counters = [
        (u.counter + (int(c[0]) - int(r.counter[0]))) if u is not r else c
        for r, u, c in zip(ordered, usable, counters, strict=True)
    ]
    empty = [u for u in usable if u.n_rows == 0]
    if empty:
        raise XsensFormatError(
            f"{empty[0].path}: every row is masked as invalid (see the warnings of its reader)"
        )
    starts = [int(c[0]) for c in usable_counters]
    ends = [int(c[-1]) for c in usable_counters]
    lo, hi = max(starts), min(ends)
    if lo > hi:
        late, early = usable[int(np.argmax(starts))], usable[int(np.argmin(ends))]
        raise XsensFormatError(
            f"the sensors' counter ranges do not overlap: {late.path} starts at counter {lo} after {early.path} "
            f"ends at {hi} (sample {lo - hi} later); they are not one recording, or a counter reset between them"
        )
    # Sensors in threads (numpy releases the GIL): each alone, as in one thread (:mod:`~imupipe.io.workers`).
    placed = map_ordered(
        lambda job: synced_sensor(job[0], job[1], lo, hi, max_interp_gap),
        list(zip(usable, usable_counters, strict=True)),
        n_bytes=sum(_record_bytes(r) for r in usable),
    )
    synced = {s.device_id: s for s in placed}
    frame, header_frame, frame_warnings = global_frame_of(ordered, synced)
    common = np.arange(lo, hi + 1, dtype=np.int64)
    mapping = dict(segment_of or {})
    return SyncedTrial(
        rate_hz=rate,
        rate_source=rate_source,
        counter=common,
        time_s=(common - common[0]) / rate,
        sensors=synced,
        segment_of_sensor={dev: mapping[dev] for dev in synced if dev in mapping},
        global_frame=frame,
        header_global_frame=header_frame,
        reports=tuple(gap_report(r, c) for r, c in zip(ordered, counters, strict=True)),
        warnings=tuple(
            [*warnings, *(w for r in ordered for w in r.warnings), *rate_warnings, *frame_warnings]
        ),
        source_files=tuple(r.path for r in ordered),
        model_frame_of_sensor=_frames_of(list(synced), model_frames),
    )


def _frames_of(device_ids: Sequence[str], model_frames: Mapping[str, str] | None) -> dict[str, str]:
    """Device ID -> model frame name for the sensors read that the mapping names (matched without case)."""
    by_upper = {k.upper(): v for k, v in (model_frames or {}).items()}
    return {dev: by_upper[dev.upper()] for dev in device_ids if dev.upper() in by_upper}


def read_trial(
    source: Source,
    *,
    rate_hz: float | None = None,
    sensors: Mapping[str, str] | None = None,
    mapping_xml: str | os.PathLike[str] | None = None,
    max_interp_gap: int = 0,
    side: str = "r",
) -> SyncedTrial:
    """Read and synchronise the MT Manager exports of one trial.

    Args:
        source: A folder of exports (one trial), a prefix path (``folder/MT_012005D6_009-001``), one file or a
            list of files (:func:`imupipe.io.discover.discover`; ``.txt.gz`` files are read too).
        rate_hz: Sample rate [Hz], used only when neither the headers nor SampleTimeFine give it.
        sensors: Device ID (or, for a file without one, its stem) -> segment (``shank``...). Only these sensors
            are kept; each must have a file; one sensor per segment.
        mapping_xml: OpenSense ``myIMUMappings.xml``: its ``trial_prefix`` selects the files in a folder and its
            ``name_in_model`` entries fill ``segment_of_sensor`` for sensors not in ``sensors``: an OpenSim
            frame of a modelled body on ``side`` becomes its segment (``tibia_r_imu`` -> ``shank``,
            :func:`imupipe.io.mappings.segment_of_model_frame`) unless ``sensors`` gives that segment to another
            sensor; any other keeps its model name (unused).
        max_interp_gap: Gaps of up to this many missing packets are filled (linear, slerp for quaternions) and
            marked in ``interpolated``; 0 leaves every gap NaN.
        side: Body side (``"r"`` or ``"l"``) whose sensors of ``mapping_xml`` stand for the segments.

    Raises:
        XsensFormatError: Unreadable files, no exports, a configured sensor without a file, two sensors on one
            segment, two files of one device, no common span, or no way to know the rate.
    """
    if max_interp_gap < 0:
        raise XsensFormatError(f"max_interp_gap: must be >= 0, got {max_interp_gap}")
    if side not in ("r", "l"):
        raise XsensFormatError(f"side: expected 'r' or 'l', got {side!r}")
    prefix, frames = None, None
    if mapping_xml is not None:
        settings = read_opensense_settings(mapping_xml)
        prefix, frames = settings.trial_prefix, settings.name_of_sensor
    found = discover(source, prefix=prefix)
    records = read_exports(found.files)
    return select_and_synchronise(
        records,
        rate_hz=rate_hz,
        sensors=sensors,
        model_frames=frames,
        side=side,
        max_interp_gap=max_interp_gap,
        warnings=found.warnings,
    )


def select_and_synchronise(
    records: Sequence[SensorRecord],
    *,
    rate_hz: float | None,
    sensors: Mapping[str, str] | None,
    model_frames: Mapping[str, str] | None = None,
    side: str = "r",
    max_interp_gap: int = 0,
    warnings: Sequence[str] = (),
) -> SyncedTrial:
    """Map the records to segments (:func:`assign_segments`), keep the configured ones, and synchronise them.

    Raises:
        XsensFormatError: As :func:`assign_segments` and :func:`synchronise`.
    """
    by_id = _by_device(records)
    segment_of = assign_segments(list(by_id), sensors, model_frames, side)
    kept = [r for r in by_id.values() if r.device_id in segment_of] if segment_of else list(by_id.values())
    return synchronise(
        kept,
        rate_hz=rate_hz,
        segment_of=segment_of,
        max_interp_gap=max_interp_gap,
        warnings=warnings,
        model_frames=model_frames,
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
                "masked_rows": report.masked_rows,
                "gaps": [list(g) for g in report.gaps],
                "columns": list(report.columns),
                "device_id_source": report.device_id_source,
                "timing": dict(report.timing),
                "streams": [name for name in SIGNALS if getattr(s, name) is not None],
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
        "masked_rows": sum(r.masked_rows for r in trial.reports),
        "rate_jitter_max_s": max((r.timing.get("jitter_max_s", 0.0) for r in trial.reports), default=0.0),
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
