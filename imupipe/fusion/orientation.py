"""Orientation of every sensor of a trial: static initialisation, forward error-state filter, RTS smoother
(or, in ``"onboard"`` mode, the files' own orientations: :mod:`imupipe.fusion.onboard`).

``fuse_sensor`` works on plain arrays; ``fuse_trial`` runs it on every sensor of a :class:`SyncedTrial` and
expresses the result in the trial's global frame (NWU: magnetic north on +x; ENU: north on +y; z up).
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from imupipe.errors import CalibrationError, ConfigError, ImupipeError
from imupipe.fusion import filter as F
from imupipe.fusion.bridge import interval_rates
from imupipe.fusion.filter import allocate_forward, forward_pass
from imupipe.fusion.initial import StaticInit, initialise_from_static
from imupipe.fusion.noise import heading_variance, tilt_noise
from imupipe.fusion.onboard import orientation_from_onboard, world_frame_of_onboard
from imupipe.fusion.params import STANDARD_GRAVITY_MPS2, FusionParams
from imupipe.fusion.result import FusionResult, SensorOrientation
from imupipe.fusion.smoother import rts_pass
from imupipe.io.streams import SyncedSensor, SyncedTrial

#: Heading of the horizontal magnetic field in each supported global frame [rad].
HEADING_OF_NORTH_RAD = {"NWU": 0.0, "ENU": 0.5 * math.pi, "unknown": 0.0}


def _stats(sums: np.ndarray, bias_final: np.ndarray, init: StaticInit, use_mag: bool) -> dict[str, Any]:
    """Per-sensor statistics from the forward pass's sums (JSON-friendly floats and lists)."""
    n = max(sums[F.SUM_SAMPLES], 1.0)
    n_acc = sums[F.SUM_ACC_USED]
    nan = math.nan
    out: dict[str, Any] = {
        "mode": "9axis" if use_mag else "6axis",
        "samples": int(sums[F.SUM_SAMPLES]),
        "acc_innovation_mean_mps2": [float(sums[F.SUM_ACC_X] / n_acc), float(sums[F.SUM_ACC_Y] / n_acc)]
        if n_acc
        else [nan, nan],
        "acc_innovation_rms_mps2": float(math.sqrt(sums[F.SUM_ACC_SQ] / n_acc)) if n_acc else nan,
        "acc_nis_mean": float(sums[F.SUM_ACC_NIS] / n_acc) if n_acc else nan,
        "acc_gated_fraction": float(sums[F.SUM_ACC_GATED] / n),
        "final_gyro_bias_rad_s": [float(v) for v in bias_final],
        "initial_gyro_bias_rad_s": [float(v) for v in init.gyro_bias_rad_s],
        "static_start": init.is_static,
        "static_samples": init.n_samples,
    }
    if use_mag:
        n_mag = sums[F.SUM_MAG_USED]
        out.update(
            mag_innovation_mean_rad=float(sums[F.SUM_MAG] / n_mag) if n_mag else nan,
            mag_innovation_rms_rad=float(math.sqrt(sums[F.SUM_MAG_SQ] / n_mag)) if n_mag else nan,
            mag_nis_mean=float(sums[F.SUM_MAG_NIS] / n_mag) if n_mag else nan,
            mag_gated_fraction=float(sums[F.SUM_MAG_GATED] / n),
            mag_norm_ref_au=init.mag_norm_ref_au,
            mag_dip_ref_rad=init.mag_dip_ref_rad,
        )
    return out


