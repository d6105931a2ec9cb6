"""The body's events that bound each transition, from the angles (no standing or seated rest needed).

Rise (sit-to-stand), in order:

* ``trunk_flexion_start_s``: the rise's first movement. With a trunk angle: the onset of the trunk's forward
  rotation before seat-off (going back from its fastest forward rotation while the rate keeps falling and stays
  above its rest threshold); the edge of a rest just before it when there is one (the first movement of any
  coordinate). Without a trunk angle the same onset of the shank's forward rotation (the knees move over the feet),
  else of the thigh's: later than the trunk's when the trunk leans first (a quasi-static rise).
* ``seat_off_s``: the hip joint centre rises ``seat_clearance_m`` above its height on the seat before (the
  criterion of :mod:`imupipe.balance.seat`), the seat's height being its median over the legs' last still run on
  the seat. Hip height from the shank and thigh angles, foot fixed: ``z = L_shank cos(shank) + L_thigh
  cos(thigh)`` (lengths from the body height); needs a thigh angle (the shank is held at its seated value without a
  shank sensor). Shank only: not determined.
* ``full_extension_s``: the hip and knee reach their extended plateau (the last moving sample before the first
  rest after the rise) or, at a standing turn-round without rest, the instant the legs' seatedness stops falling
  (its rate averaged over ``onset_window_s`` crosses zero).

Sit-down (stand-to-sit):

* ``descent_start_s``: the first motion after full extension: the end of the standing rest, or the legs' last turn
  toward the seat after it (a turn-round: then equal to ``full_extension_s``).
* ``seat_on_s``: the hip joint centre comes back within ``seat_clearance_m`` of its height on the seat after
  (median over the legs' first still run there). Shank only: not determined.
* ``sit_end_s``: the sit-down's motion ends (the first rest after seat-on, after any overshoot has settled; without
  a thigh, after the shank stops tilting forward), or the next rise begins.

Times are on the input's time base [s]; the crossings are interpolated between samples.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from imupipe.fusion.still import moving_average
from imupipe.kinematics.seatedness import SEATED_POSE_RAD
from imupipe.motion.activity import REST, velocity_noise
from imupipe.motion.edges import (
    crossing,
    onset_before,
    zero_down_first,
    zero_down_last,
    zero_up,
    zero_up_last,
)
from imupipe.motion.episodes import Core, Episode
from imupipe.motion.params import PhaseParams
from imupipe.motion.posture import PostureSignal

#: How each event is found, by what the sensors give (``phases.json`` ``events_method``).
METHODS = {
    "onset_trunk": "onset of the trunk's forward rotation before seat-off",
    "onset_legs": "onset of the legs' movement before seat-off (no trunk angle)",
    "hip_height": "hip joint centre seat_clearance_m above (within) its seated-rest height (shank + thigh angles)",
    "hip_height_thigh": "hip height from the thigh angle, the shank held at its seated pose (no shank angle)",
    "needs_thigh": "not determined: seat-off and seat-on need a thigh angle (the hip height)",
    "onset_shank": "onset of the shank's forward rotation before seat-off (no trunk angle)",
    "rest": "the first (last) rest after (before) the movement",
    "turn_round": "the legs' seatedness rate crosses zero (standing turn-round without rest)",
    "next_rise": "the next rise's first movement (no rest after the sit-down)",
}


@dataclass(frozen=True)
class Signals:
    """What the events are found on (all (N,)): time [s], activity labels (0 rest, 1 motion, -1 missing), the
    posture signal, the hip height [m] (NaN when there is no thigh angle) and how it was found, the trunk's forward
    rate [rad/s] (NaN without a trunk angle), the noise of the trunk's, the legs' and the shank's rates [rad/s], the
    shank's rate, and the seatedness rate [1/s] averaged over ``onset_window_s`` (its sign changes are the
    turn-rounds)."""

    time_s: np.ndarray
    labels: np.ndarray
    posture: PostureSignal
    hip_z_m: np.ndarray
    hip_method: str
    trunk_rate_rad_s: np.ndarray
    trunk_noise_rad_s: float
    legs_noise_rad_s: float
    shank_rate_rad_s: np.ndarray
    shank_noise_rad_s: float
    seatedness_rate: np.ndarray


def _dt(time_s: np.ndarray) -> float:
    return float(np.median(np.diff(np.asarray(time_s, dtype=float))))


def hip_height_m(q: Mapping[str, np.ndarray], p: PhaseParams) -> tuple[np.ndarray, str]:
    """Hip joint centre height above the ankle [m] (N,) from the shank and thigh angles, and the method name.

    NaN everywhere (method ``""``) without a thigh angle (``thigh``, or ``shank`` + ``knee``).
    """
    shank = q.get("shank", q.get("ankle"))
    thigh = q.get("thigh")
    if thigh is None and shank is not None and "knee" in q:
        thigh = np.asarray(shank, dtype=float) + np.asarray(q["knee"], dtype=float)
    if thigh is None:
        n = next(iter(q.values())).size if q else 0
        return np.full(n, np.nan), ""
    thigh = np.asarray(thigh, dtype=float)
    if shank is None:
        z_shank = p.shank_length_m * np.cos(SEATED_POSE_RAD["shank"]) * np.ones_like(thigh)
        method = "hip_height_thigh"
    else:
        z_shank = p.shank_length_m * np.cos(np.asarray(shank, dtype=float))
        method = "hip_height"
    return z_shank + p.thigh_length_m * np.cos(thigh), method


def make_signals(
    time_s: np.ndarray,
    q: Mapping[str, np.ndarray],
    qd: Mapping[str, np.ndarray],
    labels: np.ndarray,
    posture: PostureSignal,
    p: PhaseParams,
) -> Signals:
    """Gather the signals of :class:`Signals` from the angles."""
    z, method = hip_height_m(q, p)
    n = np.asarray(time_s).size
    trunk = np.asarray(qd["trunk"], dtype=float) if "trunk" in qd else np.full(n, np.nan)
    shank = qd.get("shank", qd.get("ankle"))
    shank_rate = np.asarray(shank, dtype=float) if shank is not None else np.full(n, np.nan)
    return Signals(
        np.asarray(time_s, dtype=float),
        labels,
        posture,
        z,
        method,
        trunk,
        velocity_noise(trunk, p.max_velocity_noise_rad_s) if np.isfinite(trunk).any() else float("nan"),
        velocity_noise(posture.speed_rad_s, p.max_velocity_noise_rad_s),
        shank_rate,
        velocity_noise(shank_rate, p.max_velocity_noise_rad_s) if shank is not None else float("nan"),
        moving_average(posture.rate_per_s, max(1, int(round(p.onset_window_s / _dt(time_s))))),
    )


def reference_run(
    e: Episode, runs: list[tuple[int, int]], a: int, b: int, dwell: int, last: bool
) -> tuple[int, int]:
    """The seated rest that gives the reference hip height: the last (``last``) or first slow run of at least
    ``dwell`` samples within [a, b] of the episode; else the episode's dwell; else (a, b)."""
    lo, hi = max(a, e.first), min(b, e.last)
    inside = [(max(r0, lo), min(r1, hi)) for r0, r1 in runs if min(r1, hi) - max(r0, lo) + 1 >= dwell]
    if inside:
        return inside[-1] if last else inside[0]
    return e.dwell if e.has_dwell else (lo, max(lo, hi))


