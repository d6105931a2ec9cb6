"""Thresholds of the data-quality checks (:mod:`imupipe.quality`), in physical units, with their reasons.

The defaults separate clean recordings from broken ones by a wide margin: on the synthetic trials (seeds, 9- and
6-axis, 40-128 Hz) and the real MTw pair the gyro agrees with gravity to about 1-3 deg between still windows and
the accelerometer reads g at rest to about 1 %; a reversed axis or a wrong unit gives tens of degrees, a scale
error a few percent or more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from imupipe.constants import RAD_PER_DEG
from imupipe.errors import ConfigError


@dataclass(frozen=True)
class QualityParams:
    """Settings of :func:`imupipe.quality.check_trial`.

    Attributes:
        enabled: Run the checks (False: none, the summary says so).
        refuse: Raise :class:`~imupipe.errors.DataQualityError` when a result would be meaningless (the rules
            are in :mod:`imupipe.quality.verdict`); False reports the same findings as warnings only.
        still_min_duration_s: Shortest still run of a sensor used as a still window [s]; 0.5.
        still_rate_max_rad_s: A sample is still when the smoothed rate at which the measured gravity direction
            turns in the sensor frame is below this [rad/s] (the gyro is not used, so a broken gyro cannot hide
            its own stillness); 0.15, as the static-pose test of the angles stage.
        still_acc_tol: ... and the smoothed specific-force norm is within this fraction of the sensor's own rest
            norm [-] (relative, so that a mis-scaled accelerometer still has still windows); 0.05.
        still_smoothing_s: Moving-average width of the still test [s]; 0.2.
        min_tilt_change_rad: A movement between two still windows is evidence when the measured gravity
            direction or the integrated gyro turns by at least this [rad]; smaller movements agree with any gyro.
            10 deg (a sit-to-stand tilts the thigh ~80 deg, the trunk ~40 deg, the shank ~20 deg).
        max_movement_s: Longer movements between still windows are not used [s]: the integrated gyro drifts with
            the residual bias (0.03 deg/s over 30 s is ~1 deg). 30.
        gyro_gravity_warn_rad: Warn when the median disagreement between the integrated gyro and the change of
            the gravity direction over the movements exceeds this [rad]; 10 deg.
        gyro_gravity_refuse_rad: Refuse above this [rad]: the orientation integrates a gyro that contradicts
            gravity; 30 deg.
        fix_explains_rad: A candidate fix (one axis sign, one unit) explains the data when its median
            disagreement is below this [rad] while the data as read and every other candidate exceed
            ``gyro_gravity_warn_rad``; 5 deg.
        acc_norm_warn_fraction: Warn when the accelerometer norm at rest is off g by more than this fraction [-];
            0.03 (the MTw's is within ~1 %).
        saturation_min_samples: A flat top is at least this many consecutive samples exactly at an axis's
            extreme value [samples]; 4 (a natural peak of floating-point samples repeats its value at most once
            or twice).
        nis_warn_factor: Warn when a filter innovation's mean normalised innovation squared exceeds this many
            times its degrees of freedom (2 for the tilt, 1 for the heading; consistent noise gives about 1x) [-];
            25. Clean recordings give at most 0.7x for the tilt and up to 12x for the heading of a synthetic
            seated start (the chair's magnet disturbs the reference field the filter takes at the start); a
            reversed axis or a wrong unit gives 30-350x.
        acc_gated_warn_fraction: Warn when the filter rejected the accelerometer on more than this fraction of
            a sensor's samples [-] (the tilt is then corrected rarely); 0.5 (clean: at most 0.11).
    """

    enabled: bool = True
    refuse: bool = True
    still_min_duration_s: float = 0.5
    still_rate_max_rad_s: float = 0.15
    still_acc_tol: float = 0.05
    still_smoothing_s: float = 0.2
    min_tilt_change_rad: float = 10.0 * RAD_PER_DEG
    max_movement_s: float = 30.0
    gyro_gravity_warn_rad: float = 10.0 * RAD_PER_DEG
    gyro_gravity_refuse_rad: float = 30.0 * RAD_PER_DEG
    fix_explains_rad: float = 5.0 * RAD_PER_DEG
    acc_norm_warn_fraction: float = 0.03
    saturation_min_samples: int = 4
    nis_warn_factor: float = 25.0
    acc_gated_warn_fraction: float = 0.5

    def __post_init__(self) -> None:
        positive = (
            "still_min_duration_s",
            "still_rate_max_rad_s",
            "still_acc_tol",
            "still_smoothing_s",
            "min_tilt_change_rad",
            "max_movement_s",
            "gyro_gravity_warn_rad",
            "gyro_gravity_refuse_rad",
            "fix_explains_rad",
            "acc_norm_warn_fraction",
            "nis_warn_factor",
            "acc_gated_warn_fraction",
        )
        for name in positive:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
                raise ConfigError(f"quality.{name} = {value!r}: expected a positive finite number")
            if value <= 0:
                raise ConfigError(f"quality.{name} = {value!r}: expected a positive finite number")
        if isinstance(self.saturation_min_samples, bool) or not (
            isinstance(self.saturation_min_samples, int) and self.saturation_min_samples >= 2
        ):
            raise ConfigError(
                f"quality.saturation_min_samples = {self.saturation_min_samples!r}: expected an integer >= 2"
            )
        if self.gyro_gravity_refuse_rad < self.gyro_gravity_warn_rad:
            raise ConfigError(
                f"quality.gyro_gravity_refuse_rad = {self.gyro_gravity_refuse_rad!r} is below "
                f"quality.gyro_gravity_warn_rad = {self.gyro_gravity_warn_rad!r}: expected refuse >= warn"
            )
        if self.fix_explains_rad >= self.gyro_gravity_warn_rad:
            raise ConfigError(
                f"quality.fix_explains_rad = {self.fix_explains_rad!r}: expected below "
                f"quality.gyro_gravity_warn_rad = {self.gyro_gravity_warn_rad!r}"
            )
