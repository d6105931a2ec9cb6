"""imupipe.fusion.noise: the moving window, the correlation factor, the tilt weight and gate, and the fast chair
rises the weight is for (issue 12: the trunk's tilt in a 30-s chair-stand test)."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imupipe.fusion import FusionParams, fuse_trial
from imupipe.fusion.noise import correlation_factor, heading_variance, tilt_noise, window_mean
from imupipe.io.trial import read_trial
from imupipe.rotations import rotation_from_wxyz
from imupipe.synth import generate_trial, preset, write_trial

PARAMS = FusionParams()
G = 9.80665


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 60),
    width=st.integers(1, 25),
    seed=st.integers(0, 10_000),
)
def test_window_mean_equals_a_direct_loop(n: int, width: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    values = rng.normal(size=n)
    used = rng.uniform(size=n) > 0.3
    got = window_mean(np.where(used, values, 1e9), used, width)  # unused rows' values never count
    half = width // 2
    for k in range(n):
        sel = used[max(k - half, 0) : k + half + 1]
        vals = values[max(k - half, 0) : k + half + 1][sel]
        assert got[k] == pytest.approx(vals.mean() if vals.size else 0.0, abs=1e-9)


def test_correlation_factor_is_the_information_of_a_gauss_markov_mean() -> None:
    """The variance of the mean of N samples of an AR(1) process (phi = exp(-dt/tau)) tends to
    sigma^2 (1 + phi) / (1 - phi) / N: the factor is that ratio, about 2 tau / dt."""
    dt, tau = 0.01, 0.1
    phi = np.exp(-dt / tau)
    n = 200_000
    lags = np.arange(1, n)
    var_of_mean_n = 1.0 + 2.0 * np.sum((1.0 - lags / n) * phi**lags)  # N * Var(mean) / sigma^2, closed form
    assert correlation_factor(tau, dt) == pytest.approx(var_of_mean_n, rel=1e-3)
    assert correlation_factor(tau, dt) == pytest.approx(2.0 * tau / dt, rel=0.01)
    assert correlation_factor(0.0, dt) == 1.0 and correlation_factor(tau, 0.0) == 1.0
    var, white = heading_variance(PARAMS, dt)
    assert white == PARAMS.mag_heading_std_rad**2
    assert var == pytest.approx(white * correlation_factor(PARAMS.mag_correlation_s, dt))


def _still_then_bouncing(rate_hz: float = 100.0) -> tuple[np.ndarray, np.ndarray]:
    """10 s: 4 s still, 2 s of a vertical bounce of 3 m/s^2 amplitude (2 Hz), 4 s still; gravity on z."""
    t = np.arange(int(10 * rate_hz)) / rate_hz
    bounce = np.where((t >= 4.0) & (t < 6.0), 3.0 * np.sin(2 * np.pi * 2.0 * (t - 4.0)), 0.0)
    acc = np.column_stack([np.zeros_like(t), np.zeros_like(t), G + bounce])
    return t, acc


def test_a_bounce_weighs_less_and_is_not_gated() -> None:
    """| |a| - g | reaches 3 m/s^2 (3x acc_gate_mps2), yet the window's mean of |a| - g is ~0: nothing is gated;
    the variance in the bounce is the window's mean of (|a| - g)^2 times the correlation factor, over the rest's."""
    t, acc = _still_then_bouncing()
    has = np.ones(t.size, bool)
    noise = tilt_noise(has, acc, 0.01, PARAMS)
    assert not noise.gated.any()
    mid = np.argmin(np.abs(t - 5.0))
    rest = noise.var_mps2_sq[t < 2.0]
    assert np.ptp(rest) == 0.0  # still: the floor, sensor noise + acc_motion_std_mps2^2
    floor = PARAMS.acc_noise_density_mps2_rthz**2 * 0.5 / 0.01 + PARAMS.acc_motion_std_mps2**2
    assert rest[0] == pytest.approx(floor)
    # the centred 2-s window around 5 s holds the whole bounce: mean of (3 sin)^2 = 4.5 m^2/s^4
    factor = correlation_factor(PARAMS.acc_motion_correlation_s, 0.01)
    assert noise.var_mps2_sq[mid] == pytest.approx(floor + 4.5 * factor, rel=0.02)
    assert noise.white_var_mps2_sq[mid] == pytest.approx(floor + 4.5, rel=0.02)
    # without the adaptive weight every row is the floor
    flat = tilt_noise(has, acc, 0.01, dataclasses.replace(PARAMS, acc_adaptive_gain=0.0))
    assert np.all(flat.var_mps2_sq == pytest.approx(floor))


def test_missing_rows_and_nan_do_not_count() -> None:
    t, acc = _still_then_bouncing()
    has = np.ones(t.size, bool)
    has[450:470] = False
    acc[600:610] = np.nan
    noise = tilt_noise(has, acc, 0.01, PARAMS)
    assert np.all(np.isfinite(noise.var_mps2_sq)) and np.all(np.isfinite(noise.white_var_mps2_sq))
    assert not noise.gated.any()
    # a recording without one finite sample: the floor everywhere, nothing gated (the filter then has no update)
    none = tilt_noise(np.zeros(t.size, bool), np.full_like(acc, np.nan), 0.01, PARAMS)
    assert np.all(np.isfinite(none.var_mps2_sq)) and not none.gated.any()


def test_a_wrong_scale_is_gated_everywhere() -> None:
    t, acc = _still_then_bouncing()
    noise = tilt_noise(np.ones(t.size, bool), acc * 1.12, 0.01, PARAMS)  # 1.18 m/s^2 off g on average
    still = (t < 3.0) | (t > 7.0)  # windows that hold no part of the bounce
    assert noise.gated[still].all() and noise.gated.mean() > 0.9
    assert not tilt_noise(np.ones(t.size, bool), acc * 1.08, 0.01, PARAMS).gated[still].any()  # 0.78 m/s^2


@dataclasses.dataclass(frozen=True)
class _Case:
    synth: Any
    trial: Any
    fusion: Any


def fused_case(cfg: Any, out: Path) -> _Case:
    """The preset written as MT Manager files, read and fused with every default, as a user's recording."""
    synth = generate_trial(cfg)
    trial = read_trial(write_trial(synth, out), sensors={dev: s.segment for dev, s in synth.sensors.items()})
    return _Case(synth, trial, fuse_trial(trial))


