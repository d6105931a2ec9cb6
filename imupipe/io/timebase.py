"""Sample instants -> integer counters: the rate measured on a time column, its jitter, and the counter of each
sample on the trial's common axis (``k = round((t - t0) * rate)``).

A table's or a Motion-BIDS recording's time column is turned into the counters the synchronisation works with, so
that a sample missing from a sensor is a gap, exactly like a dropped packet of an MT Manager export.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from imupipe.errors import InputFormatError


class Lines(Protocol):
    """1-based file line of a data row (an array, or :class:`imupipe.io.xsens_block.LineNumbers`)."""

    def __getitem__(self, row: int) -> int: ...


#: A measured rate within this fraction of a whole number of Hz is that number (timestamp quantisation).
NOMINAL_REL_TOL = 1e-4
#: Largest distance of a sample from its slot on the uniform grid [periods] before the counters would be wrong.
MAX_JITTER_PERIODS = 0.45


def _check_increasing(p: Path, t_s: np.ndarray, lines: Lines, name: str) -> None:
    bad = np.flatnonzero(~np.isfinite(t_s))
    if bad.size:
        i = int(bad[0])
        raise InputFormatError(
            f"{p}: line {lines[i]}: {name} is empty or not finite (every row needs a time)"
        )
    step = np.diff(t_s)
    if step.size and step.min() <= 0:
        i = int(np.flatnonzero(step <= 0)[0])
        raise InputFormatError(
            f"{p}: line {lines[i + 1]}: {name} does not increase ({t_s[i]:.9g} s then {t_s[i + 1]:.9g} s)"
        )


def measure_rate(p: Path, t_s: np.ndarray, lines: Lines, name: str) -> float:
    """The sample rate [Hz] of a time column ``t_s`` [s]: the slope of a least-squares line through (slot, time),
    each step between samples counted as a whole number of median steps (so gaps of missing samples and the jitter
    of single samples do not accumulate), snapped to a whole number of Hz within :data:`NOMINAL_REL_TOL`.

    Raises:
        InputFormatError: Fewer than two samples, a time that is not finite or does not increase (naming the line).
    """
    _check_increasing(p, t_s, lines, name)
    if t_s.size < 2:
        raise InputFormatError(f"{p}: {name}: one sample cannot give a rate; give input.rate_hz")
    step = float(np.median(np.diff(t_s)))
    slot = np.concatenate([[0.0], np.cumsum(np.maximum(np.round(np.diff(t_s) / step), 1.0))])
    dk = slot - slot.mean()
    # einsum, not np.dot: a 1-D dot goes to BLAS, whose threads (when OPENBLAS_NUM_THREADS is not 1) cost 1-12 ms
    # to wake on a loaded machine for 60,000 samples, and sum in an order that depends on their count.
    period = float(np.einsum("i,i->", dk, t_s - t_s.mean()) / np.einsum("i,i->", dk, dk))
    rate = 1.0 / period
    if abs(rate - round(rate)) <= NOMINAL_REL_TOL * rate:
        rate = float(round(rate))
    return rate


def counters_from_time(
    p: Path, t_s: np.ndarray, lines: Lines, name: str, rate_hz: float, t0_s: float
) -> tuple[np.ndarray, dict[str, float]]:
    """Integer counters ``round((t - t0) * rate)`` and the jitter of the samples about their slots.

    Returns:
        The counters (N,) and ``{"jitter_rms_s", "jitter_max_s"}``: the RMS and the largest distance [s] of a
        sample from its slot, the file's constant offset from ``t0`` removed.

    Raises:
        InputFormatError: A time that does not increase, or samples so irregular for ``rate_hz`` that two fall in
            one slot or one lies near the middle between slots (naming the line and the rate).
    """
    _check_increasing(p, t_s, lines, name)
    position = (t_s - t0_s) * rate_hz
    offset = float(np.median(position - np.round(position)))
    counter = np.round(position - offset).astype(np.int64)
    residual_periods = position - offset - counter
    worst = int(np.argmax(np.abs(residual_periods)))
    step = np.diff(counter)
    if (step.size and step.min() <= 0) or abs(residual_periods[worst]) > MAX_JITTER_PERIODS:
        i = int(np.flatnonzero(step <= 0)[0]) + 1 if step.size and step.min() <= 0 else worst
        raise InputFormatError(
            f"{p}: line {lines[i]}: {name} {t_s[i]:.9g} s is {abs(residual_periods[i]):.2f} periods from the "
            f"{rate_hz:g} Hz grid: the samples are too irregular for one rate (give input.rate_hz, or resample)"
        )
    residual_s = residual_periods / rate_hz
    return counter, {
        "jitter_rms_s": float(np.sqrt(np.mean(residual_s**2))),
        "jitter_max_s": float(np.max(np.abs(residual_s))),
    }
