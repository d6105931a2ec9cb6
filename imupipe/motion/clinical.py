"""Repetitions and the clinical figures of chair-rise tests, from the body's events of each transition.

A *repetition* is one rise and one sit-down, paired in time order starting with whichever comes first (a seated
start: rise then sit-down, as the tests count them; a standing start: sit-down then rise). Its durations:
rise = full extension - trunk flexion start; sit = seat-on - descent start.

Clinical figures (the tests' conventions):

* five-times sit-to-stand (5xSTS): from the first movement (the first rise's trunk flexion start) to the seat-on of
  the fifth repetition [s] (null with fewer than five repetitions); without a thigh angle (no seat-on) to the end of
  the fifth sit-down instead, later by the landing's settling (``five_times_sts_end`` says which);
* 30-s chair stand: the rises whose full extension falls within ``test_window_s`` of the first movement, plus one in
  progress at the end of the window when the hip is past half-way from the seat to its height at full extension
  (the legs' seatedness below one half without a thigh angle); null when the recording ends before the window does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from imupipe.motion.events import RiseEvents, SitEvents
from imupipe.motion.params import PhaseParams

RISE_FIELDS = ("trunk_flexion_start_s", "seat_off_s", "full_extension_s")
SIT_FIELDS = ("descent_start_s", "seat_on_s", "sit_end_s")


@dataclass(frozen=True)
class Repetition:
    """One repetition: its rise and sit-down events (either may be missing at the ends of the recording)."""

    index: int
    rise: RiseEvents | None
    sit: SitEvents | None

    @property
    def rise_duration_s(self) -> float:
        """Rise duration, trunk flexion start to full extension [s]; NaN without a rise."""
        return self.rise.full_extension_s - self.rise.trunk_flexion_start_s if self.rise else math.nan

    @property
    def sit_duration_s(self) -> float:
        """Sit duration, descent start to seat-on [s]; NaN without a sit."""
        return self.sit.seat_on_s - self.sit.descent_start_s if self.sit else math.nan

    def to_json(self) -> dict[str, Any]:
        """The repetition as in ``phases.json`` (times [s], NaN as null)."""
        out: dict[str, Any] = {"index": self.index}
        for name in RISE_FIELDS:
            out[name] = _num(getattr(self.rise, name)) if self.rise else None
        for name in SIT_FIELDS:
            out[name] = _num(getattr(self.sit, name)) if self.sit else None
        out["rise_duration_s"] = _num(self.rise_duration_s)
        out["sit_duration_s"] = _num(self.sit_duration_s)
        out["methods"] = {
            **(self.rise.methods if self.rise else {}),
            **(self.sit.methods if self.sit else {}),
        }
        return out


def _num(x: float) -> float | None:
    return round(float(x), 4) if x is not None and np.isfinite(x) else None


def pair_repetitions(events: list[RiseEvents | SitEvents]) -> list[Repetition]:
    """Pair the transitions into repetitions in time order (module docstring)."""
    if not events:
        return []
    rise_first = isinstance(events[0], RiseEvents)
    out: list[Repetition] = []
    i = 0
    while i < len(events):
        a = events[i]
        b = events[i + 1] if i + 1 < len(events) else None
        first_ok = isinstance(a, RiseEvents) == rise_first
        pair: list[RiseEvents | SitEvents] = [a]
        if first_ok and b is not None and isinstance(b, RiseEvents) != rise_first:
            pair.append(b)
        i += len(pair)
        rise = next((x for x in pair if isinstance(x, RiseEvents)), None)
        sit = next((x for x in pair if isinstance(x, SitEvents)), None)
        out.append(Repetition(len(out), rise, sit))
    return out


def count_in_window(
    reps: list[Repetition], stop_s: float, time_s: np.ndarray, hip_z_m: np.ndarray, seatedness: np.ndarray
) -> int:
    """Rises completed by ``stop_s`` plus one in progress then and past half-way up (module docstring)."""
    count = 0
    for r in reps:
        if r.rise is None:
            continue
        if r.rise.full_extension_s <= stop_s:
            count += 1
        elif r.rise.trunk_flexion_start_s < stop_s:
            k = int(np.clip(np.searchsorted(time_s, stop_s), 0, time_s.size - 1))
            top = r.rise.end_index
            if np.isfinite(r.rise.seat_height_m) and np.isfinite(hip_z_m[k]) and np.isfinite(hip_z_m[top]):
                count += bool(hip_z_m[k] > r.rise.seat_height_m + 0.5 * (hip_z_m[top] - r.rise.seat_height_m))
            else:
                count += bool(seatedness[k] < 0.5)
    return count


def clinical_figures(
    reps: list[Repetition], time_s: np.ndarray, hip_z_m: np.ndarray, seatedness: np.ndarray, p: PhaseParams
) -> dict[str, Any]:
    """Per-repetition durations and the 5xSTS time and 30-s count (module docstring), JSON-ready."""
    rises = [r for r in reps if r.rise is not None]
    out: dict[str, Any] = {
        "repetitions": len(reps),
        "rise_durations_s": [_num(r.rise_duration_s) for r in reps],
        "sit_durations_s": [_num(r.sit_duration_s) for r in reps],
        "first_movement_s": None,
        "last_seat_on_s": None,
        "five_times_sts_s": None,
        "five_times_sts_end": None,
        "count_30s": None,
        "window_s": None,
    }
    if not rises:
        out["note"] = "no rise: no clinical figure"
        return out
    assert rises[0].rise is not None
    first = rises[0].rise.trunk_flexion_start_s
    ons = [r.sit.seat_on_s for r in reps if r.sit is not None and np.isfinite(r.sit.seat_on_s)]
    out["first_movement_s"] = _num(first)
    out["last_seat_on_s"] = _num(max(ons)) if ons else None
    after = [r for r in reps if r.rise is not None and r.rise.trunk_flexion_start_s >= first]
    n5 = p.five_times_count
    if len(after) >= n5 and after[n5 - 1].sit is not None:
        sit = after[n5 - 1].sit
        assert sit is not None
        end, which = (sit.seat_on_s, "seat_on") if np.isfinite(sit.seat_on_s) else (sit.sit_end_s, "sit_end")
        out["five_times_sts_s"] = _num(end - first)
        out["five_times_sts_end"] = which
    stop = first + p.test_window_s
    out["window_s"] = [_num(first), _num(stop)]
    if float(time_s[-1]) >= stop:
        out["count_30s"] = count_in_window(reps, stop, time_s, hip_z_m, seatedness)
    else:
        out["note_count_30s"] = (
            f"the recording ends {float(time_s[-1]) - first:.1f} s after the first movement, before the "
            f"{p.test_window_s:g}-s window does"
        )
    return out
