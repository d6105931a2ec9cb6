"""Settings of the phase detection (:func:`imupipe.motion.phases.detect_phases`): one dataclass, whose defaults
the config section ``[motion]`` reads (never copies)."""

from __future__ import annotations

from dataclasses import dataclass

#: Body height the segment lengths default to [m] (the built-in model's default height, ``[model.human]``).
DEFAULT_HEIGHT_M = 1.75
#: Segment lengths as fractions of body height (Winter, Biomechanics and Motor Control of Human Movement, Fig.
#: 4.1): shank = knee - ankle (0.285 - 0.039), thigh = hip - knee (0.530 - 0.285).
SHANK_FRACTION_OF_HEIGHT = 0.246
THIGH_FRACTION_OF_HEIGHT = 0.245


@dataclass(frozen=True)
class PhaseParams:
    """Settings of :func:`imupipe.motion.phases.detect_phases`: rest or motion (:mod:`imupipe.motion.activity`,
    ``low_k`` to ``max_onset_shift_s``), posture (:mod:`imupipe.motion.posture`, :mod:`imupipe.motion.episodes`,
    ``standing_below`` to ``min_transition_s``), body events and clinical figures (:mod:`imupipe.motion.events`,
    :mod:`imupipe.motion.clinical`, ``height_m`` to ``five_times_count``).

    Attributes:
        low_k: Hysteresis low threshold, in units of each coordinate's velocity noise (typ. 2.5).
        high_k: Motion-core threshold in units of the velocity noise (typ. 5).
        low_floor_rad_s: Lower bound of the low threshold in [rad/s] (typ. 0.05): slow drift is rest.
        high_floor_rad_s: Lower bound of the core threshold in [rad/s] (typ. 0.3).
        min_rest_s: Shortest rest in [s]; shorter pauses belong to the motion around them (typ. 0.15).
        sustained_motion_s: A run above the low threshold this long [s] is motion even without a core sample
            (slow but real movement, typ. 0.2).
        max_gap_s: Longest NaN gap in [s] bridged by the neighbouring labels (typ. 0.25); a longer gap breaks the
            record: no transition is reported across it.
        velocity_window_s: Savitzky-Golay window in [s] used only where ``qd`` lacks a coordinate.
        max_velocity_noise_rad_s: Upper bound of the estimated velocity noise in [rad/s] (typ. 0.04): with
            low_k it caps the rest threshold (a coordinate moving faster than ~6 deg/s is not at rest).
        onset_window_s: Moving-average window in [s] of the velocities used to refine the edges (typ. 0.1).
        max_onset_shift_s: Largest edge refinement in [s] (typ. 0.3); also how far back an onset search passes
            over a still turning point.
        standing_below: Seatedness (0 standing level, 1 seated level) below which the body has stood up
            (hysteresis, typ. 0.35).
        seated_above: Seatedness above which the body has sat down (typ. 0.65).
        slow_rad_s: The posture coordinates turn slower than this [rad/s] while the body rests on the seat
            (typ. 0.3, 17 deg/s); such samples also set the posture levels.
        seat_dwell_s: A seated episode must hold the legs that slow for this long [s]
            (the seat stops the thigh: >= 0.15 s even in a fast five-times sit-to-stand; a leg swing or a step
            turns round in < 0.06 s). Typ. 0.1.
        min_transition_s: A stand-up that sits down again within this time [s] (the legs past the standing
            threshold for less) is a glitch of the angles, not a rise and a sit-down (typ. 0.3; even a fast rise
            and sit-down keep the legs there >= 0.45 s).
        height_m: Body height [m]: the shank and thigh lengths of the hip height (Winter's fractions).
        seat_clearance_m: Seat-off (seat-on) when the hip joint centre rises above (comes back within) this
            height above its seated rest [m] (typ. 0.02; the criterion of :mod:`imupipe.balance.seat`).
        seat_reference_s: The seat's height is the hip's median over this much of the seated rest just before
            the rise's first movement (just after the sit-down settles) [s] (typ. 0.5): an angle drift of 0.5 deg
            over a long rest moves the hip by 4 mm, a fifth of the clearance.
        test_window_s: The 30-s chair-stand test's window from the first movement [s] (typ. 30).
        five_times_count: Repetitions of the five-times sit-to-stand test (typ. 5).
    """

    low_k: float = 2.5
    high_k: float = 5.0
    low_floor_rad_s: float = 0.05
    high_floor_rad_s: float = 0.3
    min_rest_s: float = 0.15
    sustained_motion_s: float = 0.2
    max_gap_s: float = 0.25
    velocity_window_s: float = 0.2
    max_velocity_noise_rad_s: float = 0.04
    onset_window_s: float = 0.1
    max_onset_shift_s: float = 0.3
    standing_below: float = 0.35
    seated_above: float = 0.65
    slow_rad_s: float = 0.3
    seat_dwell_s: float = 0.1
    min_transition_s: float = 0.3
    height_m: float = DEFAULT_HEIGHT_M
    seat_clearance_m: float = 0.02
    seat_reference_s: float = 0.5
    test_window_s: float = 30.0
    five_times_count: int = 5

    @property
    def shank_length_m(self) -> float:
        """Shank length from the body height, Winter's fraction [m]."""
        return SHANK_FRACTION_OF_HEIGHT * self.height_m

    @property
    def thigh_length_m(self) -> float:
        """Thigh length from the body height, Winter's fraction [m]."""
        return THIGH_FRACTION_OF_HEIGHT * self.height_m
