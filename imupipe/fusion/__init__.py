"""Orientation of each IMU: a multiplicative (error-state) Kalman filter with gyro-bias states and a backward
Rauch-Tung-Striebel smoother, numba-compiled (issue 3).

Main API: :class:`FusionParams`, :func:`fuse_trial` (a :class:`~imupipe.io.streams.SyncedTrial` ->
:class:`FusionResult`) and :func:`fuse_sensor` (one sensor's arrays -> :class:`SensorOrientation`).
"""

from imupipe.fusion.orientation import FusionResult, SensorOrientation, fuse_sensor, fuse_trial
from imupipe.fusion.params import FusionParams

__all__ = ["FusionParams", "FusionResult", "SensorOrientation", "fuse_sensor", "fuse_trial"]