def fuse_sensor(
    time_s: np.ndarray,
    valid: np.ndarray,
    acc_in_sensor_mps2: np.ndarray,
    gyr_in_sensor_rad_s: np.ndarray,
    mag_in_sensor_au: np.ndarray | None,
    params: FusionParams,
    *,
    heading_ref_rad: float = 0.0,
) -> SensorOrientation:
    """Estimate one sensor's world_from_sensor orientation.

    Args:
        time_s: (N,) increasing sample times [s]; steps may be irregular (each prediction uses its real dt).
        valid: (N,) True where the row holds a sample; other rows are bridged by prediction.
        acc_in_sensor_mps2: (N, 3) specific force in the sensor frame [m/s^2] (+g on the up axis at rest).
        gyr_in_sensor_rad_s: (N, 3) angular rate of the sensor in the sensor frame [rad/s].
        mag_in_sensor_au: (N, 3) magnetic field in the sensor frame [a.u.], or None (6-axis).
        params: Filter settings.
        heading_ref_rad: Heading of the horizontal magnetic field in the world frame [rad] (0 = north on +x).

    Raises:
        ConfigError: ``params.mode`` is ``"onboard"`` (no filter to run: see :func:`fuse_trial`).
        ImupipeError: Mismatched shapes or a time base that is not strictly increasing.
        CalibrationError: No usable sample.
    """
    if params.mode == "onboard":
        raise ConfigError(
            'fusion: fuse_sensor runs the filter; mode "onboard" takes the file\'s orientation (use fuse_trial)'
        )
    t = np.ascontiguousarray(time_s, dtype=float)
    acc = np.ascontiguousarray(acc_in_sensor_mps2, dtype=float)
    gyr = np.ascontiguousarray(gyr_in_sensor_rad_s, dtype=float)
    n = t.shape[0]
    shapes_ok = acc.shape == (n, 3) and gyr.shape == (n, 3) and np.shape(valid) == (n,)
    if mag_in_sensor_au is not None:
        shapes_ok = shapes_ok and np.shape(mag_in_sensor_au) == (n, 3)
    if t.ndim != 1 or not shapes_ok:
        raise ImupipeError(f"fusion: expected time (N,), valid (N,) and (N, 3) signals, got time {t.shape}, "
                           f"acc {acc.shape}, gyr {gyr.shape}")  # fmt: skip
    if n > 1 and not np.all(np.diff(t) > 0):
        raise ImupipeError("fusion: time_s must be strictly increasing")
    has_sample = np.asarray(valid, dtype=bool) & np.isfinite(gyr).all(axis=1)
    if not has_sample.any():
        raise CalibrationError("fusion: the sensor has no sample with a finite gyro reading")
    use_mag = params.use_mag and mag_in_sensor_au is not None
    mag = np.ascontiguousarray(mag_in_sensor_au, dtype=float) if use_mag else np.full((n, 3), np.nan)
    start = int(np.argmax(has_sample))
    stop = n - int(np.argmax(has_sample[::-1]))
    dt_nominal_s = float(np.median(np.diff(t[: min(n, 2001)]))) if n > 1 else 1.0
    gyr_rows = interval_rates(t, has_sample, gyr, dt_nominal_s)
    init = initialise_from_static(t, has_sample, acc, gyr, mag if use_mag else None, params, heading_ref_rad)
    fw = allocate_forward(n, start, stop)
    sums = np.zeros(F.N_SUMS)
    tilt = tilt_noise(has_sample, acc, dt_nominal_s, params)
    mag_var, mag_white_var = heading_variance(params, dt_nominal_s)
    forward_pass(
        t, has_sample, gyr_rows, acc, mag, start, stop,
        init.world_from_sensor_quat_wxyz.astype(float), init.gyro_bias_rad_s.astype(float), init.cov,
        params.gyro_noise_density_rad_s_rthz**2, params.gyro_scale_std**2, params.gyro_bias_random_walk_rad_s2_rthz**2,
        params.gap_rate_std_rad_s**2, dt_nominal_s, tilt.var_mps2_sq, tilt.white_var_mps2_sq, tilt.gated,
        STANDARD_GRAVITY_MPS2, use_mag, mag_var, mag_white_var, heading_ref_rad,
        init.mag_norm_ref_au if use_mag else 1.0, params.mag_norm_gate,
        init.mag_dip_ref_rad if use_mag else 0.0, params.mag_dip_gate_rad,
        fw.quat_post_wxyz, fw.bias_post_rad_s, fw.cov_post_packed, fw.quat_prior_wxyz, fw.a_block, fw.process_var,
        fw.acc_innov_mps2, fw.acc_nis, fw.acc_flag, fw.mag_innov_rad, fw.mag_nis, fw.mag_flag, sums,
    )  # fmt: skip
    if params.smoother:
        quat, bias, cov_diag = np.empty((n, 4)), np.empty((n, 3)), np.empty((n, 6))
        for arr in (quat, bias, cov_diag):
            arr[:start] = np.nan
            arr[stop:] = np.nan
        failures = rts_pass(
            start, stop, fw.quat_post_wxyz, fw.bias_post_rad_s, fw.cov_post_packed, fw.quat_prior_wxyz,
            fw.a_block, fw.process_var, quat, bias, cov_diag,
        )  # fmt: skip
    else:
        failures = 0
        quat, bias = fw.quat_post_wxyz, fw.bias_post_rad_s
        cov_diag = np.full((n, 6), np.nan)
        cov_diag[start:stop] = fw.cov_post_packed[start:stop][:, [0, 6, 11, 15, 18, 20]]  # packed diagonal
    stats = _stats(sums, bias[stop - 1], init, use_mag)
    stats["smoother_failures"] = int(failures)  # rows where P_{k+1|k} was not positive definite
    return SensorOrientation(
        world_from_sensor_quat_wxyz=quat,
        attitude_std_rad=np.sqrt(np.maximum(cov_diag[:, :3], 0.0)),
        # diagnostics no later stage reads: float32 (7 digits: 1e-10 rad/s of a bias, 1e-7 of a quaternion);
        # without the smoother the filtered orientation is the output itself (the same array)
        gyro_bias_rad_s=bias.astype(np.float32),
        filtered_quat_wxyz=fw.quat_post_wxyz.astype(np.float32) if params.smoother else quat,
        acc_flag=fw.acc_flag,
        mag_flag=fw.mag_flag,
        stats=stats,
    )


