"""The true motion follows the stated VHC polynomials exactly, hits the standing and seated poses, is smooth."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from imupipe.conventions import JOINTS
from imupipe.synth import CLEAN, SynthConfig, generate_trial
from imupipe.synth.motion import (
    SIT_TO_STAND,
    STAND_TO_SIT,
    coordinate_values,
    nominal_joint_nodes,
    vhc_coefficients,
)


@pytest.fixture(scope="module")
def trial():
    return generate_trial(SynthConfig(seed=3))


def test_q_follows_vhc_polynomials_of_theta_exactly(trial):
    assert len(trial.motion.transitions) == 2 * trial.config.n_repetitions
    for tr in trial.motion.transitions:
        inside = (trial.time_s >= tr.start_s) & (trial.time_s <= tr.end_s)
        theta = trial.theta[inside]
        predicted = np.vander(theta, 4, increasing=True) @ tr.coefficients.T
        np.testing.assert_allclose(trial.q[inside], predicted, atol=1e-12)
        # θ is the generator coordinate itself and monotonic within the transition.
        np.testing.assert_allclose(theta, trial.segment_angles[inside, 1], atol=1e-12)
        steps = np.diff(theta)
        assert np.all(steps <= 1e-15) if tr.kind == STAND_TO_SIT else np.all(steps >= -1e-15)


def test_endpoints_are_standing_and_seated_poses(trial):
    mot = trial.motion
    for i, tr in enumerate(mot.transitions):
        seated = mot.seated_poses[i // 2]
        q0, _, _, _ = mot.evaluate(np.array([tr.start_s, tr.end_s]))
        start, end = (np.zeros(4), seated) if tr.kind == STAND_TO_SIT else (seated, np.zeros(4))
        np.testing.assert_allclose(q0[0], start, atol=1e-12)
        np.testing.assert_allclose(q0[1], end, atol=1e-12)
    # The nominal seated pose is the contract's example (shank +0.3, thigh -1.45, knee -1.75, hip +1.6).
    nominal = nominal_joint_nodes(STAND_TO_SIT)[-1]
    np.testing.assert_allclose(nominal[:3], [0.30, -1.75, 1.60], atol=1e-9)
    assert abs(coordinate_values(nominal, "thigh") - (-1.45)) < 1e-9
    # Standing (first seconds, the last rest) is exactly zero.
    assert np.all(trial.q[trial.time_s < trial.config.initial_standing_s] == 0.0)
    assert np.all(trial.q[trial.time_s > mot.transitions[-1].end_s] == 0.0)


def test_seated_start_rises_first_and_ends_seated():
    standing = generate_trial(SynthConfig(seed=3, n_repetitions=2))
    seated = generate_trial(SynthConfig(seed=3, n_repetitions=2, initial_posture="seated"))
    mot = seated.motion
    assert [t.kind for t in mot.transitions] == [SIT_TO_STAND, STAND_TO_SIT] * 2
    assert mot.seated_poses.shape == (3, 4) and mot.initial_posture == "seated"
    # Every rest meets the transitions on either side: seated pose k before rise k, after sit k - 1.
    for i, tr in enumerate(mot.transitions):
        q, _, _, _ = mot.evaluate(np.array([tr.start_s - 0.1, tr.start_s, tr.end_s, tr.end_s + 0.1]))
        seated_pose = mot.seated_poses[(i + 1) // 2]
        rest_before, rest_after = (
            (seated_pose, np.zeros(4)) if tr.kind == SIT_TO_STAND else (np.zeros(4), seated_pose)
        )
        np.testing.assert_allclose(q[:2], [rest_before] * 2, atol=1e-12)
        np.testing.assert_allclose(q[2:], [rest_after] * 2, atol=1e-12)
    assert np.all(seated.q[seated.time_s < seated.config.initial_standing_s] == mot.seated_poses[0])
    assert np.all(seated.q[seated.time_s > mot.transitions[-1].end_s] == mot.seated_poses[-1])
    assert seated.segment_angles[0, 1] < -1.3  # thigh near horizontal at the start
    # Same seed, same durations: the trial is the standing one's phases in another order.
    assert mot.end_s == pytest.approx(standing.motion.end_s, abs=1e-9)
    up = [t.duration_s for t in mot.transitions if t.kind == SIT_TO_STAND]
    assert up == pytest.approx([t.duration_s for t in standing.motion.transitions if t.kind == SIT_TO_STAND])


def test_rates_match_central_differences(trial):
    rng = np.random.default_rng(0)
    h = 1e-5
    tr = trial.motion.transitions[1]
    t = rng.uniform(tr.start_s + 0.01, tr.end_s - 0.01, size=20)
    q, qd, qdd, _ = trial.motion.evaluate(t)
    qp, qdp, _, _ = trial.motion.evaluate(t + h)
    qm, qdm, _, _ = trial.motion.evaluate(t - h)
    np.testing.assert_allclose(qd, (qp - qm) / (2 * h), atol=1e-7)
    np.testing.assert_allclose(qdd, (qdp - qdm) / (2 * h), atol=1e-6)


def test_motion_is_continuous_at_every_boundary(trial):
    eps = 1e-9
    for tr in trial.motion.transitions:
        for t_edge in (tr.start_s, tr.end_s):
            a, ad, _, _ = trial.motion.evaluate(np.array([t_edge - eps, t_edge + eps]))
            np.testing.assert_allclose(a[0], a[1], atol=1e-7)
            np.testing.assert_allclose(ad[0], ad[1], atol=1e-6)


def test_knee_generator_is_identity_in_its_own_polynomial():
    tr = generate_trial(CLEAN.with_(generator="knee", n_repetitions=1))
    for t in tr.motion.transitions:
        np.testing.assert_allclose(t.coefficients[JOINTS.index("knee")], [0, 1, 0, 0], atol=1e-12)
        inside = (tr.time_s > t.start_s) & (tr.time_s < t.end_s)
        np.testing.assert_allclose(tr.theta[inside], tr.q[inside, 1], atol=1e-12)


def test_non_monotonic_generator_is_refused():
    with pytest.raises(ValueError, match="not monotonic"):
        vhc_coefficients(nominal_joint_nodes(SIT_TO_STAND), "shank")
    with pytest.raises(ValueError, match="generator must be one of"):
        SynthConfig(generator="elbow")


def test_durations_and_phase_layout(trial):
    cfg = trial.config
    phases = trial.phases()
    assert [p["kind"] for p in phases] == [STAND_TO_SIT, SIT_TO_STAND] * cfg.n_repetitions
    assert phases[0]["start_s"] == pytest.approx(cfg.initial_standing_s)
    durs = np.array([p["end_s"] - p["start_s"] for p in phases])
    nominal = np.array([cfg.stand_to_sit_s, cfg.sit_to_stand_s] * cfg.n_repetitions)
    assert np.all(np.abs(durs / nominal - 1) <= cfg.duration_jitter + 1e-12)
    assert np.ptp(durs[::2]) > 0  # repetitions differ
    assert 35.0 <= trial.time_s[trial.common][-1] <= 65.0


@settings(max_examples=12, deadline=None)
@given(
    seed=st.integers(min_value=0, max_value=2**31 - 1),
    generator=st.sampled_from(["thigh", "knee"]),
    jitter=st.floats(min_value=0.0, max_value=0.08),
)
def test_any_seed_gives_exact_vhc_and_physical_rest(seed, generator, jitter):
    cfg = CLEAN.with_(
        seed=seed, generator=generator, amplitude_jitter_rad=jitter, duration_jitter=0.2, heading_rad=None
    )
    trial = generate_trial(cfg.with_(n_repetitions=2))
    gen_index = {"thigh": None, "knee": 1}[generator]
    for tr in trial.motion.transitions:
        inside = (trial.time_s >= tr.start_s) & (trial.time_s <= tr.end_s)
        theta = trial.theta[inside]
        np.testing.assert_allclose(
            trial.q[inside], np.vander(theta, 4, increasing=True) @ tr.coefficients.T, atol=1e-11
        )
        own = trial.segment_angles[inside, 1] if gen_index is None else trial.q[inside, gen_index]
        np.testing.assert_allclose(theta, own, atol=1e-12)
    rest = trial.time_s < cfg.initial_standing_s
    for s in trial.sensors.values():
        np.testing.assert_allclose(np.linalg.norm(s.acc_in_sensor_mps2[rest], axis=1), 9.81, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(s.mag_in_sensor_au, axis=1), 1.0, atol=1e-12)
