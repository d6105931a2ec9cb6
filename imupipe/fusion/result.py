"""What the fusion hands on: each sensor's orientation on the trial's time base, whatever produced it (the
filter and smoother of :mod:`.orientation`, or the files' on-board estimates of :mod:`.onboard`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from imupipe.fusion.params import FusionParams


@dataclass(frozen=True)
class SensorOrientation:
    """One sensor's estimated orientation on the trial's time base (N rows; NaN outside the sensor's samples).

    Attributes:
        world_from_sensor_quat_wxyz: (N, 4) smoothed (or filtered, without smoother) orientation, scalar first.
        attitude_std_rad: (N, 3) 1-sigma of the attitude error about the world x, y (tilt) and z (heading) axes.
        gyro_bias_rad_s: (N, 3) gyro bias estimate in the sensor frame [rad/s] (float32 from the filter).
        filtered_quat_wxyz: (N, 4) the forward filter's (causal) orientation (float32 from the filter when it
            is smoothed; without the smoother the output array itself).
        acc_flag: (N,) int8: 0 no sample, 1 accelerometer update used, 2 rejected by the gate.
        mag_flag: (N,) int8: same for the magnetometer heading update.
        stats: ``mode`` (``"6axis"`` also when a 9-axis run has no magnetometer; ``"onboard"``: the file's own
            orientation, with ``source``, ``samples``, ``invalid_rows``, ``onboard_global_frame`` and its
            ``onboard_global_frame_source`` only), ``samples``;
            ``acc_innovation_mean_mps2`` (world x, y), ``acc_innovation_rms_mps2`` (RMS of the horizontal
            innovation's norm), ``acc_nis_mean`` (2 dof: ~2 when the noise model is consistent),
            ``acc_gated_fraction``; in 9-axis mode the same for the heading (``mag_innovation_mean_rad``,
            ``mag_innovation_rms_rad``, ``mag_nis_mean`` (1 dof), ``mag_gated_fraction``) and the reference
            field (``mag_norm_ref_au``, ``mag_dip_ref_rad``); ``final_gyro_bias_rad_s``,
            ``initial_gyro_bias_rad_s``, ``static_start``, ``static_samples``, ``smoother_failures`` (rows where
            the prior covariance was not positive definite; 0 normally). Fractions are of the rows with a sample.
    """

    world_from_sensor_quat_wxyz: np.ndarray
    attitude_std_rad: np.ndarray
    gyro_bias_rad_s: np.ndarray
    filtered_quat_wxyz: np.ndarray
    acc_flag: np.ndarray
    mag_flag: np.ndarray
    stats: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class FusionResult:
    """Orientation of every sensor of a trial.

    Attributes:
        time_s: (N,) the trial's time base [s].
        sensors: Device ID -> :class:`SensorOrientation`.
        global_frame: World frame of the quaternions (``"NWU"`` or ``"ENU"``, z up).
        params: The parameters used.
    """

    time_s: np.ndarray
    sensors: dict[str, SensorOrientation]
    global_frame: str
    params: FusionParams

    def stats(self) -> dict[str, dict[str, Any]]:
        """Per-sensor statistics (JSON-friendly)."""
        return {dev: s.stats for dev, s in self.sensors.items()}