def _require_filter_streams(dev: str, sensor: SyncedSensor) -> None:
    """Raise when the filter lacks a stream; name the on-board orientation when the file has one, because
    switching to it is the user's decision (it is another estimator), never made silently."""
    missing = [
        name
        for name, value in (
            ("accelerometer", sensor.acc_in_sensor_mps2),
            ("gyroscope", sensor.gyr_in_sensor_rad_s),
        )
        if value is None
    ]
    if not missing:
        return
    what = " or ".join(missing)
    if sensor.global_from_sensor_quat_wxyz is not None:
        raise CalibrationError(
            f"fusion: sensor {dev} has no {what} stream; its file has the on-board orientation: set [fusion] "
            'mode = "onboard" to use it',
            device_id=dev,
        )
    raise CalibrationError(
        f"fusion: sensor {dev} has no {what} stream (the filter needs Acc_X..Z and Gyr_X..Z) and no on-board "
        "orientation",
        device_id=dev,
    )


def _onboard_trial(trial: SyncedTrial, params: FusionParams) -> FusionResult:
    """``"onboard"`` mode: every sensor's file orientation in the z-up world (see :mod:`.onboard`)."""
    frame, world_from_global, evidence = world_frame_of_onboard(trial)
    sensors = {
        dev: orientation_from_onboard(s, params, world_from_global, evidence)
        for dev, s in trial.sensors.items()
    }
    return FusionResult(
        time_s=np.asarray(trial.time_s, dtype=float), sensors=sensors, global_frame=frame, params=params
    )


def fuse_trial(trial: SyncedTrial, params: FusionParams | None = None, *, workers: int = 1) -> FusionResult:
    """Run :func:`fuse_sensor` on every sensor of ``trial``; quaternions are world_from_sensor in the trial's
    global frame (``"unknown"`` is treated as NWU).

    Args:
        trial: Synchronised streams.
        params: Filter settings (defaults: :class:`FusionParams`).
        workers: Threads, one sensor each (the numba kernels release the GIL); 1 runs sequentially.

    In ``"onboard"`` mode no filter runs: each sensor's orientation is its file's on-board estimate
    (:mod:`imupipe.fusion.onboard`), with the same result type.

    Raises:
        CalibrationError: A sensor has no accelerometer or gyro stream (the message points at ``"onboard"`` mode
            when its file has an on-board orientation), or no usable sample; in ``"onboard"`` mode, a sensor
            without an on-board orientation.
    """
    params = params or FusionParams()
    if params.mode == "onboard":
        return _onboard_trial(trial, params)
    frame = trial.global_frame if trial.global_frame in HEADING_OF_NORTH_RAD else "unknown"
    for dev, sensor in trial.sensors.items():
        _require_filter_streams(dev, sensor)

    def one(dev: str) -> SensorOrientation:
        s = trial.sensors[dev]
        assert s.acc_in_sensor_mps2 is not None and s.gyr_in_sensor_rad_s is not None
        return fuse_sensor(
            trial.time_s, s.valid, s.acc_in_sensor_mps2, s.gyr_in_sensor_rad_s, s.mag_in_sensor_au, params,
            heading_ref_rad=HEADING_OF_NORTH_RAD[frame],
        )  # fmt: skip

    devices = list(trial.sensors)
    if workers > 1 and len(devices) > 1:
        with ThreadPoolExecutor(max_workers=min(workers, len(devices))) as pool:
            out = dict(zip(devices, pool.map(one, devices), strict=True))
    else:
        out = {dev: one(dev) for dev in devices}
    return FusionResult(
        time_s=np.asarray(trial.time_s, dtype=float),
        sensors=out,
        global_frame="NWU" if frame == "unknown" else frame,
        params=params,
    )
