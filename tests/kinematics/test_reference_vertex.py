"""The upright instants' vertical: the extremum of a sharp turn-round, not the mean over its window."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from imupipe.kinematics.reference import UPRIGHT_INSTANTS, StaticWindow, instants_window, vertical_in_sensor

RATE_HZ = 100.0


def _turn_round(peak_rad: float, curvature_rad_s2: float, n: int = 400) -> tuple[np.ndarray, Rotation]:
    """A sensor pitched by ``peak - c (t - t_k)^2 / 2`` about y around each of three instants (a sharp turn-round),
    and the instants: world_from_sensor rotations and the sample times."""
    t = np.arange(n) / RATE_HZ
    centres = (100, 200, 300)
    pitch = np.full(n, peak_rad - 0.2)
    for k in centres:
        near = np.abs(np.arange(n) - k) <= 20
        pitch[near] = peak_rad - 0.5 * curvature_rad_s2 * (t[near] - t[k]) ** 2
    return t, Rotation.from_rotvec(np.outer(pitch, [0.0, 1.0, 0.0]))


def _pitch_of_vertical(up_in_sensor: np.ndarray) -> float:
    """The pitch about y of a sensor whose vertical is ``up_in_sensor`` (R^T e_z = (-sin p, 0, cos p))."""
    return float(np.arctan2(-up_in_sensor[0], up_in_sensor[2]))


@settings(max_examples=30, deadline=None)
@given(
    peak=st.floats(-0.3, 0.3),
    curvature=st.floats(0.0, 40.0),
    half=st.integers(2, 6),
)
def test_instants_vertical_is_the_extremum_of_a_parabolic_turn(
    peak: float, curvature: float, half: int
) -> None:
    t, rot = _turn_round(peak, curvature)
    window = instants_window(t, (100, 200, 300), half, UPRIGHT_INSTANTS)
    up, _ = vertical_in_sensor(rot, window)
    # a pitch about one axis is a parabola in each vertical component only to second order: the fit is exact up to
    # the fourth-order term, c^2 h^4 dt^4, far below the plain mean's bias c h^2 dt^2 / 6
    h_s = half / RATE_HZ
    assert abs(_pitch_of_vertical(up) - peak) <= 0.1 * curvature**2 * h_s**4 + 1e-9
    plain = (
        Rotation.from_rotvec(rot.as_rotvec()[window.selection()]).inv().apply([0.0, 0.0, 1.0]).mean(axis=0)
    )
    bias = (
        curvature * h_s**2 * (half + 1) / (6.0 * half)
    )  # mean of k^2 over -h..h = h (h + 1) / 3, times c dt^2 / 2
    assert abs((peak - _pitch_of_vertical(plain)) - bias) <= 0.05 * bias + 1e-6


def test_a_still_run_keeps_the_plain_mean() -> None:
    rng = np.random.default_rng(4)
    n = 200
    pitch = 0.1 + 0.01 * rng.standard_normal(n)
    rot = Rotation.from_rotvec(np.outer(pitch, [0.0, 1.0, 0.0]))
    window = StaticWindow(0, n, 0.0, (n - 1) / RATE_HZ, "detected")
    up, spread = vertical_in_sensor(rot, window)
    mean = rot.inv().apply([0.0, 0.0, 1.0]).mean(axis=0)
    np.testing.assert_allclose(up, mean / np.linalg.norm(mean), atol=1e-12)
    assert 0.005 < spread < 0.02


def test_short_runs_and_invalid_samples_are_averaged() -> None:
    t, rot = _turn_round(0.05, 10.0)
    window = instants_window(t, (100, 200, 300), 1, UPRIGHT_INSTANTS)  # runs of 3 samples: too short to fit
    valid = np.ones(t.size, dtype=bool)
    up, _ = vertical_in_sensor(rot, window, valid)
    plain = rot[window.selection()].inv().apply([0.0, 0.0, 1.0]).mean(axis=0)
    np.testing.assert_allclose(up, plain / np.linalg.norm(plain), atol=1e-12)
