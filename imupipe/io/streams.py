"""The synchronised streams a trial is turned into: the interface between ingestion and every later stage.

Frames: ``*_in_sensor`` vectors are expressed in the sensor's own frame; on-board orientations are
``global_from_sensor`` (sensor -> the file's global frame, NWU or ENU, z up). Time comes from the unwrapped 16-bit
PacketCounter and the rate, never from the row index: sample ``k`` of the common time base is counter
``counter[k]`` and time ``time_s[k] = (counter[k] - counter[0]) / rate_hz``. Rows absent from a file (dropped
packets) are NaN with ``valid[k] = False``; they are never compressed away.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SensorGapReport:
    """What one sensor's file contains, in counter terms (unwrapped counters)."""

    device_id: str
    path: str
    rows: int
    first_counter: int
    last_counter: int
    dropped_packets: int
    #: Each gap as (last counter before it, first counter after it, missing packets).
    gaps: tuple[tuple[int, int, int], ...] = ()
    #: Column names as in the file.
    columns: tuple[str, ...] = ()
    #: Where the device ID came from: ``"file name"``, ``"header"``, ``"file stem"``, ``"table"``,
    #: ``"tracked point"``.
    device_id_source: str = "file name"
    #: Rows of the file masked as impossible (non-finite, out of range, not a rotation): absent samples.
    masked_rows: int = 0
    #: A time column's jitter about the uniform grid: ``jitter_rms_s``, ``jitter_max_s`` [s]; empty otherwise.
    timing: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class SyncedSensor:
    """One sensor's signals on the trial's common time base, shape (N, ...), NaN where ``valid`` is False.

    Attributes:
        device_id: Xsens device ID, e.g. ``"00B421AF"``.
        valid: (N,) True where the file had a sample for this counter (after optional short-gap interpolation,
            interpolated samples stay False here and are listed in ``interpolated``).
        acc_in_sensor_mps2: (N, 3) specific force (reads +9.81 on the up axis at rest) [m/s^2], or None.
        gyr_in_sensor_rad_s: (N, 3) angular rate of the sensor relative to the world, in the sensor frame [rad/s].
        mag_in_sensor_au: (N, 3) magnetic field, arbitrary units normalised to ~1 [-], or None.
        global_from_sensor_quat_wxyz: (N, 4) the sensor's own (XKF3hm) orientation, scalar first, or None.
        interpolated: (N,) True where a short gap was filled by interpolation.
    """

    device_id: str
    valid: np.ndarray
    acc_in_sensor_mps2: np.ndarray | None = None
    gyr_in_sensor_rad_s: np.ndarray | None = None
    mag_in_sensor_au: np.ndarray | None = None
    global_from_sensor_quat_wxyz: np.ndarray | None = None
    interpolated: np.ndarray | None = None


@dataclass(frozen=True)
class SyncedTrial:
    """All sensors of one trial on the common span (the intersection of the sensors' counter ranges).

    Attributes:
        rate_hz: Sample rate [Hz].
        rate_source: Where the rate came from: ``"header"``, ``"SampleTimeFine"``, ``"config"``.
        counter: (N,) unwrapped counters of the common time base, contiguous (step 1).
        time_s: (N,) time [s], 0 at the first common sample.
        sensors: Device ID -> signals, in a deterministic order (sorted by device ID).
        segment_of_sensor: Device ID -> segment name (``shank``...) where a mapping was given.
        global_frame: ``"NWU"`` or ``"ENU"`` as detected from the data; ``"unknown"`` when it cannot be told.
        header_global_frame: What the headers say (``None`` when they say nothing).
        reports: Per-sensor counter report (first/last counter, dropped packets, gaps).
        warnings: Human-readable warnings (header/data frame disagreement, ...).
        source_files: Paths of the files read, in the order of ``sensors``.
        model_frame_of_sensor: Device ID -> OpenSim model frame (``name_in_model`` of an OpenSense mapping, e.g.
            ``tibia_r_imu``), for the sensors a mapping names; the column names of ``orientations.sto``.
    """

    rate_hz: float
    rate_source: str
    counter: np.ndarray
    time_s: np.ndarray
    sensors: dict[str, SyncedSensor]
    segment_of_sensor: dict[str, str] = field(default_factory=dict)
    global_frame: str = "unknown"
    header_global_frame: str | None = None
    reports: tuple[SensorGapReport, ...] = ()
    warnings: tuple[str, ...] = ()
    source_files: tuple[str, ...] = ()
    model_frame_of_sensor: dict[str, str] = field(default_factory=dict)

    @property
    def n_samples(self) -> int:
        """Number of samples of the common time base."""
        return int(self.counter.shape[0])

    def sensor_of_segment(self, segment: str) -> str | None:
        """Device ID mapped to ``segment``, or None."""
        for dev, seg in self.segment_of_sensor.items():
            if seg == segment:
                return dev
        return None