@dataclass(frozen=True)
class RiseEvents:
    """Events of one rise [s] with their sample indices (start = first movement, end = full extension)."""

    start_index: int
    end_index: int
    trunk_flexion_start_s: float
    seat_off_s: float
    full_extension_s: float
    seat_height_m: float
    methods: dict[str, str]


@dataclass(frozen=True)
class SitEvents:
    """Events of one sit-down [s] with their sample indices (start = descent start, end = sit end)."""

    start_index: int
    end_index: int
    seat_on_index: int
    descent_start_s: float
    seat_on_s: float
    sit_end_s: float
    seat_height_m: float
    methods: dict[str, str]


def end_of_rise(sig: Signals, core: Core, limit: int) -> tuple[int, float, str]:
    """Full extension after the rise's core, before sample ``limit``: the first rest or the turn-round."""
    t, r = sig.time_s, sig.seatedness_rate
    rest = np.flatnonzero(sig.labels[core.last : limit + 1] == REST)
    i_rest = core.last + int(rest[0]) if rest.size else -1
    if i_rest >= 0:  # the last moving sample before the rest
        i_end = max(core.last, i_rest - 1)
        return i_end, float(t[i_end]), "rest"
    i_zero, t_zero = zero_up(t, r, core.last, limit)
    if i_zero >= 0:
        return i_zero, t_zero, "turn_round"
    seg = sig.posture.seatedness[core.last : limit + 1]
    i = core.last + int(np.nanargmin(seg)) if np.isfinite(seg).any() else limit
    return i, float(t[i]), "turn_round"


