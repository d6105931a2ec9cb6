"""Parameters of the orientation filter, in physical units, with documented Xsens MTw Awinda defaults.

The defaults come from the MTw Awinda datasheet (gyroscope noise density 0.01 deg/s/sqrt(Hz), bias stability
10 deg/h; accelerometer noise density 200 ug/sqrt(Hz)) plus modelling terms a datasheet cannot give: how much
body acceleration the accelerometer sees during slow human motion, how well the magnetometer gives the heading
indoors, how far the field may deviate from the one seen at the static start before a sample is rejected, and
how wrong a bridged rate may be across a dropout. The same values are used for every sensor of a trial;
none is fitted to a recording.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from imupipe.errors import ConfigError

DEG = math.pi / 180.0
#: Standard gravity [m/s^2], the magnitude the accelerometer gate compares |acc| with.
STANDARD_GRAVITY_MPS2 = 9.80665


#: The fusion modes (:class:`FusionParams` ``mode``).
FusionMode = Literal["9axis", "6axis", "onboard"]


@dataclass(frozen=True)
class FusionParams:
    """Settings of :func:`imupipe.fusion.fuse_sensor` / :func:`imupipe.fusion.fuse_trial`.

    Attributes:
        mode: ``"9axis"`` (gyro + accelerometer + magnetometer heading), ``"6axis"`` (no magnetometer: the
            heading starts at the sensor's initial horizontal x axis and is integrated from the gyro) or
            ``"onboard"`` (no filter: each sensor's orientation is its file's on-board XKF3hm estimate, turned
            into the z-up world; for exports without a gyroscope, see :mod:`imupipe.fusion.onboard`).
        onboard_attitude_std_rad: ``"onboard"`` mode: 1-sigma tilt (roll/pitch) error of the on-board
            orientation [rad], reported as its attitude std about the world x and y axes (the heading axis gets
            ``mag_heading_std_rad``); 0.75 deg, the MTw's dynamic roll/pitch accuracy (RMS).
        gyro_noise_density_rad_s_rthz: Gyroscope white-noise density [rad/s/sqrt(Hz)]; MTw: 0.01 deg/s/sqrt(Hz).
            Sets the angle random walk of the prediction, Q_theta = density^2 * dt.
        gyro_scale_std: Relative error of the measured rate (residual scale factor, cross-axis sensitivity,
            misalignment after calibration) [-]; each step adds (value * |omega| * dt)^2 to the attitude variance,
            so the gyro is trusted less while the sensor turns fast. MTw: a few tenths of a percent. 0 disables.
        gyro_bias_random_walk_rad_s2_rthz: Bias random walk [rad/s^2/sqrt(Hz)] (Q_bias = value^2 * dt). Default
            2e-5: the bias may wander ~0.03 deg/s (1 sigma) over 10 min, ten times the MTw's 10 deg/h in-run
            stability, to allow for thermal drift.
        gap_rate_std_rad_s: Std of the error of the rate assumed across a gap [rad/s] (rows without a sample are
            bridged with the cubic through the two samples on each side of the gap, a straight line past 0.5 s,
            :mod:`imupipe.fusion.bridge`; a single long step uses the mean of its end rates). The error is taken constant over the gap, so the attitude std grows to
            value * gap duration: 0.1 rad/s (~6 deg/s, smooth human motion) gives 2.9 deg after a 0.5 s dropout.
            0 trusts the bridged rate fully.
        acc_noise_density_mps2_rthz: Accelerometer white-noise density [m/s^2/sqrt(Hz)]; MTw: 200 ug/sqrt(Hz).
        acc_motion_std_mps2: Std of the body (non-gravitational) acceleration seen during slow human motion
            [m/s^2], per horizontal axis, taken as white: the floor of the accelerometer measurement noise.
            Typical 0.3-1.
        acc_adaptive_gain: Body-acceleration variance per unit of the moving mean of (|a| - g)^2 over
            ``acc_motion_window_s`` [-]; the filter weighs it as a disturbance of correlation time
            ``acc_motion_correlation_s`` (:mod:`imupipe.fusion.noise`): the faster the movement around a sample,
            the less its accelerometer counts, the same for every sample of the movement. 0 disables.
        acc_motion_window_s: Centred window of the moving means of (|a| - g)^2 and of |a| - g [s]; about a
            movement's duration. Typical 2.
        acc_motion_correlation_s: Correlation time of the body's acceleration [s]: a sample in a movement counts
            ``(1 + exp(-dt/tau)) / (1 - exp(-dt/tau))`` (~ 2 tau / dt) times less than a white one of the same
            size. 0: white (every sample independent). Typical 0.1 (the trunk's horizontal acceleration in a chair
            rise keeps its direction for 0.13-0.35 s).
        acc_gate_mps2: Accelerometer samples where the moving mean of |a| - g (over ``acc_motion_window_s``)
            is off by more than this are not used [m/s^2]: a wrong scale or unit, a sustained acceleration no
            human movement has (a movement's vertical acceleration averages out over the window). Typical 1.0.
        mag_heading_std_rad: Std of the magnetometer heading [rad] (residual soft iron, field inhomogeneity);
            2 deg, the MTw's dynamic heading accuracy.
        mag_correlation_s: Correlation time of the heading error [s] (a disturbance persists while the segment
            stays near its source, a soft-iron residual while the orientation stays the same: about half a
            movement): the heading update counts ~ 2 tau / dt times less than white noise of
            ``mag_heading_std_rad`` would. 0: white. Typical 0.5.
        mag_norm_gate: Magnetometer samples whose norm differs from the static-start norm by more than this
            fraction are not used [-]. Typical 0.05-0.1.
        mag_dip_gate_rad: Magnetometer samples whose dip angle differs from the static-start dip by more than
            this are not used [rad]. Typical 5 deg.
        static_window_s: Length of the static period at the start used to initialise tilt (mean gravity), heading
            (mean field), gyro bias (mean rate) and the reference field [s]. Typical 1-2 s.
        static_max_rate_rad_s: The start window counts as static (and its mean rate is taken as the bias) when
            the RMS deviation of the rate from its window mean stays below this [rad/s]; otherwise the bias
            starts at 0 with ``bias_init_std_rad_s``. Typical 3 deg/s (standing sway passes).
        bias_init_std_rad_s: Initial bias std [rad/s]: how far the mean rate of a quiet (but not perfectly still)
            start can be from the bias, or the bias itself (MTw residual bias ~0.5 deg/s) when the start is not
            static and the bias starts at 0.
        heading_init_std_rad: Initial heading std [rad] (9-axis; the heading of a 6-axis run is defined by its
            start and carries no initial uncertainty).
        tilt_init_std_rad: Initial tilt std [rad].
        smoother: Run the backward Rauch-Tung-Striebel pass (every sample uses past and future samples).
    """

    mode: FusionMode = "9axis"
    onboard_attitude_std_rad: float = 0.75 * DEG
    gyro_noise_density_rad_s_rthz: float = 0.01 * DEG
    gyro_scale_std: float = 0.003
    gyro_bias_random_walk_rad_s2_rthz: float = 2e-5
    gap_rate_std_rad_s: float = 0.1
    acc_noise_density_mps2_rthz: float = 200e-6 * STANDARD_GRAVITY_MPS2
    acc_motion_std_mps2: float = 0.5
    acc_adaptive_gain: float = 1.0
    acc_motion_window_s: float = 2.0
    acc_motion_correlation_s: float = 0.1
    acc_gate_mps2: float = 1.0
    mag_heading_std_rad: float = 2.0 * DEG
    mag_correlation_s: float = 0.5
    mag_norm_gate: float = 0.05
    mag_dip_gate_rad: float = 5.0 * DEG
    static_window_s: float = 1.0
    static_max_rate_rad_s: float = 3.0 * DEG
    bias_init_std_rad_s: float = 0.5 * DEG
    heading_init_std_rad: float = 5.0 * DEG
    tilt_init_std_rad: float = 1.0 * DEG
    smoother: bool = True

    def __post_init__(self) -> None:
        if self.mode not in ("9axis", "6axis", "onboard"):
            raise ConfigError(f"fusion.mode must be '9axis', '6axis' or 'onboard', got {self.mode!r}")
        positive = (
            "onboard_attitude_std_rad",
            "gyro_noise_density_rad_s_rthz",
            "gyro_bias_random_walk_rad_s2_rthz",
            "acc_noise_density_mps2_rthz",
            "acc_gate_mps2",
            "acc_motion_window_s",
            "mag_heading_std_rad",
            "mag_norm_gate",
            "mag_dip_gate_rad",
            "static_window_s",
            "bias_init_std_rad_s",
            "heading_init_std_rad",
            "tilt_init_std_rad",
        )
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"fusion.{name} must be a positive finite number, got {value!r}")
        non_negative = (
            "gyro_scale_std",
            "gap_rate_std_rad_s",
            "acc_motion_std_mps2",
            "acc_adaptive_gain",
            "acc_motion_correlation_s",
            "mag_correlation_s",
            "static_max_rate_rad_s",
        )
        for name in non_negative:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
                raise ConfigError(f"fusion.{name} must be a non-negative finite number, got {value!r}")

    @property
    def use_mag(self) -> bool:
        """True in 9-axis mode (the on-board estimate of ``"onboard"`` mode used its own magnetometer)."""
        return self.mode == "9axis"
