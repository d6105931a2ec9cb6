"""Write Motion-BIDS (BIDS 1.9 ``motion``): a recording's raw streams, or imupipe's fused orientations and angles as
a derivative dataset.

Layout (one tracking system)::

    <root>/dataset_description.json
    <root>/sub-<subject>/motion/sub-<subject>_task-<task>_tracksys-<tracksys>_motion.tsv    (no header row, n/a)
    <root>/sub-<subject>/motion/sub-<subject>_task-<task>_tracksys-<tracksys>_channels.tsv
    <root>/sub-<subject>/motion/sub-<subject>_task-<task>_tracksys-<tracksys>_motion.json

The first channel is ``LATENCY`` (s from the first sample). Every file is written atomically; the written recording
reads back with :func:`imupipe.io.bids_read.read_motion_tsv`.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from imupipe import __version__
from imupipe.errors import ImupipeError
from imupipe.io.atomic import atomic_path, write_json, write_text
from imupipe.io.bids_read import MotionChannel
from imupipe.io.streams import SyncedTrial

__all__ = [
    "DERIVATIVE_FOLDER",
    "derivative_channels",
    "raw_channels",
    "write_motion_bids",
    "write_results_derivative",
]

_CHANNEL_COLUMNS = ("name", "component", "type", "tracked_point", "units")
#: The stream of a SyncedSensor, its BIDS type, components and units.
_RAW = (
    ("acc_in_sensor_mps2", "ACCEL", ("x", "y", "z"), "m/s^2"),
    ("gyr_in_sensor_rad_s", "GYRO", ("x", "y", "z"), "rad/s"),
    ("mag_in_sensor_au", "MAGN", ("x", "y", "z"), "a.u."),
    ("global_from_sensor_quat_wxyz", "ORNT", ("quat_w", "quat_x", "quat_y", "quat_z"), "n/a"),
)


def raw_channels(trial: SyncedTrial) -> list[tuple[MotionChannel, np.ndarray]]:
    """Every stream of every sensor of ``trial`` as Motion-BIDS channels (tracked point: the segment the sensor is
    mapped to, else its device ID; n/a where the sample is absent)."""
    out = []
    for dev, s in trial.sensors.items():
        point = trial.segment_of_sensor.get(dev, dev)
        for attr, kind, comps, units in _RAW:
            values = getattr(s, attr)
            if values is None:
                continue
            values = np.where(s.valid[:, None], values, np.nan)
            for j, comp in enumerate(comps):
                out.append(
                    (MotionChannel(f"{point}_{kind.lower()}_{comp}", kind, comp, point, units), values[:, j])
                )
    return out


def derivative_channels(
    quats_wxyz_by_point: Mapping[str, np.ndarray],
    joint_angles_rad: Mapping[str, np.ndarray],
    segment_angles_rad: Mapping[str, np.ndarray],
) -> list[tuple[MotionChannel, np.ndarray]]:
    """The fused orientations (ORNT ``quat_w..z`` per sensor, sensor -> world, z up) and the sagittal angles (JNTANG
    per joint, ORNT component ``y`` per segment: rotations about the mediolateral axis pointing left, in degrees as
    BIDS recommends) as channels."""
    out = []
    for point, q in quats_wxyz_by_point.items():
        for j, comp in enumerate(("quat_w", "quat_x", "quat_y", "quat_z")):
            out.append((MotionChannel(f"{point}_{comp}", "ORNT", comp, point, "n/a"), np.asarray(q)[:, j]))
    for joint, q in joint_angles_rad.items():
        out.append((MotionChannel(f"{joint}_angle", "JNTANG", "y", joint, "deg"), np.degrees(q)))
    for segment, q in segment_angles_rad.items():
        out.append((MotionChannel(f"{segment}_angle", "ORNT", "y", segment, "deg"), np.degrees(q)))
    return out


#: Rows formatted at a time into ``*_motion.tsv`` (a block of 24 channels is ~3 MB of text).
_ROWS_PER_BLOCK = 10_000


def tsv_block(columns: Sequence[np.ndarray], float_format: str, na_rep: str) -> str:
    r"""Rows of equal-length float columns as tab-separated text, one ``\n``-ended line a row: every value
    ``float_format % value``, NaN as ``na_rep``. The bytes pandas' ``to_csv(sep="\t", header=False,
    index=False, float_format=..., na_rep=...)`` writes (tested), ~4x faster: pandas formats value by value
    through several Python calls (1.5 million values in a 10-minute trial's derivative: 2.9 s against 0.75 s).
    """
    cells = []
    for col in columns:
        arr = np.asarray(col, dtype=float)
        text = [float_format % v for v in arr.tolist()]
        for i in np.flatnonzero(np.isnan(arr)).tolist():
            text[i] = na_rep
        cells.append(text)
    return "".join(["\t".join(row) + "\n" for row in zip(*cells, strict=True)])


def _label(value: str, what: str) -> str:
    if not value or not value.isalnum():
        raise ImupipeError(f"Motion-BIDS: the {what} label must be letters and digits, got {value!r}")
    return value


def write_motion_bids(
    root: str | os.PathLike[str],
    time_s: np.ndarray,
    channels: Sequence[tuple[MotionChannel, np.ndarray]],
    rate_hz: float,
    *,
    subject: str = "01",
    task: str = "sittostand",
    tracksys: str = "imu",
    derivative: bool = False,
    sidecar: Mapping[str, object] | None = None,
    float_format: str = "%.17g",
) -> Path:
    """Write one Motion-BIDS recording (and ``dataset_description.json``) under ``root``; returns the
    ``*_motion.tsv``.

    Args:
        root: Dataset folder.
        time_s: (N,) sample instants [s], written as the LATENCY channel from the first sample.
        channels: (channel, (N,) values) pairs in column order; NaN is written as ``n/a``.
        rate_hz: ``SamplingFrequency`` [Hz].
        subject: ``sub-`` label (letters and digits).
        task: ``task-`` label.
        tracksys: ``tracksys-`` label.
        derivative: Mark the dataset ``DatasetType: derivative`` (generated by imupipe).
        sidecar: More ``*_motion.json`` keys (``TaskDescription``...).
        float_format: printf format of the values (``%.17g`` round-trips float64 exactly).

    Raises:
        ImupipeError: A bad label, a channel of the wrong length, a non-positive rate or a time column that does
            not increase.
    """
    t = np.asarray(time_s, dtype=float)
    if not (math.isfinite(rate_hz) and rate_hz > 0):
        raise ImupipeError(f"Motion-BIDS: SamplingFrequency must be positive, got {rate_hz!r}")
    if t.ndim != 1 or t.size == 0 or (t.size > 1 and not np.all(np.diff(t) > 0)):
        raise ImupipeError("Motion-BIDS: time_s must be a non-empty increasing (N,) array")
    names = [ch.name for ch, _ in channels]
    if len(set(names)) != len(names) or "latency" in names:
        raise ImupipeError("Motion-BIDS: channel names must be unique (and not 'latency')")
    columns = {"latency": t - t[0]}
    for ch, values in channels:
        v = np.asarray(values, dtype=float)
        if v.shape != t.shape:
            raise ImupipeError(f"Motion-BIDS: channel {ch.name} has shape {v.shape}, expected {t.shape}")
        columns[ch.name] = v
    sub, task, tracksys = _label(subject, "subject"), _label(task, "task"), _label(tracksys, "tracksys")
    folder = Path(root) / f"sub-{sub}" / "motion"
    stem = f"sub-{sub}_task-{task}_tracksys-{tracksys}"
    every = [MotionChannel("latency", "LATENCY", "n/a", "n/a", "s"), *(ch for ch, _ in channels)]
    table = "\t".join(_CHANNEL_COLUMNS) + "\n"
    table += "".join("\t".join((c.name, c.component, c.type, c.tracked_point, c.units)) + "\n" for c in every)
    counts: dict[str, int] = {}
    for ch in every:
        counts[f"{ch.type}ChannelCount"] = counts.get(f"{ch.type}ChannelCount", 0) + 1
    meta: dict[str, object] = {
        "SamplingFrequency": float(rate_hz),
        "TaskName": task,
        "TrackingSystemName": tracksys,
        "MotionChannelCount": len(every),
        "TrackedPointsCount": len({c.tracked_point for c, _ in channels}),
        "RotationRule": "right-hand",
        "RecordingDuration": float(t[-1] - t[0]),
        **counts,
        **dict(sidecar or {}),
    }
    description: dict[str, object] = {"Name": f"imupipe {task}", "BIDSVersion": "1.9.0"}
    if derivative:
        description |= {
            "DatasetType": "derivative",
            "GeneratedBy": [{"Name": "imupipe", "Version": __version__}],
        }
    else:
        description |= {"DatasetType": "raw", "GeneratedBy": [{"Name": "imupipe", "Version": __version__}]}
    motion = folder / f"{stem}_motion.tsv"
    # in row blocks straight into the temporary file: the table as one string (and its encoded copy) held
    # ~0.4 GB at 60 minutes (24 channels, 360 000 rows)
    channel_values = list(columns.values())
    with atomic_path(motion) as tmp, open(tmp, "w", encoding="utf-8", newline="") as fh:
        for start in range(0, t.size, _ROWS_PER_BLOCK):
            fh.write(
                tsv_block([v[start : start + _ROWS_PER_BLOCK] for v in channel_values], float_format, "n/a")
            )
    write_text(folder / f"{stem}_channels.tsv", table)
    write_text(folder / f"{stem}_motion.json", json.dumps(meta, indent=2, allow_nan=False) + "\n")
    write_json(Path(root) / "dataset_description.json", description)
    return motion


#: Where the result folder holds the Motion-BIDS derivative (relative to the result folder).
DERIVATIVE_FOLDER = "motion_bids"


def write_results_derivative(
    root: str | os.PathLike[str],
    time_s: np.ndarray,
    quats_wxyz_by_name: Mapping[str, np.ndarray],
    joint_angles_rad: Mapping[str, np.ndarray],
    segment_angles_rad: Mapping[str, np.ndarray],
    rate_hz: float,
) -> list[Path]:
    """imupipe's results as a Motion-BIDS derivative dataset under ``root`` (``<result>/motion_bids``): the fused
    orientations (sensor -> world, world z up; tracked points named as the columns of ``orientations.sto``) and
    the sagittal joint and segment angles (contract convention, written in degrees). Returns the files written.

    Raises:
        ImupipeError: As :func:`write_motion_bids`.
    """
    channels = derivative_channels(quats_wxyz_by_name, joint_angles_rad, segment_angles_rad)
    motion = write_motion_bids(
        root,
        time_s,
        channels,
        rate_hz,
        tracksys="imupipe",
        derivative=True,
        float_format="%.12g",
        sidecar={
            "Description": "imupipe results: ORNT quat_w..quat_z per sensor are its fused orientation, sensor to "
            "world (world z up, the trial's global frame); JNTANG per joint and ORNT y per segment are the sagittal "
            "angles about the mediolateral axis pointing left (all zero standing upright with the arms hanging), "
            "in degrees.",
        },
    )
    stem = motion.name[: -len("_motion.tsv")]
    folder = motion.parent
    return [
        Path(root) / "dataset_description.json",
        motion,
        folder / f"{stem}_channels.tsv",
        folder / f"{stem}_motion.json",
    ]