def start_of_sit(sig: Signals, core: Core, floor: int) -> tuple[int, float, str]:
    """Descent start before the sit-down's core, after sample ``floor``: the end of the last rest or the
    turn-round."""
    t, r = sig.time_s, sig.seatedness_rate
    rest = np.flatnonzero(sig.labels[floor : core.first + 1] == REST)
    i_rest = floor + int(rest[-1]) + 1 if rest.size else -1
    i_zero, t_zero = zero_up_last(t, r, floor, core.first)
    if i_zero > i_rest:  # the legs turned toward the seat after the rest (a step, a sway): they start there
        return i_zero, t_zero, "turn_round"
    if i_rest >= 0:
        return i_rest, float(t[i_rest]), "rest"
    seg = sig.posture.seatedness[floor : core.first + 1]
    i = floor + int(np.nanargmin(seg)) if np.isfinite(seg).any() else floor
    return i, float(t[i]), "turn_round"


def seat_height(hip_z_m: np.ndarray, run: tuple[int, int]) -> float:
    """The hip's height on the seat [m]: its median over the seated dwell ``run`` (NaN without a sample)."""
    seg = hip_z_m[run[0] : run[1] + 1]
    return float(np.nanmedian(seg)) if np.isfinite(seg).any() else float("nan")


def _seat_off(
    sig: Signals, ref: tuple[int, int], z_ref: float, i_fe: int, p: PhaseParams
) -> tuple[int, float]:
    """Seat-off: the hip rises through ``z_ref + seat_clearance_m`` after its last sample on the seat in the
    still run ``ref``, before full extension; (-1, NaN) without a hip height."""
    if not np.isfinite(z_ref):
        return -1, float("nan")
    level = z_ref + p.seat_clearance_m
    on_seat = np.flatnonzero(sig.hip_z_m[ref[0] : ref[1] + 1] <= level)
    start = ref[0] + int(on_seat[-1]) if on_seat.size else ref[1]
    return crossing(sig.time_s, sig.hip_z_m, start, i_fe, level, upward=True)


def _seat_on(
    sig: Signals, ref: tuple[int, int], z_ref: float, i_ds: int, core: Core, p: PhaseParams
) -> tuple[int, float]:
    """Seat-on: the hip comes down through ``z_ref + seat_clearance_m`` after the descent start, at the latest
    in the still run ``ref``; (-1, NaN) without a hip height."""
    if not np.isfinite(z_ref):
        return -1, float("nan")
    level = z_ref + p.seat_clearance_m
    return crossing(sig.time_s, sig.hip_z_m, i_ds, max(ref[1], core.last), level, upward=False)