def _tilt_rms_deg(case: _Case, segment: str) -> float:  # type: ignore[no-untyped-def]
    z = np.array([0.0, 0.0, 1.0])
    c = case.synth.common
    for dev, s in case.synth.sensors.items():
        if s.segment == segment:
            est = rotation_from_wxyz(case.fusion.sensors[dev].world_from_sensor_quat_wxyz).inv().apply(z)
            true = rotation_from_wxyz(s.world_from_sensor_quat_wxyz[c]).inv().apply(z)
            e = np.degrees(np.arccos(np.clip(np.sum(est * true, axis=1), -1.0, 1.0)))
            return float(np.sqrt(np.mean(e**2)))
    raise AssertionError(segment)


@pytest.mark.parametrize(
    ("name", "seed"),
    [
        ("30s_chair_stand_arms_crossed_6axis_128hz", 2),
        ("5xSTS_arms_crossed_6axis_128hz", 2),
        ("30s_chair_stand", 1),
    ],
)
def test_fast_rises_keep_the_trunk_tilt(name: str, seed: int, tmp_path: Path) -> None:
    """Fast repeated rises without a standing rest: every sensor's tilt within 0.6 deg RMS of the truth (every
    default of fuse_trial). The same filter weighing and gating each sample by its own | |a| - g | (a one-row
    window, white disturbances: the weighting before fusion.noise) lets the trunk's horizontal acceleration bias
    its tilt by several degrees in the 6-axis 30-s test."""
    case = fused_case(preset(name, seed=seed), tmp_path)
    for segment in ("trunk", "thigh", "shank"):
        assert _tilt_rms_deg(case, segment) < 0.6, segment
    if name.startswith("30s_chair_stand_arms_crossed"):
        per_sample = dataclasses.replace(
            PARAMS,
            acc_motion_window_s=1.0 / case.trial.rate_hz,
            acc_motion_correlation_s=0.0,
            mag_correlation_s=0.0,
        )
        old = dataclasses.replace(case, fusion=fuse_trial(case.trial, per_sample))
        assert _tilt_rms_deg(old, "trunk") > 4.0 * _tilt_rms_deg(case, "trunk")
        assert _tilt_rms_deg(old, "trunk") > 2.0
