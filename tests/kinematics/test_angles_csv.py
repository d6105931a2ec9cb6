"""angles.csv / angle_derivatives.csv: the contract's columns, radians, time from 0, byte-reproducible."""

import numpy as np
import pandas as pd
from kinematics_truth import make_truth

from imupipe.io.angles_csv import ANGLES_CSV_COLUMNS, write_angle_derivatives_csv, write_angles_csv
from imupipe.kinematics import ANGLE_NAMES, compute_angles_from_orientations


def test_angles_csv_columns_values_and_reproducibility(tmp_path):
    truth = make_truth(2, segments=("shank", "thigh"))
    res = compute_angles_from_orientations(truth.time_s + 12.5, truth.quat_wxyz, truth.attitude_std)
    path = tmp_path / "out" / "angles.csv"
    write_angles_csv(path, res)
    text = path.read_bytes()
    assert text.splitlines()[0] == b"time_s,ankle,knee,hip,shoulder,shank,thigh,trunk,arm"
    assert ANGLES_CSV_COLUMNS == ("time_s", *ANGLE_NAMES)
    table = pd.read_csv(path)
    assert len(table) == truth.time_s.size
    assert table["time_s"].iloc[0] == 0.0
    np.testing.assert_allclose(table["time_s"], truth.time_s, atol=1e-9)
    np.testing.assert_allclose(table["knee"], res.q["knee"], atol=1e-9)
    assert table["hip"].isna().all()  # unavailable: NaN column, never missing
    write_angles_csv(tmp_path / "again.csv", res)
    assert (tmp_path / "again.csv").read_bytes() == text
    assert not list((tmp_path / "out").glob(".*.tmp"))  # atomic: no leftovers

    deriv = tmp_path / "angle_derivatives.csv"
    write_angle_derivatives_csv(deriv, res)
    table = pd.read_csv(deriv)
    assert list(table.columns) == ["time_s"] + [f"{n}_dot" for n in ANGLE_NAMES] + [
        f"{n}_ddot" for n in ANGLE_NAMES
    ]
    np.testing.assert_allclose(table["thigh_dot"], res.qd["thigh"], atol=1e-9)
    np.testing.assert_allclose(table["knee_ddot"], res.qdd["knee"], atol=1e-9)


def test_stacked_columns_follow_the_requested_order():
    truth = make_truth(3)
    res = compute_angles_from_orientations(truth.time_s, truth.quat_wxyz, truth.attitude_std)
    names = ("hip", "ankle", "knee")
    q, qd, qdd = res.stacked(names)
    assert q.shape == (truth.time_s.size, 3)
    for k, n in enumerate(names):
        np.testing.assert_array_equal(q[:, k], res.q[n])
        np.testing.assert_array_equal(qd[:, k], res.qd[n])
        np.testing.assert_array_equal(qdd[:, k], res.qdd[n])
