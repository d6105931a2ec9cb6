"""The one-line English of each finding: what the data show, in numbers, and which setting fixes it.

Fixes name the stream's axis or unit. For a column-mapped table (``[input]``, issue 13) they are its per-axis
sign and unit settings; for an MT Manager export, the export's settings (MT Manager writes the rate in rad/s
unless told otherwise).
"""

from __future__ import annotations

import math

from imupipe.quality.gravity import GravityCheck
from imupipe.quality.signals import FlatTop

#: How each gyro candidate is fixed.
GYRO_FIX: dict[str, str] = {
    "x axis reversed": "reverse the sign of the gyro's x axis (Gyr_X; a column-mapped table: its gyroscope x sign "
    "in [input])",
    "y axis reversed": "reverse the sign of the gyro's y axis (Gyr_Y; a column-mapped table: its gyroscope y sign "
    "in [input])",
    "z axis reversed": "reverse the sign of the gyro's z axis (Gyr_Z; a column-mapped table: its gyroscope z sign "
    "in [input])",
    "all axes reversed": "reverse the sign of all three gyro axes (a column-mapped table: its gyroscope signs in "
    "[input])",
    "deg/s read as rad/s": "the gyro's values are in deg/s: read them as deg/s (a column-mapped table: gyroscope unit "
    "deg/s in [input]; an MT Manager export: export the rate in rad/s)",
    "rad/s converted as if deg/s": "the gyro's values are already in rad/s: do not convert them from deg/s "
    "(a column-mapped table: gyroscope unit rad/s in [input])",
}


def _deg(x: float) -> str:
    return f"{math.degrees(x):.1f} deg"


def gyro_gravity(label: str, check: GravityCheck) -> str:
    """The gyro-against-gravity finding (``check.status == "checked"``, median beyond the warning threshold)."""
    head = (
        f"{label}: the integrated gyro disagrees with the accelerometer's change of gravity direction by "
        f"{_deg(check.median_rad)} (median of {check.movements} movement(s) between still windows, worst "
        f"{_deg(check.worst_rad)}; clean data agree within a few degrees)"
    )
    if check.explained_by is not None:
        best = check.explained_by
        tail = f"; the data fit '{best}' ({_deg(check.candidates_rad[best])} off): {GYRO_FIX[best]}"
    elif check.fits:
        alike = " or ".join(f"'{n}' ({_deg(check.candidates_rad[n])} off)" for n in check.fits)
        tail = f"; the data fit {alike} alike (the movements turn this sensor about one axis): check the gyro's axes"
    else:
        best = min(check.candidates_rad, key=check.candidates_rad.__getitem__)
        tail = (
            f"; no single axis sign or unit explains it (closest: '{best}', {_deg(check.candidates_rad[best])}): check "
            "the gyro's axes, unit and range"
        )
    return head + tail


def acc_norm(label: str, rest_norm_mps2: float, gravity_mps2: float, off_fraction: float) -> str:
    """The accelerometer-norm finding."""
    head = (
        f"{label}: the accelerometer reads {rest_norm_mps2:.3g} m/s^2 at rest, {100 * off_fraction:+.1f} % off g "
        f"({gravity_mps2:.2f})"
    )
    if abs(rest_norm_mps2 - 1.0) <= 0.05:
        return (
            head
            + f"; its values look like g: scale them by {gravity_mps2:.5g} (a column-mapped table: unit g in [input])"
        )
    return head + "; recalibrate it or check its unit and scale"


#: Why a refusal-grade finding makes the result meaningless, appended to its line.
WHY_MEANINGLESS = {
    "gyro_gravity": "the orientation integrates this gyro",
    "acc_norm": "the filter rejects every accelerometer sample whose window (fusion.acc_motion_window_s) is more "
    "than fusion.acc_gate_mps2 off g on average, so the tilt would never be corrected",
}
REFUSED = ": refused (quality.refuse = false goes on with a warning)"


def saturation(label: str, stream: str, unit: str, top: FlatTop, loses: str) -> str:
    """A flat top of one axis of ``stream`` (``"gyroscope"``, ``"accelerometer"``)."""
    return (
        f"{label}: the {stream}'s {top.axis} axis is flat at {top.level:+.4g} {unit} for {top.samples} samples in "
        f"{top.runs} run(s) (first at {top.first_s:.2f} s, longest {top.longest_s:.2f} s): saturated at its range, "
        f"{loses}"
    )


def innovation(label: str, what: str, nis_mean: float, dof: int) -> str:
    """Innovations far beyond the filter's noise model (``what``: ``"tilt"``, ``"heading"``)."""
    return (
        f"{label}: the filter's {what} innovations average {nis_mean / dof:.3g} times their expected size (mean "
        f"normalised innovation squared {nis_mean:.3g} for {dof} dof; consistent noise gives about 1): the signals "
        "disagree with each other beyond the noise model"
    )


def gated(label: str, fraction: float) -> str:
    """The filter rejected the accelerometer on most samples."""
    return (
        f"{label}: the filter rejected the accelerometer on {100 * fraction:.0f} % of the samples (|acc| off g on "
        "average over fusion.acc_motion_window_s by more than fusion.acc_gate_mps2): the tilt was corrected rarely"
    )
