"""Targets on ``imupipe.synth`` trials (several seeds, thigh or knee as the true generator): the trial's true
joint and segment angles plus angle noise (0.3 deg) and velocity noise (0.02 rad/s) stand in for the angles
stage. Every transition within 0.2 s, auto picks the true generator, constraints within 1 deg RMS along the
true motion in every phase."""

from __future__ import annotations

import numpy as np
import pytest

from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.motion.generator import choose_generator
from imupipe.motion.phases import detect_phases
from imupipe.synth.config import SynthConfig
from imupipe.synth.trial import generate_trial
from imupipe.vhc.fit import fit_vhc

NAMES = (*JOINTS, *SEGMENTS)


def measured(trial, seed):
    rng = np.random.default_rng(1000 + seed)
    truth = np.column_stack([trial.q, trial.segment_angles])
    rates = np.column_stack([trial.qd, np.cumsum(trial.qd, axis=1)])
    sigma = np.radians(0.3)
    n = trial.time_s.size
    q = {k: truth[:, i] + rng.standard_normal(n) * sigma for i, k in enumerate(NAMES)}
    qd = {k: rates[:, i] + rng.standard_normal(n) * 0.02 for i, k in enumerate(NAMES)}
    q_std = {k: np.full(n, sigma) for k in NAMES}
    return q, qd, q_std, {k: truth[:, i] for i, k in enumerate(NAMES)}


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
@pytest.mark.parametrize("generator", ["thigh", "knee"])
def test_synth_trial_targets(seed, generator):
    trial = generate_trial(SynthConfig(seed=seed, generator=generator))
    q, qd, q_std, truth = measured(trial, seed)
    t = trial.time_s
    phases = detect_phases(t, q, qd)
    expected = trial.motion.transitions
    found = phases.transitions
    assert [p.kind for p in found] == [tr.kind for tr in expected]
    for p, tr in zip(found, expected, strict=True):
        assert abs(p.start_s - tr.start_s) < 0.2 and abs(p.end_s - tr.end_s) < 0.2

    choice = choose_generator(t, q, q_std, found)
    assert choice.name == generator
    vhc = fit_vhc(t, q, qd, choice)
    for fit, tr in zip(vhc.phases, expected, strict=True):
        sel = (t >= tr.start_s) & (t <= tr.end_s)
        th = truth[generator][sel]
        for k, f in fit.functions.items():
            rms_deg = np.degrees(np.sqrt(np.mean((f(th) - truth[k][sel]) ** 2)))
            assert rms_deg < 1.0, (fit.kind, k, rms_deg)
        # The synth's own cubic of each joint, compared coefficient-free along the true theta.
        for j, name in enumerate(JOINTS):
            true_joint = np.polynomial.polynomial.polyval(th, tr.coefficients[j])
            assert np.degrees(np.sqrt(np.mean((fit.functions[name](th) - true_joint) ** 2))) < 1.0
