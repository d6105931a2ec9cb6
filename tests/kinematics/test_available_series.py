"""``AnglesResult.available_series``: the motion and VHC stages' input, the available names only."""

import numpy as np
from kinematics_truth import make_truth

from imupipe.kinematics import compute_angles_from_orientations


def test_available_series_holds_the_available_names_and_their_values():
    truth = make_truth(3, segments=("shank", "thigh"))
    res = compute_angles_from_orientations(truth.time_s, truth.quat_wxyz, truth.attitude_std)
    t, q, qd, q_std = res.available_series()
    assert tuple(q) == tuple(qd) == tuple(q_std) == res.available == ("ankle", "knee", "shank", "thigh")
    np.testing.assert_array_equal(t, res.time_s)
    for name in res.available:
        np.testing.assert_array_equal(q[name], res.q[name])
        np.testing.assert_array_equal(qd[name], res.qd[name])
        np.testing.assert_array_equal(q_std[name], res.q_std[name])
        assert np.isfinite(q[name]).any()
    assert not set(q) & set(res.unavailable)  # the all-NaN columns of missing sensors are left out