@dataclass(frozen=True)
class Context:
    """What every transition's events are found in: the signals, the posture episodes, the slow runs of the
    posture coordinates and the settings."""

    sig: Signals
    episodes: list[Episode]
    runs: list[tuple[int, int]]
    p: PhaseParams

    @cached_property
    def dt_s(self) -> float:
        """The median sample interval [s] (once: a median over the whole recording per transition made the
        events of a 60-minute trial's 600 transitions cost seconds)."""
        return _dt(self.sig.time_s)

    @property
    def dwell(self) -> int:
        """``seat_dwell_s`` in samples."""
        return max(1, int(round(self.p.seat_dwell_s / self.dt_s)))

    def samples(self, duration_s: float) -> int:
        """``duration_s`` [s] in samples (at least 1)."""
        return max(1, int(round(duration_s / self.dt_s)))

    @cached_property
    def onset_rate(self) -> tuple[np.ndarray, float, str]:
        """The rate a rise's first movement is found in, smoothed over ``onset_window_s``, its noise [rad/s] and
        the method name: the trunk's forward rate, else the shank's, else the legs' speed (the same for every
        rise: computed once)."""
        sig, p = self.sig, self.p
        if np.isfinite(sig.trunk_rate_rad_s).any():
            u, noise = np.clip(sig.trunk_rate_rad_s, 0.0, None), sig.trunk_noise_rad_s
            method = "onset_trunk"
        elif np.isfinite(sig.shank_rate_rad_s).any():
            u, noise = np.clip(sig.shank_rate_rad_s, 0.0, None), sig.shank_noise_rad_s
            method = "onset_shank"
        else:
            u, noise = sig.posture.speed_rad_s, sig.legs_noise_rad_s
            method = "onset_legs"
        width = max(1, int(round(p.onset_window_s / self.dt_s)))
        return moving_average(u, width), noise, method


def rise_events(ctx: Context, core: Core, floor: int, limit: int) -> RiseEvents:
    """The events of the rise with ``core``: the first movement after sample ``floor`` (the previous sit's
    seat-on), full extension before ``limit`` (the next sit's core)."""
    sig, episodes, runs, p, dwell = ctx.sig, ctx.episodes, ctx.runs, ctx.p, ctx.dwell
    t = sig.time_s
    e0 = episodes[core.before]
    floor = max(floor, e0.first)
    ref = reference_run(e0, runs, floor, core.first, dwell, last=True)
    i_fe, t_fe, m_fe = end_of_rise(sig, core, limit)
    methods = {"full_extension": m_fe}
    z_ref = seat_height(sig.hip_z_m, ref)
    i_so, t_so = _seat_off(sig, ref, z_ref, i_fe, p)
    methods["seat_off"] = sig.hip_method if np.isfinite(z_ref) else "needs_thigh"
    anchor = i_so
    if anchor < 0 and np.isfinite(sig.shank_rate_rad_s).any():  # the shank's forward peak: after seat-off
        anchor = zero_down_last(sig.shank_rate_rad_s, max(0, floor - 1), core.last)
    anchor = anchor if anchor >= 0 else core.first
    u, noise, methods["trunk_flexion_start"] = ctx.onset_rate
    threshold = max(p.low_k * noise, p.low_floor_rad_s)
    reach = int(round(p.max_onset_shift_s / ctx.dt_s))
    i_on = onset_before(
        u, sig.labels, floor=floor, anchor=anchor, threshold=threshold, noise=2.0 * noise, reach=reach
    )
    before = sig.labels[max(floor, i_on - reach) : i_on]
    rest = np.flatnonzero(before == REST)
    if rest.size:  # a rest just before: the motion's refined edge is the first movement of any coordinate
        i_on = i_on - before.size + int(rest[-1]) + 1
    near = (max(ref[0], i_on - ctx.samples(p.seat_reference_s)), min(ref[1], i_on - 1))
    if (
        np.isfinite(z_ref) and near[1] - near[0] + 1 >= dwell
    ):  # the seat's height just before the first movement
        z_ref = seat_height(sig.hip_z_m, near)
        i_so, t_so = _seat_off(sig, ref, z_ref, i_fe, p)
    return RiseEvents(i_on, i_fe, float(t[i_on]), t_so, t_fe, z_ref, methods)


