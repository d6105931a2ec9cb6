"""The files the stages read and write through :mod:`imupipe.io`, from the config and the stages' results.

The ingest and angles stages read recordings with the same ``[input]`` settings (:func:`read_configured`; the
session's calibration recording, :func:`read_calibration_recording`); the
fusion and angles stages write the fused orientations under the same OpenSense column names
(:func:`sto_quaternions`): ``orientations.sto`` (:func:`write_orientations`) and, with the angles, ``angles.csv``,
``angle_derivatives.csv``, ``angles.mot`` and the Motion-BIDS derivative (:func:`write_angle_files`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from imupipe.config import Config
from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.errors import CalibrationError

if TYPE_CHECKING:
    from imupipe.fusion import FusionResult
    from imupipe.io.streams import SyncedTrial
    from imupipe.io.table_layout import TableLayout
    from imupipe.kinematics import AnglesResult

ANGLES = "angles.csv"
DERIVATIVES = "angle_derivatives.csv"
MOT = "angles.mot"


def table_layout(cfg: Config) -> TableLayout | None:
    """The column-mapped table's layout of ``[input.table]`` (None when it maps no sensor)."""
    from imupipe.io.table_layout import layout_from_mapping

    return layout_from_mapping(cfg.input.table.model_dump()) if cfg.input.table.sensors else None


def read_configured(source: Path | list[Path], cfg: Config, **extra: Any) -> SyncedTrial:
    """:func:`imupipe.io.recording.read_recording` of ``source`` with ``[input]``'s format, table, rate and gap.

    Args:
        source: A folder, a file or a list of files.
        cfg: The run's config.
        **extra: Further keywords of ``read_recording`` (``sensors``, ``mapping_xml``, ``side``).
    """
    from imupipe.io.recording import read_recording

    return read_recording(
        source,
        format=cfg.input.format,
        table=table_layout(cfg),
        rate_hz=cfg.input.rate_hz,
        max_interp_gap=cfg.input.max_interp_gap,
        **extra,
    )


def calibration_paths(cfg: Config) -> list[str]:
    """The files or folders of the session's calibration recording, ``[calibration] trial`` (empty: none)."""
    src = cfg.calibration.trial
    return [] if src is None else [src] if isinstance(src, str) else list(src)


def read_calibration_recording(cfg: Config) -> tuple[SyncedTrial, str] | None:
    """The session's calibration recording, read in the test's format (its sensors by device ID, not by segment),
    and how to name its source in messages; None without ``[calibration] trial``."""
    paths = calibration_paths(cfg)
    if not paths:
        return None
    source = paths[0] if len(paths) == 1 else f"{len(paths)} files ({Path(paths[0]).parent})"
    return read_configured(Path(paths[0]) if len(paths) == 1 else [Path(p) for p in paths], cfg), source


def sto_quaternions(trial: SyncedTrial, fusion: FusionResult) -> dict[str, np.ndarray]:
    """Each sensor's ``world_from_sensor_quat_wxyz`` (N, 4) under its .sto column (name_in_model, else <ID>_imu)."""
    from imupipe.io.opensense import sto_column_names

    column = sto_column_names(list(fusion.sensors), trial.model_frame_of_sensor)
    return {column[dev]: s.world_from_sensor_quat_wxyz for dev, s in fusion.sensors.items()}


def write_orientations(path: Path, trial: SyncedTrial, fusion: FusionResult) -> int:
    """Write ``orientations.sto``; the number of sample times left out because some sensor has no orientation.

    OpenSim cannot read a NaN quaternion: rows without an orientation (dropped packets in ``onboard`` mode, where
    nothing bridges them) are left out of the table rather than invented.

    Raises:
        CalibrationError: No sample time at which every sensor has an orientation.
    """
    from imupipe.io.opensense import write_orientations_sto

    quats = sto_quaternions(trial, fusion)
    rows = np.logical_and.reduce([np.all(np.isfinite(q), axis=1) for q in quats.values()])
    if not rows.any():
        raise CalibrationError(
            f"fusion: no sample time at which every sensor has an orientation ({path.name})"
        )
    if rows.all():  # the usual case: no copy of an hour of quaternions
        write_orientations_sto(path, fusion.time_s, quats, trial.rate_hz)
    else:
        write_orientations_sto(
            path, fusion.time_s[rows], {k: q[rows] for k, q in quats.items()}, trial.rate_hz
        )
    return int((~rows).sum())


def write_angle_files(
    out_dir: Path, angles: AnglesResult, trial: SyncedTrial, fusion: FusionResult
) -> tuple[str, ...]:
    """Write the angles' tables, ``angles.mot`` and the Motion-BIDS derivative; their paths under ``out_dir``."""
    from imupipe.io.angles_csv import write_angle_derivatives_csv, write_angles_csv
    from imupipe.io.bids_write import DERIVATIVE_FOLDER, write_results_derivative
    from imupipe.io.opensim_mot import write_mot

    write_angles_csv(out_dir / ANGLES, angles)
    write_angle_derivatives_csv(out_dir / DERIVATIVES, angles)
    time_s = np.asarray(angles.time_s)
    joints = {j: np.asarray(angles.q[j]) for j in JOINTS if j in angles.available}
    write_mot(out_dir / MOT, time_s, joints)
    segments = {s: np.asarray(angles.q[s]) for s in SEGMENTS if s in angles.available}
    quats = sto_quaternions(trial, fusion)
    bids = write_results_derivative(
        out_dir / DERIVATIVE_FOLDER, time_s, quats, joints, segments, trial.rate_hz
    )
    return (ANGLES, DERIVATIVES, MOT, *(p.relative_to(out_dir).as_posix() for p in bids))
