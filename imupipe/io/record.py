"""One sensor's recording as read from its file, whatever the format: the common output of every reader.

MT Manager exports (:mod:`~imupipe.io.xsens_text`), column-mapped tables (:mod:`~imupipe.io.table`) and Motion-BIDS
recordings (:mod:`~imupipe.io.bids_read`) all give :class:`SensorRecord` objects; :func:`imupipe.io.trial.read_trial`
synchronises them by counter. A record holds the rows of the file as they are (no resampling, no gap filling),
except the rows a reader masked as impossible (:mod:`~imupipe.io.plausible`), which are NaN and listed in
``masked_rows``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

#: The signals a :class:`SensorRecord` and a :class:`~imupipe.io.streams.SyncedSensor` share.
SIGNALS = ("acc_in_sensor_mps2", "gyr_in_sensor_rad_s", "mag_in_sensor_au", "global_from_sensor_quat_wxyz")


def _no_rows() -> np.ndarray:
    return np.zeros(0, dtype=np.intp)


#: Size of a transparent huge page [bytes] (x86-64, arm64 with 4 kB pages).
_HUGE_PAGE_BYTES = 2 << 20
#: numpy asks the kernel for transparent huge pages (``madvise``) for an allocation from this size [bytes].
_HUGE_BUFFER_BYTES = 4 << 20


def signal_blocks(n_rows: int, widths: Sequence[int]) -> list[np.ndarray]:
    """Uninitialised (n_rows, k) float blocks, one per width ``k``, each C-contiguous, carved from one buffer.

    The page faults of fresh memory were most of the cost of building a reader's blocks (~3 us per 4 kB page on a
    shared virtual machine). One allocation per sensor instead of one per stream is large enough for numpy to ask
    for transparent huge pages (from 4 MiB on), and it is started on a 2 MiB boundary (2 MiB of address space more,
    never touched) so that huge pages cover it whole, not only those that happen to fall inside it: the Motion-BIDS
    bench file's 4 tracked points (6 MB each) took 6,646 page faults with a block per stream, 3,696 with one
    buffer, ~2,200 aligned (the Motion-BIDS read's CPU ratio to pandas, one thread, 0.82 -> 0.87-0.89). At most the buffer's last
    huge page is resident beyond its data. The blocks share the buffer's lifetime.
    """
    size = n_rows * sum(widths)
    if size * 8 >= _HUGE_BUFFER_BYTES:
        padded = np.empty(size + _HUGE_PAGE_BYTES // 8)
        start = (-padded.ctypes.data % _HUGE_PAGE_BYTES) // 8
        buffer = padded[start : start + size]
    else:
        buffer = np.empty(size)
    out, offset = [], 0
    for k in widths:
        out.append(buffer[offset : offset + n_rows * k].reshape(n_rows, k))
        offset += n_rows * k
    return out


@dataclass(frozen=True)
class PlacedSignals:
    """A record's signals already on its counter axis, for the synchronisation to crop instead of gathering rows.

    A reader whose data rows are consecutive counters (a table's or a Motion-BIDS recording's rows, one per
    sample instant, a sensor's missing samples being empty rows) has them there at the cost of one pass per
    column: row ``i`` holds counter ``first_counter + i``, NaN where the record has no row (an empty row) or the
    row is masked. Gathering the record's rows and placing them again on the trial's axis would be two passes.

    Attributes:
        first_counter: Counter of row 0 (the record's ``counter[0]``, on the record's own axis).
        acc_in_sensor_mps2: (M, 3) [m/s^2] or None; M = ``counter[-1] - counter[0] + 1``.
        gyr_in_sensor_rad_s: (M, 3) [rad/s] or None.
        mag_in_sensor_au: (M, 3) [a.u.] or None.
        global_from_sensor_quat_wxyz: (M, 4) scalar first, or None.
    """

    first_counter: int
    acc_in_sensor_mps2: np.ndarray | None = None
    gyr_in_sensor_rad_s: np.ndarray | None = None
    mag_in_sensor_au: np.ndarray | None = None
    global_from_sensor_quat_wxyz: np.ndarray | None = None

    @property
    def nbytes(self) -> int:
        """Bytes of the placed signals."""
        return sum(a.nbytes for a in (getattr(self, name) for name in SIGNALS) if a is not None)


@dataclass(frozen=True)
class SensorRecord:
    """The content of one sensor's recording, as in the file.

    Attributes:
        path: The file read.
        device_id: Sensor name: the Xsens device ID (8 upper-case hex digits) from the file name suffix or the
            header, else the file stem; a table's sensor name; a Motion-BIDS tracked point.
        counter_raw: (N,) the counter as written (16-bit PacketCounter), or the sample index from the time column.
        counter: (N,) the same counters unwrapped (int64, strictly increasing).
        columns: Column names as in the file (stripped), the counter first.
        data: Column name -> (N,) float values as written, NaN where the field was empty or ``NaN`` (MT Manager
            exports; empty for tables and Motion-BIDS, whose values are only in the signal blocks).
        rate_hz: Rate stated by the file (header, sidecar) or measured on its time column [Hz], or None.
        header: Header key -> value (keys stripped, up to the first ``:``; values stripped).
        header_layout: ``"mt4"`` (4/5 lines), ``"mt2022"`` (12 lines), ``"mtx"`` (``Sample rate``), ``"bare"``
            (``Key: value`` lines without ``//``), ``"table"``, ``"bids"`` or ``"none"``.
        header_global_frame: ``"ENU"``/``"NWU"``/... from ``// Coordinate system:``, or None.
        delimiter: The field separator found.
        acc_in_sensor_mps2: (N, 3) specific force [m/s^2] or None.
        gyr_in_sensor_rad_s: (N, 3) angular rate [rad/s] or None.
        mag_in_sensor_au: (N, 3) magnetic field [a.u.: Xsens' normalised units, or Gauss for a field given in
            uT or Gauss] or None. The fusion uses only its direction and its norm relative to the start.
        global_from_sensor_quat_wxyz: (N, 4) on-board orientation (sensor -> global), scalar first, or None.
        orientation_source: ``"Quat"``, ``"Mat"`` or ``"Euler"``: which columns gave the orientation, or None.
        warnings: Human-readable remarks, each naming the file (e.g. a cut last line dropped).
        device_id_source: Where ``device_id`` came from: ``"file name"``, ``"header"``, ``"file stem"``,
            ``"table"`` or ``"tracked point"``.
        counter_wraps: True for a 16-bit counter (sensors of a trial are aligned modulo 65536); False for counters
            derived from a time column (already on one axis).
        rate_source: Where ``rate_hz`` came from: ``"header"``, ``"time column"``, ``"sidecar"``, or None.
        timing: Figures of a time column the rate was measured on: ``jitter_rms_s``, ``jitter_max_s`` (the
            samples' distance from the fitted uniform grid [s]); empty otherwise.
        masked_rows: Row indices masked as impossible (non-finite, out of any sensor's range, orientation that is
            not a rotation): their signals are NaN, and the trial treats them as absent samples.
        sample_time_fine_hz: Ticks per second of ``SampleTimeFine`` [Hz]: 10,000 in MT Manager exports (0.1 ms),
            1,000,000 in Movella DOT exports (us).
        placed: The signals on the counter axis (:class:`PlacedSignals`) instead of per row: set only by the
            table and Motion-BIDS readers asked for records to synchronise (``placed=True``, as
            :func:`imupipe.io.recording.read_recording` does) when the rows are consecutive counters; the four
            signal fields above are then None. None otherwise.
    """

    path: str
    device_id: str
    counter_raw: np.ndarray
    counter: np.ndarray
    columns: tuple[str, ...]
    data: dict[str, np.ndarray]
    rate_hz: float | None = None
    header: dict[str, str] = field(default_factory=dict)
    header_layout: str = "none"
    header_global_frame: str | None = None
    delimiter: str = "\t"
    acc_in_sensor_mps2: np.ndarray | None = None
    gyr_in_sensor_rad_s: np.ndarray | None = None
    mag_in_sensor_au: np.ndarray | None = None
    global_from_sensor_quat_wxyz: np.ndarray | None = None
    orientation_source: str | None = None
    warnings: tuple[str, ...] = ()
    device_id_source: str = "file name"
    counter_wraps: bool = True
    rate_source: str | None = None
    timing: dict[str, float] = field(default_factory=dict)
    masked_rows: np.ndarray = field(default_factory=_no_rows)
    sample_time_fine_hz: float = 10_000.0
    placed: PlacedSignals | None = None

    @property
    def n_rows(self) -> int:
        """Number of rows read."""
        return int(self.counter.shape[0])

    @property
    def sample_time_fine(self) -> np.ndarray | None:
        """(N,) SampleTimeFine [ticks of ``sample_time_fine_hz``, 32-bit, wraps] or None when the column is absent."""
        return self.data.get("SampleTimeFine")


def without_masked_rows(rec: SensorRecord) -> SensorRecord:
    """The record without its masked rows (counter and signals), so that they become gaps like dropped packets.

    ``data`` (the columns as in the file) is kept whole; so are ``placed`` signals (their masked rows are NaN
    already). The same record when nothing is masked.
    """
    if rec.masked_rows.size == 0:
        return rec
    keep = np.ones(rec.n_rows, dtype=bool)
    keep[rec.masked_rows] = False
    if rec.placed is not None:
        return dataclasses.replace(rec, counter_raw=rec.counter_raw[keep], counter=rec.counter[keep])
    kept: dict[str, np.ndarray | None] = {}
    for name in SIGNALS:
        values = getattr(rec, name)
        kept[name] = values[keep] if values is not None else None
    return dataclasses.replace(
        rec,
        counter_raw=rec.counter_raw[keep],
        counter=rec.counter[keep],
        acc_in_sensor_mps2=kept["acc_in_sensor_mps2"],
        gyr_in_sensor_rad_s=kept["gyr_in_sensor_rad_s"],
        mag_in_sensor_au=kept["mag_in_sensor_au"],
        global_from_sensor_quat_wxyz=kept["global_from_sensor_quat_wxyz"],
    )