def sit_events(ctx: Context, core: Core, floor: int, limit: int) -> SitEvents:
    """The events of the sit-down with ``core``: descent start after sample ``floor`` (the previous rise's full
    extension), sit end before ``limit`` (the next rise's core)."""
    sig, episodes, runs, p, dwell = ctx.sig, ctx.episodes, ctx.runs, ctx.p, ctx.dwell
    t = sig.time_s
    e1 = episodes[core.after]
    floor = max(floor, episodes[core.before].first)
    i_ds, t_ds, m_ds = start_of_sit(sig, core, floor)
    methods = {"descent_start": m_ds}
    ref = reference_run(e1, runs, core.last, min(limit, e1.last), dwell, last=False)
    z_ref = seat_height(sig.hip_z_m, ref)
    i_son, t_son = _seat_on(sig, ref, z_ref, i_ds, core, p)
    methods["seat_on"] = sig.hip_method if np.isfinite(z_ref) else "needs_thigh"
    i_from = i_son
    if i_from < 0:  # no seat-on: the legs have sat down once the shank stops tilting forward after the core
        i_from = zero_down_first(sig.shank_rate_rad_s, core.last, limit)
        i_from = i_from if i_from >= 0 else core.last
    rest = np.flatnonzero(sig.labels[i_from : limit + 1] == REST)
    i_end = i_from + int(rest[0]) - 1 if rest.size else limit
    methods["sit_end"] = "rest" if rest.size else "next_rise"
    i_end = max(i_end, i_from)
    near = (i_end + 1, min(ref[1], i_end + ctx.samples(p.seat_reference_s)))
    if rest.size and np.isfinite(z_ref) and near[1] - near[0] + 1 >= dwell:  # the seat's height once settled
        z_ref = seat_height(sig.hip_z_m, near)
        i_son, t_son = _seat_on(sig, ref, z_ref, i_ds, core, p)
    return SitEvents(i_ds, i_end, i_from, t_ds, t_son, float(t[i_end]), z_ref, methods)


def transition_events(
    sig: Signals, episodes: list[Episode], cores: list[Core], runs: list[tuple[int, int]], p: PhaseParams
) -> list[RiseEvents | SitEvents]:
    """The events of every transition in time order; a sit-down ends at the latest just before the next rise's
    first movement, and a rise starts after the previous sit-down's seat-on."""
    ctx = Context(sig, episodes, runs, p)
    n = sig.time_s.size
    out: list[RiseEvents | SitEvents] = []
    floor = 0
    for k, c in enumerate(cores):
        limit = cores[k + 1].first if k + 1 < len(cores) else n - 1
        if c.kind == "sit_to_stand":
            rise = rise_events(ctx, c, floor, limit)
            if out and isinstance(out[-1], SitEvents) and out[-1].end_index >= rise.start_index:
                prev = out[-1]
                end = max(prev.start_index, rise.start_index - 1)
                out[-1] = SitEvents(
                    prev.start_index,
                    end,
                    min(prev.seat_on_index, end),
                    prev.descent_start_s,
                    prev.seat_on_s,
                    float(sig.time_s[end]),
                    prev.seat_height_m,
                    {**prev.methods, "sit_end": "next_rise"},
                )
            out.append(rise)
            floor = rise.end_index
        else:
            sit = sit_events(ctx, c, floor, limit)
            if out and isinstance(out[-1], RiseEvents) and sit.start_index <= out[-1].end_index:
                sit = SitEvents(
                    out[-1].end_index + 1,
                    max(sit.end_index, out[-1].end_index + 1),
                    sit.seat_on_index,
                    sit.descent_start_s,
                    sit.seat_on_s,
                    sit.sit_end_s,
                    sit.seat_height_m,
                    sit.methods,
                )
            out.append(sit)
            floor = sit.seat_on_index
    return out
