"""The reference pose of the calibration: a still window, or the brief upright instants of a trial without one.

The calibration takes each sensor's vertical (world up in the sensor frame) over the reference samples as the
segment's long axis in the pose ``static_pose_rad``. A still window (:mod:`.static`) is a run of samples; the
upright instants of a trial that never stands still (a 5xSTS test turns round standing without a pause,
:mod:`.posture`) are a few samples around each full extension.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..errors import CalibrationError

#: Source of the reference made of the upright instants of a trial without a standing still window.
UPRIGHT_INSTANTS = "upright_instants"
#: Half-width of each upright instant taken as reference [s]: at a 5xSTS turn-round the segments turn at up to
#: ~15 deg/s (an arm swinging forward), so +-25 ms averages symmetrically over +-0.4 deg.
UPRIGHT_HALF_WIDTH_S = 0.025


@dataclass(frozen=True)
class StaticWindow:
    """The static-pose reference on the common time base.

    Attributes:
        start_index: First sample of the window (of the first instant).
        stop_index: One past the last sample.
        start_s: Time of the first sample [s].
        end_s: Time of the last sample [s].
        source: ``"detected"`` (the first still window), ``"detected_standing_after_seated_start"`` (a later
            still window, the first being seated), ``"detected_standing"`` (the first standing still window by
            the thigh's posture), :data:`UPRIGHT_INSTANTS` (no standing still window: the samples around each full
            extension), ``"params"`` (``static_window_s``) or ``"calibration_trial"``.
        samples: The reference samples when they are not the whole run ``start_index:stop_index`` (upright
            instants); empty = the run.
    """

    start_index: int
    stop_index: int
    start_s: float
    end_s: float
    source: str
    samples: tuple[int, ...] = ()

    def selection(self) -> slice | np.ndarray:
        """Index of the reference samples into (N, ...) arrays: the run as a slice, or the samples."""
        if self.samples:
            return np.asarray(self.samples, dtype=int)
        return slice(self.start_index, self.stop_index)

    def describe(self) -> str:
        """``"2.00..3.00 s"``, or ``"5 upright instants in 3.92..12.60 s"``."""
        if self.samples:
            return f"the upright instants in {self.start_s:.2f}..{self.end_s:.2f} s"
        return f"{self.start_s:.2f}..{self.end_s:.2f} s"


def upright_half_width(time_s: np.ndarray) -> int:
    """:data:`UPRIGHT_HALF_WIDTH_S` in samples (at least 1)."""
    return max(
        1, int(round(UPRIGHT_HALF_WIDTH_S / float(np.median(np.diff(np.asarray(time_s, dtype=float))))))
    )


def instants_window(
    time_s: np.ndarray, instants: tuple[int, ...], half_width: int, source: str
) -> StaticWindow:
    """A reference made of the samples within ``half_width`` of each instant (clipped to the trial)."""
    t = np.asarray(time_s, dtype=float)
    n = t.shape[0]
    samples = sorted(
        {int(k) for i in instants for k in range(i - half_width, i + half_width + 1) if 0 <= k < n}
    )
    return StaticWindow(
        samples[0], samples[-1] + 1, float(t[samples[0]]), float(t[samples[-1]]), source, tuple(samples)
    )


def own_instants(
    time_s: np.ndarray, sagittal_rate_rad_s: np.ndarray, instants: tuple[int, ...], search_s: float
) -> tuple[int, ...]:
    """Each instant moved to the nearest sample within ``search_s`` where ``sagittal_rate_rad_s`` (N,) [rad/s]
    changes sign (the segment's own turn at full extension); unchanged where it does not."""
    t = np.asarray(time_s, dtype=float)
    r = np.asarray(sagittal_rate_rad_s, dtype=float)
    turns = np.flatnonzero(np.isfinite(r[:-1]) & np.isfinite(r[1:]) & (np.sign(r[:-1]) != np.sign(r[1:])))
    out = []
    for i in instants:
        near = turns[np.abs(t[turns] - t[i]) <= search_s]
        out.append(int(near[np.argmin(np.abs(near - i))]) if near.size else int(i))
    return tuple(out)


def _instants_vertex_mean(samples: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Mean over the instants of the vertical at each instant's centre, from a quadratic fit in time per run.

    At a turn-round the segment's angle has its extremum at the instant and bends sharply (a 5xSTS thigh turns by
    ~3 deg within 0.1 s of it): a plain mean over +-h samples of a parabola ``q0 - c t^2 / 2`` falls short of the
    extremum ``q0`` by ``c h^2 / 6``, 0.1 deg at the thigh in a 5xSTS test, the same sign at every instant. The
    fitted parabola's value at the centre of a symmetric run is ``q0`` without that bias (and the same mean for a
    still run). Runs of fewer than 5 samples are averaged.

    Args:
        samples: (M,) sample indices of the valid reference samples, ascending (runs of consecutive indices).
        up: (M, 3) the world vertical in the sensor frame at those samples.
    """
    runs = np.split(np.arange(samples.size), np.flatnonzero(np.diff(samples) > 1) + 1)
    centres = []
    for run in runs:
        if run.size < 5:
            centres.append(up[run].mean(axis=0))
            continue
        k = samples[run].astype(float)
        x = k - 0.5 * (k[0] + k[-1])
        design = np.stack([np.ones_like(x), x, x * x], axis=1)
        coef = np.linalg.lstsq(design, up[run], rcond=None)[0]
        centres.append(coef[0])
    return np.mean(centres, axis=0)


def vertical_in_sensor(
    world_from_sensor: Rotation, window: StaticWindow, valid: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """The world vertical (up) in the sensor frame averaged over the valid reference samples, and its RMS
    spread [rad].

    Raises:
        CalibrationError: No valid orientation in the reference.
    """
    sel = window.selection()
    part = world_from_sensor.as_quat()[sel]
    ok = np.all(np.isfinite(part), axis=1)
    if valid is not None:
        ok &= np.asarray(valid, dtype=bool)[sel]
    if not ok.any():
        raise CalibrationError(f"static pose: no valid orientation in the static window {window.describe()}")
    up = Rotation.from_quat(part[ok]).inv().apply(np.array([0.0, 0.0, 1.0]))
    mean = _instants_vertex_mean(np.asarray(window.samples)[ok], up) if window.samples else up.mean(axis=0)
    mean /= np.linalg.norm(mean)
    spread = float(np.sqrt(np.mean(np.arccos(np.clip(up @ mean, -1.0, 1.0)) ** 2)))
    return mean, spread
