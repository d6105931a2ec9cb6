"""The contract's conventions and the rotation converters, against scipy and the contract's examples."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from imupipe import conventions, rotations


def test_segment_joint_round_trip_and_seated_example():
    q = np.array([0.3, -1.75, 1.6, 0.0])  # the contract's seated example
    seg = conventions.segment_from_joint_angles(q)
    np.testing.assert_allclose(seg[:3], [0.3, -1.45, 0.15])
    np.testing.assert_allclose(conventions.joint_from_segment_angles(seg), q)


@settings(max_examples=50, deadline=None)
@given(st.integers(min_value=0, max_value=2**31 - 1))
def test_quaternion_reorders_round_trip(seed):
    rot = Rotation.random(7, random_state=seed)
    wxyz = rotations.wxyz_from_rotation(rot)
    assert np.all(wxyz[:, 0] >= 0)
    back = rotations.rotation_from_wxyz(wxyz)
    np.testing.assert_allclose(rotations.geodesic_angle_rad(rot, back), 0.0, atol=1e-12)
    np.testing.assert_allclose(rotations.wxyz_to_xyzw(rotations.xyzw_to_wxyz(rot.as_quat())), rot.as_quat())


def test_xsens_column_major_matrix_and_euler():
    rot = Rotation.random(5, random_state=1)
    mats = rot.as_matrix()
    cols = np.transpose(mats, (0, 2, 1)).reshape(-1, 9)  # Mat[1][1] Mat[2][1] Mat[3][1] ... as Xsens writes
    np.testing.assert_allclose(rotations.matrix_from_xsens_mat_columns(cols), mats, atol=1e-15)
    yaw, pitch, roll = rot.as_euler("ZYX", degrees=True).T
    np.testing.assert_allclose(rotations.matrix_from_xsens_euler_deg(roll, pitch, yaw), mats, atol=1e-12)
