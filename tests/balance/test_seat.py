"""Seat-off / seat-on from the hip height: a rise whose seat-off instant is known in closed form."""

import numpy as np
import pytest

from imupipe.balance.seat import joint_height_m, seat_contact, seat_contact_free
from imupipe.conventions import JOINTS
from imupipe.dynamics.urdf import build_human4


@pytest.fixture(scope="module")
def human():
    return build_human4(1.75, 75.0, passive_joint="ankle").pin_model


def _lengths(human):
    """(ankle height above the floor, shank length, thigh length) [m] from the upright pose."""
    upright = np.zeros((1, len(JOINTS)))
    ankle, knee, hip = (float(joint_height_m(human, upright, j)[0]) for j in ("ankle", "knee", "hip"))
    return ankle, knee - ankle, hip - knee


def test_hip_height_is_the_chain_closed_form(human):
    ankle_z, shank_l, thigh_l = _lengths(human)
    assert 0.3 < shank_l < 0.6 and 0.3 < thigh_l < 0.6  # a 1.75 m adult
    rng = np.random.default_rng(1)
    q = rng.uniform(-1.5, 1.5, size=(20, len(JOINTS)))
    # z_hip = L_shank cos(shank) + L_thigh cos(shank + knee): segment angles about the left axis tilt +z to +x
    expected = ankle_z + shank_l * np.cos(q[:, 0]) + thigh_l * np.cos(q[:, 0] + q[:, 1])
    np.testing.assert_allclose(joint_height_m(human, q, "hip"), expected, atol=1e-12)


def _stand_up_sit_down(human, clearance):
    """Seated rest (thigh horizontal, shank vertical), a rise with thigh = -pi/2 (1 - s), standing, the mirror
    descent, a seated rest. The hip height is z_a + L_s + L_t sin(pi s / 2): seat-off where L_t sin(pi s / 2) = c."""
    ankle_z, shank_l, thigh_l = _lengths(human)
    dt, T = 0.001, 2.0
    rest = np.zeros(500)
    s_up = np.arange(0.0, T, dt) / T
    s = np.concatenate([rest, s_up, np.ones(700), s_up[::-1], rest])
    t = np.arange(s.size) * dt
    thigh = -np.pi / 2 * (1.0 - s)
    q = np.zeros((s.size, len(JOINTS)))
    q[:, 1] = thigh  # knee = thigh - shank, shank = 0
    q[:, 2] = -thigh  # trunk upright
    rests = [(0, rest.size - 1), (s.size - rest.size, s.size - 1)]
    s_off = 2 / np.pi * np.arcsin(clearance / thigh_l)  # closed form on the normalised time of the rise
    t_off = rest.size * dt + s_off * T
    t_on = t[-1] - rest.size * dt - s_off * T + dt  # mirror image of the rise
    return t, joint_height_m(human, q, "hip"), rests, t_off, t_on, ankle_z + shank_l


@pytest.mark.parametrize("clearance", [0.01, 0.02, 0.05])
def test_seat_off_and_on_match_the_closed_form(human, clearance):
    t, z, rests, t_off, t_on, seated_z = _stand_up_sit_down(human, clearance)
    seat = seat_contact(t, z, rests, clearance)
    np.testing.assert_allclose(seat.reference_m, [seated_z, seated_z], atol=1e-12)
    assert len(seat.seat_off_s) == 1 and len(seat.seat_on_s) == 1
    assert abs(seat.seat_off_s[0] - t_off) <= 0.001  # within one sample
    assert abs(seat.seat_on_s[0] - t_on) <= 0.001
    # the seat bears load from the first sample to seat-off and from seat-on to the end, never while standing
    assert seat.contact[t <= seat.seat_off_s[0]].all() and seat.contact[t >= seat.seat_on_s[0]].all()
    assert not seat.contact[(t > seat.seat_off_s[0] + 0.002) & (t < seat.seat_on_s[0] - 0.002)].any()
    # the phase-free criterion (a simulation) agrees with the rest-grown one on this motion
    np.testing.assert_array_equal(seat_contact_free(z, seated_z, clearance), seat.contact)


def test_a_rest_that_never_rises_has_no_event(human):
    t = np.arange(100) * 0.01
    seat = seat_contact(t, np.full(100, 0.5), [(10, 20)], 0.02)
    assert seat.contact.all() and seat.seat_off_s == () and seat.seat_on_s == ()
    assert seat_contact(t, np.full(100, 0.5), [], 0.02).contact.sum() == 0
