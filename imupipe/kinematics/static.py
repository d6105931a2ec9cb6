"""Static-pose detection: the upright reference of a trial, common to every sensor.

A sample is *still* when, for every sensor, the angular rate norm (raw gyro; from the orientations, the tilt
rate only, so that heading drift does not count as motion; moving average over ``static_smoothing_s``) is below
``static_gyro_max_rad_s`` and, where accelerometers are given, the specific force norm is within
``static_acc_tol_mps2`` of g (:func:`imupipe.fusion.still.still_samples`). A *still window* is a still run of at
least ``static_min_duration_s``.

The static window is the explicit ``static_window_s = (start_s, end_s)``, or else the first still window, which
must start within ``static_search_s`` of the first sample (the subject stands still at the start, seed 004
§6.3.2) -- unless that window is *seated*. Real recordings often start seated; a still test cannot tell sitting
from standing, and calibrating on a seated pose puts the thigh ~80 deg off. Two cues tell the posture:

* the height change of each movement between two still runs (of at least :data:`REST_MIN_S`), per sensor from
  its accelerometer (:func:`imupipe.kinematics.heights.height_change_m`): a still run is standing when the body
  descends after it or rose before it, seated when the opposite. In a sit-to-stand the mid-thigh sensor rises
  ~0.15-0.2 m, the trunk and arm sensors ~0.35-0.4 m, the shank sensor ~0.02 m; the sensors that move most
  vertically decide, and a height change counts from ``static_min_rise_m``;
* the thigh's posture (:mod:`imupipe.kinematics.posture`), which needs no still run at all: the thigh turns
  ~85 deg between seated and standing, and the heights between its turns say which end is standing.

When the first still window is seated, the first later still window that is standing is taken, wherever it
starts, with the source :data:`STANDING_AFTER_SEATED`; when none is standing (a 5xSTS test turns round standing
without a pause) the thigh's instants of full extension are the reference (source
:data:`imupipe.kinematics.reference.UPRIGHT_INSTANTS`); when the posture cannot be established either,
:class:`CalibrationError` says what was found. Where the still runs' heights cannot tell (a cue too weak, no
later still run, a long movement) the thigh's posture decides; where both tell, they must agree. The first still
window is taken unchecked, as before these cues existed, only when neither can tell (no accelerometer, no thigh
sensor: a shank-only trial), and when ``static_pose_rad`` declares a pose that is not standing by the one posture
classifier (:func:`declared_posture`: a thigh more than :data:`UPRIGHT_THIGH_MAX_RAD` forward of vertical, or
implausibly far behind it; the user says the static pose is seated; refused if the thigh's posture says it is
standing). Every posture label is a :class:`~imupipe.kinematics.seatedness.PostureClass`. The evidence records
which case held.

Each sensor's vertical in its own frame is the average over the reference of ``R_world_from_sensor^T e_z`` (the
fused orientation's own vertical, so a constant tilt error of the filter cancels between calibration and angles).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..conventions import GRAVITY_MPS2
from ..errors import CalibrationError
from ..fusion.still import runs_of_true, still_samples
from .heights import one_way_height_change_m
from .params import AnglesParams
from .posture import Posture
from .reference import UPRIGHT_INSTANTS, StaticWindow, instants_window, upright_half_width
from .seatedness import SEATED_POSE_RAD, PostureClass, classify_pose, posture_by_heights

#: Source of a static window taken after a seated first still window.
STANDING_AFTER_SEATED = "detected_standing_after_seated_start"
#: Longest movement between two still runs whose height change is trusted [s]: the double integration's
#: error grows with the square of the duration (time-varying tilt error times horizontal acceleration), and a
#: sit-to-stand with its hesitations lasts a few seconds.
MAX_MOVEMENT_S = 10.0
#: The posture check applies when ``static_pose_rad`` declares an upright thigh (within this of vertical) [rad]:
#: a user who declares a seated static pose wants the seated window. The declared pose is classified by the one
#: posture classifier (:func:`declared_posture`) with its seated threshold at this thigh angle.
UPRIGHT_THIGH_MAX_RAD = np.pi / 4
#: Shortest still run that delimits a movement [s] (zero velocity there), shorter than a static window.
REST_MIN_S = 0.3
#: How far the integration of a movement reaches into each still window [s] (at most half of it): the still test
#: ends while the body already moves slowly (rate threshold, smoothing), where the velocity is not yet zero.
REST_MARGIN_S = 0.5


def declared_posture(params: AnglesParams) -> PostureClass:
    """The posture of the declared static pose by the one pose classifier.

    :func:`~imupipe.kinematics.seatedness.classify_pose` on ``static_pose_rad`` (shank, thigh, trunk, arm [rad];
    only the thigh votes when it is there), seated from a thigh :data:`UPRIGHT_THIGH_MAX_RAD` forward of vertical.
    Before the classifier this test was ``|thigh| > UPRIGHT_THIGH_MAX_RAD``; the two differ only for a thigh
    declared 0.725 to 0.785 rad behind vertical, now ``IMPLAUSIBLE`` (and so not standing) as everything beyond.

    Args:
        params: The angles stage's parameters (``static_pose_rad``).

    Returns:
        ``STANDING``, ``SEATED`` or ``IMPLAUSIBLE`` (a thigh bent backwards by more than half a seated pose).
    """
    shank, thigh, trunk, arm = params.static_pose_rad
    pose = {"shank": shank, "thigh": thigh, "trunk": trunk, "arm": arm}
    return classify_pose(pose, threshold=UPRIGHT_THIGH_MAX_RAD / abs(SEATED_POSE_RAD["thigh"]))[0]


def still_mask(
    rate_s: float,
    gyro_norm_by_sensor: dict[str, np.ndarray],
    acc_norm_by_sensor: dict[str, np.ndarray] | None,
    params: AnglesParams,
) -> np.ndarray:
    """(N,) True where every sensor is still (see the module docstring; :func:`imupipe.fusion.still.still_samples`
    with the ``static_*`` thresholds)."""
    return still_samples(
        rate_s,
        gyro_norm_by_sensor,
        acc_norm_by_sensor,
        smoothing_s=params.static_smoothing_s,
        rate_max_rad_s=params.static_gyro_max_rad_s,
        acc_tol_mps2=params.static_acc_tol_mps2,
        gravity_mps2=GRAVITY_MPS2,
    )


def _still_runs(
    t: np.ndarray,
    gyro_norm_by_sensor: dict[str, np.ndarray],
    acc_norm_by_sensor: dict[str, np.ndarray] | None,
    params: AnglesParams,
) -> tuple[list[tuple[int, int]], int, float]:
    """Still runs of at least :data:`REST_MIN_S` as (start, stop) indices, the samples a still *window* needs
    (``static_min_duration_s``), and the longest still run [s]."""
    rate_s = 1.0 / float(np.median(np.diff(t)))
    still = still_mask(rate_s, gyro_norm_by_sensor, acc_norm_by_sensor, params)
    need = int(np.ceil(params.static_min_duration_s * rate_s))
    shortest = min(need, max(2, int(np.ceil(REST_MIN_S * rate_s))))
    every = runs_of_true(still)
    longest = float(max(b - a for a, b in every) / rate_s) if every else 0.0
    runs = [(a, b) for a, b in every if b - a >= shortest]
    return runs, need, longest


def _window(t: np.ndarray, run: tuple[int, int], source: str) -> StaticWindow:
    a, b = run
    return StaticWindow(a, b, float(t[a]), float(t[b - 1]), source)


def _span(t: np.ndarray, run: tuple[int, int]) -> str:
    return f"{t[run[0]]:.2f}..{t[run[1] - 1]:.2f} s"


def _movement_heights(
    t: np.ndarray,
    runs: list[tuple[int, int]],
    vertical_acc_by_sensor: dict[str, np.ndarray],
    min_rise_m: float,
) -> list[dict[str, Any]]:
    """Per movement between consecutive still runs: its span [s] and each sensor's height change [m] (NaN when the
    movement is too long, or the sensor goes both up and down by ``min_rise_m``: several transitions,
    :func:`~imupipe.kinematics.heights.one_way_height_change_m`)."""
    margin = int(round(REST_MARGIN_S / float(np.median(np.diff(t)))))
    out = []
    for (a0, b0), (a1, b1) in zip(runs[:-1], runs[1:], strict=True):
        lo = b0 - min(margin, (b0 - a0) // 2)
        hi = a1 + min(margin, (b1 - a1) // 2)
        too_long = t[a1] - t[b0 - 1] > MAX_MOVEMENT_S
        heights = {
            name: float("nan") if too_long else one_way_height_change_m(t, acc, lo, hi, min_rise_m)
            for name, acc in vertical_acc_by_sensor.items()
        }
        out.append({"start_s": float(t[b0 - 1]), "end_s": float(t[a1]), "height_change_m": heights})
    return out


def choose_static_window(
    time_s: np.ndarray,
    gyro_norm_by_sensor: dict[str, np.ndarray],
    acc_norm_by_sensor: dict[str, np.ndarray] | None,
    params: AnglesParams,
    vertical_acc_by_sensor: dict[str, np.ndarray] | None = None,
    posture: Posture | None = None,
) -> tuple[StaticWindow, dict[str, Any]]:
    """The static upright reference (explicit from params, or detected, standing by the height cue or the thigh's
    posture; see the module docstring) and the evidence for it, JSON-ready.

    Movements are delimited by every still run of at least :data:`REST_MIN_S` (zero velocity holds there too), so
    that a brief stand between two sittings still shows as standing and the refusal can name it; only still runs
    of ``static_min_duration_s`` can become the static window.

    Args:
        time_s: (N,) common time base [s].
        gyro_norm_by_sensor: Name -> (N,) angular rate norm [rad/s] (NaN where missing).
        acc_norm_by_sensor: Name -> (N,) specific force norm [m/s^2], or None (not used).
        params: Thresholds (``static_*``).
        vertical_acc_by_sensor: Name -> (N,) upward acceleration in the world [m/s^2]
            (:func:`imupipe.kinematics.heights.vertical_acceleration_in_world`), or None: no height cue.
        posture: The thigh's posture (:func:`imupipe.kinematics.posture.establish_posture`), or None. When
            established it decides where the still runs' heights cannot, checks them where they can, and gives
            the upright instants when no standing still window exists.

    Returns:
        The reference, and ``evidence``: ``cue`` (``"height_change"``, ``"thigh_posture"``, ``"weak"``,
        ``"unavailable"``, ``"explicit"``, ``"not used"``), ``note`` (one line), with accelerometers
        ``still_runs`` (``start_s``, ``end_s``, ``posture``: standing / seated / unknown, ``window``: long enough to
        calibrate on), ``movements`` (each sensor's ``height_change_m`` and the ``combined_m`` of the deciding
        ``sensors``), ``largest_height_change_m`` per sensor, ``min_rise_m``; ``posture`` (the thigh's evidence,
        :meth:`imupipe.kinematics.posture.Posture.evidence`) when one is given.

    Raises:
        CalibrationError: No still window within ``static_search_s`` and no established posture; the first is
            seated and no later one is standing nor any upright instant known; the still runs' heights contradict
            the thigh's posture; a declared seated pose on a standing window; or the explicit window holds no
            sample.
    """
    t = np.asarray(time_s, dtype=float)
    if t.shape[0] < 2:
        raise CalibrationError(f"static pose: only {t.shape[0]} samples; need a standing-still period")
    established = posture is not None and posture.established
    extra = {"posture": posture.evidence(t)} if posture is not None else {}
    if params.static_window_s is not None:
        window = _explicit_window(t, params)
        return window, {"cue": "explicit", "note": "static_window_s given: posture not checked", **extra}
    all_runs, need, longest = _still_runs(t, gyro_norm_by_sensor, acc_norm_by_sensor, params)
    first_j = next((j for j, (a, b) in enumerate(all_runs) if b - a >= need), None)
    if first_j is None or t[all_runs[first_j][0]] - t[0] > params.static_search_s:
        if established:
            assert posture is not None
            return _by_posture(t, all_runs, need, posture, {"cue": "thigh_posture", **extra})
        why = f"; {posture.reason}" if posture is not None else ""
        raise CalibrationError(
            f"static pose: no still period of {params.static_min_duration_s:.2f} s within the first "
            f"{params.static_search_s:.1f} s (longest still run {longest:.2f} s with gyro < "
            f"{params.static_gyro_max_rad_s} rad/s, |acc|-g < {params.static_acc_tol_mps2} m/s^2){why}; give "
            "static_window_s"
        )
    runs = all_runs[first_j:]
    is_window = [b - a >= need for a, b in runs]
    first = _window(t, runs[0], "detected")
    if declared_posture(params) in (PostureClass.SEATED, PostureClass.IMPLAUSIBLE):
        if established and posture is not None and posture.posture_of(*runs[0]) is PostureClass.STANDING:
            raise CalibrationError(
                f"static pose: static_pose_rad declares a seated thigh ({params.static_pose_rad[1]:+.2f} rad) but "
                f"the first still window {_span(t, runs[0])} is standing ({posture.reason}); set "
                "[calibration] static_window_s to the seated period"
            )
        return first, {
            "cue": "not used",
            "note": "static_pose_rad declares a non-upright thigh: the first still window is taken as that pose",
            **extra,
        }
    vertical = {k: v for k, v in (vertical_acc_by_sensor or {}).items() if v is not None}
    if not vertical or len(runs) < 2:
        if established and posture is not None:
            return _by_posture(t, all_runs, need, posture, {"cue": "thigh_posture", **extra})
        what = "no accelerometer" if not vertical else "no still run after the first still window"
        return first, {
            "cue": "unavailable",
            "note": f"{what}: posture not checked, the first still window is taken as standing",
            **extra,
        }
    evidence, postures = _height_cue(t, runs, vertical, params)
    evidence.update(extra)
    if postures is None or postures[0] is PostureClass.UNKNOWN:
        if established and posture is not None:
            return _by_posture(t, all_runs, need, posture, {**evidence, "cue": "thigh_posture"})
        if postures is None:
            return first, evidence
    assert postures is not None
    evidence["still_runs"] = [
        {"start_s": float(t[a]), "end_s": float(t[b - 1]), "posture": p, "window": w}
        for (a, b), p, w in zip(runs, postures, is_window, strict=True)
    ]
    if established and posture is not None:
        _check_against_posture(t, runs, postures, posture)
    sensors = evidence["sensors"]
    rise = evidence["movements"][0]["combined_m"]
    if postures[0] is not PostureClass.SEATED:
        evidence["note"] = f"first still window {_span(t, runs[0])} is {postures[0]} by the height cue"
        return first, evidence
    later = next((j for j, p in enumerate(postures) if p is PostureClass.STANDING and is_window[j]), None)
    if later is None:
        if established and posture is not None:
            return _by_posture(t, all_runs, need, posture, {**evidence, "cue": "thigh_posture"})
        short = [_span(t, r) for r, p in zip(runs, postures, strict=True) if p is PostureClass.STANDING]
        found = f"standing only {', '.join(short)}, shorter than" if short else "none standing for"
        why = f"; {posture.reason}" if posture is not None else ""
        raise CalibrationError(
            f"static pose: the first still window {_span(t, runs[0])} is seated (the {', '.join(sensors)} "
            f"sensors rise {rise:+.2f} m after it) and no later still run is a standing window ({found} "
            f"static_min_duration_s = {params.static_min_duration_s:.2f} s){why}; set [calibration] "
            "static_window_s = [start_s, end_s] to a standing-still period"
        )
    evidence["note"] = (
        f"first still window {_span(t, runs[0])} is seated ({', '.join(sensors)} rise {rise:+.2f} m after it); "
        f"calibrated on the standing still window {_span(t, runs[later])}"
    )
    return _window(t, runs[later], STANDING_AFTER_SEATED), evidence


def _explicit_window(t: np.ndarray, params: AnglesParams) -> StaticWindow:
    assert params.static_window_s is not None
    start_s, end_s = params.static_window_s
    idx = np.flatnonzero((t >= start_s) & (t <= end_s))
    if idx.size < 2:
        raise CalibrationError(
            f"static pose: static_window_s=({start_s}, {end_s}) holds {idx.size} samples of a trial spanning "
            f"{t[0]:.2f}..{t[-1]:.2f} s"
        )
    return StaticWindow(int(idx[0]), int(idx[-1]) + 1, float(t[idx[0]]), float(t[idx[-1]]), "params")


def _height_cue(
    t: np.ndarray, runs: list[tuple[int, int]], vertical: dict[str, np.ndarray], params: AnglesParams
) -> tuple[dict[str, Any], list[PostureClass] | None]:
    """The height changes between the still runs and the still runs' postures (None when the cue is too weak)."""
    movements = _movement_heights(t, runs, vertical, params.static_min_rise_m)
    mobility = {
        name: max(
            (abs(m["height_change_m"][name]) for m in movements if np.isfinite(m["height_change_m"][name])),
            default=0.0,
        )
        for name in vertical
    }
    strongest = max(mobility.values())
    evidence: dict[str, Any] = {
        "min_rise_m": params.static_min_rise_m,
        "movements": movements,
        "largest_height_change_m": mobility,
    }
    if strongest < params.static_min_rise_m:
        evidence.update(
            cue="weak",
            note=f"height cue too weak: no sensor ({', '.join(vertical)}) moves vertically by "
            f"{params.static_min_rise_m:.2f} m between still runs (largest {strongest:.3f} m); the first still "
            "window is taken as standing, unchecked (set static_window_s if the trial starts seated)",
        )
        return evidence, None
    # The sensors that move most vertically decide (thigh, trunk, arm; not the shank), so that one that barely
    # moves does not dilute the cue.
    sensors = [name for name in vertical if mobility[name] >= 0.5 * strongest]
    for m in movements:
        values = [m["height_change_m"][s] for s in sensors if np.isfinite(m["height_change_m"][s])]
        m["combined_m"] = float(np.mean(values)) if values else float("nan")
    evidence.update(cue="height_change", sensors=sensors)
    return evidence, posture_by_heights([m["combined_m"] for m in movements], params.static_min_rise_m)


def _check_against_posture(
    t: np.ndarray, runs: list[tuple[int, int]], postures: list[PostureClass], posture: Posture
) -> None:
    """Refuse when a still run's posture by its neighbouring height changes contradicts the thigh's."""
    for run, by_height in zip(runs, postures, strict=True):
        by_thigh = posture.posture_of(*run)
        if PostureClass.UNKNOWN not in (by_height, by_thigh) and by_height != by_thigh:
            raise CalibrationError(
                f"static pose: the still run {_span(t, run)} is {by_height} by the height changes next to it but "
                f"{by_thigh} by the thigh ({posture.reason}): posture not established; set [calibration] "
                "static_window_s to a standing-still period"
            )


def _by_posture(
    t: np.ndarray, runs: list[tuple[int, int]], need: int, posture: Posture, evidence: dict[str, Any]
) -> tuple[StaticWindow, dict[str, Any]]:
    """The first standing still window by the thigh's posture, else the upright instants."""
    windows = [r for r in runs if r[1] - r[0] >= need]
    kinds = [posture.posture_of(*r) for r in windows]
    evidence["still_runs"] = [
        {"start_s": float(t[a]), "end_s": float(t[b - 1]), "posture": k, "window": True}
        for (a, b), k in zip(windows, kinds, strict=True)
    ]
    j = next((j for j, k in enumerate(kinds) if k is PostureClass.STANDING), None)
    if j is not None:
        source = (
            "detected"
            if j == 0
            else STANDING_AFTER_SEATED
            if PostureClass.SEATED in kinds[:j]
            else "detected_standing"
        )
        evidence["note"] = f"still window {_span(t, windows[j])} is standing by the thigh ({posture.reason})"
        return _window(t, windows[j], source), evidence
    window = instants_window(t, posture.standing_instants(), upright_half_width(t), UPRIGHT_INSTANTS)
    n = len(posture.standing_instants())
    evidence["note"] = (
        f"no standing still window ({len(windows)} still windows, all seated or unknown): calibrated on the "
        f"{n} upright instant{'s' if n != 1 else ''} of full extension ({posture.reason})"
    )
    return window, evidence


def find_static_window(
    time_s: np.ndarray,
    gyro_norm_by_sensor: dict[str, np.ndarray],
    acc_norm_by_sensor: dict[str, np.ndarray] | None,
    params: AnglesParams,
    vertical_acc_by_sensor: dict[str, np.ndarray] | None = None,
) -> StaticWindow:
    """The static-pose window of :func:`choose_static_window`, without its evidence.

    Raises:
        CalibrationError: See :func:`choose_static_window`.
    """
    return choose_static_window(
        time_s, gyro_norm_by_sensor, acc_norm_by_sensor, params, vertical_acc_by_sensor
    )[0]
