"""Records whose signals are on the counter axis (``placed=True``, what ``read_recording`` asks the table and
Motion-BIDS readers for) synchronise to the same trial, bit for bit, as the records of the rows: random tables and
recordings with dropped samples, sensors that start late or end early, impossible values, a quaternion that is not
a rotation, a time gap (no placed form) and short gaps interpolated. Also: the blocks carved from one buffer, a
table read after a preamble (the file opened at the data block) and ``MotionRecording.data``."""

from __future__ import annotations

import dataclasses
import io
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from imupipe.errors import ImupipeError
from imupipe.io.bids_read import MotionChannel, read_bids_records, read_motion_tsv
from imupipe.io.bids_write import write_motion_bids
from imupipe.io.record import PlacedSignals, SensorRecord, signal_blocks
from imupipe.io.recording import read_recording
from imupipe.io.streams import SyncedTrial
from imupipe.io.table import read_table
from imupipe.io.table_layout import TableLayout, TableSensor
from imupipe.io.trial import synchronise

PROPERTY = settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
RATE_HZ = 50.0
#: The refusals the random cases can draw: orientation columns mostly not rotations; a sensor whose only
#: samples a time gap removed (table); every row of every tracked point n/a (Motion-BIDS).
REFUSALS = ("not a unit quaternion", "every row of its columns", "every row of every tracked point")


def _same(a: object, b: object, where: str = "trial") -> None:
    """Equal field by field; arrays equal bit for bit (dtype, shape and bytes: NaN where NaN, its sign too)."""
    if isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape, where
        assert np.ascontiguousarray(a).tobytes() == np.ascontiguousarray(b).tobytes(), where
    elif dataclasses.is_dataclass(a) and not isinstance(a, type):
        for f in dataclasses.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, dict):
        assert isinstance(b, dict) and list(a) == list(b), where
        for k in a:
            _same(a[k], b[k], f"{where}[{k}]")
    elif isinstance(a, list | tuple):
        assert isinstance(b, list | tuple) and len(a) == len(b), where
        for k, (x, y) in enumerate(zip(a, b, strict=True)):
            _same(x, y, f"{where}[{k}]")
    else:
        assert a == b, (where, a, b)


def _random_sensors(draw, n: int, k: int) -> dict[str, np.ndarray]:
    """k sensors' (n, 13) values (acc, gyr, mag, quat), NaN rows where a sample is absent, some impossible."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    out = {}
    for s in range(k):
        quat = rng.normal(size=(n, 4))
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        values = np.hstack(
            [rng.normal(0, 3, (n, 3)), rng.normal(0, 1, (n, 3)), rng.normal(0, 0.5, (n, 3)), quat]
        )
        absent = rng.random(n) < draw(st.sampled_from([0.0, 0.05, 0.3]))
        late, early = draw(st.integers(0, n // 4)), draw(st.integers(0, n // 4))
        absent[:late] = True
        absent[n - early :] = True
        if absent.all():
            absent[n // 2] = False
        values[absent] = np.nan
        for _ in range(draw(st.integers(0, 2))):  # an impossible value: masked, counted, named
            row, col = int(rng.integers(n)), int(rng.integers(9))
            values[row, col] = draw(st.sampled_from([1e300, np.inf, -np.inf]))
        if draw(st.booleans()):  # one orientation that is not a rotation
            values[int(rng.integers(n)), 9] = 3.0
        if draw(st.booleans()):  # a sample with one channel missing only: present, its NaN kept
            values[int(rng.integers(n)), int(rng.integers(13))] = np.nan
        out[f"s{s}"] = values
    return out


STREAMS = (("acc", "a", 0, 3), ("gyr", "g", 3, 3), ("mag", "m", 6, 3), ("quat_wxyz", "q", 9, 4))


@st.composite
def tables(draw):
    n = draw(st.integers(6, 80))  # a time gap of up to 3 rows leaves 3 to measure the rate on
    sensors = _random_sensors(draw, n, draw(st.integers(1, 3)))
    t = np.arange(n) / RATE_HZ + draw(st.sampled_from([0.0, 12.5]))
    if draw(st.booleans()):  # rows missing from the file altogether (a time gap): no placed form for anyone
        cut = draw(st.integers(1, n - 2))
        keep = np.ones(n, dtype=bool)
        keep[cut : cut + draw(st.integers(1, 3))] = False
        t, sensors = t[keep], {k: v[keep] for k, v in sensors.items()}
    return t, sensors, draw(st.sampled_from([0, 2])), draw(st.sampled_from([(1, 1, 1), (1, -1, 1)]))


def _write_table(path: Path, t: np.ndarray, sensors: dict[str, np.ndarray], sign) -> TableLayout:
    cols: dict[str, np.ndarray] = {"time": t}
    layout_sensors = []
    for name, values in sensors.items():
        names: dict[str, tuple[str, ...]] = {}
        for stream, tag, start, width in STREAMS:
            names[stream] = tuple(f"{name}_{tag}{j}" for j in range(width))
            cols.update({c: values[:, start + j] for j, c in enumerate(names[stream])})
        layout_sensors.append(TableSensor(name, gyr_sign=sign, **names))
    pd.DataFrame(cols).to_csv(path, index=False, float_format="%.17g", na_rep="")
    return TableLayout(sensors=tuple(layout_sensors), delimiter=",", gyr_unit="deg/s", acc_unit="g")


def _trial(records: list[SensorRecord], max_interp_gap: int) -> SyncedTrial:
    return synchronise(records, max_interp_gap=max_interp_gap)


def _same_trial(rows: list[SensorRecord], placed: list[SensorRecord], max_interp_gap: int) -> None:
    """The two synchronise to the same trial, or are refused with the same message (no common span...)."""
    a, b = _outcome(_trial, rows, max_interp_gap), _outcome(_trial, placed, max_interp_gap)
    assert a[0] == b[0], (a, b)
    _same(a[1], b[1])


def _outcome(read, *args, **kwargs) -> tuple[str, object]:
    """``("ok", result)``, or ``("error", message)`` for a refused file (both forms must refuse alike)."""
    try:
        return "ok", read(*args, **kwargs)
    except ImupipeError as err:
        return "error", str(err)


@PROPERTY
@given(case=tables())
def test_placed_table_records_give_the_trial_of_the_rows(case):
    t, sensors, gap, sign = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "t.csv"
        layout = _write_table(path, t, sensors, sign)
        (kind, rows), (placed_kind, placed) = (
            _outcome(read_table, path, layout),
            _outcome(read_table, path, layout, placed=True),
        )
        assert kind == placed_kind and (kind == "ok" or rows == placed), (rows, placed)
        if kind == "error":
            assert any(why in str(rows) for why in REFUSALS), rows
            return
        no_time_gap = np.allclose(np.diff(t), 1.0 / RATE_HZ)
        for r, p in zip(rows, placed, strict=True):
            assert r.placed is None and (p.placed is not None or not no_time_gap)
            if p.placed is not None:  # on the axis from the first to the last sample
                span = int(p.counter[-1] - p.counter[0]) + 1
                assert p.placed.first_counter == p.counter[0] and p.placed.nbytes == span * 13 * 8
                assert p.gyr_in_sensor_rad_s is None
            else:
                _same(r, p)
            _same(r.masked_rows, p.masked_rows)
            assert r.warnings == p.warnings
        _same_trial(rows, placed, gap)
        _same(_outcome(read_recording, path, table=layout, max_interp_gap=gap), _outcome(_trial, rows, gap))


@st.composite
def recordings(draw):
    n = draw(st.integers(3, 80))
    return n, _random_sensors(draw, n, draw(st.integers(1, 3))), draw(st.sampled_from([0, 2]))


#: Motion-BIDS channel type, components and units of the columns of :func:`_random_sensors` (scaled units).
BIDS_STREAMS = (("ACCEL", "xyz", "g", 0), ("GYRO", "xyz", "deg/s", 3), ("MAGN", "xyz", "uT", 6))


def _bids_channels(sensors: dict[str, np.ndarray]) -> list[tuple[MotionChannel, np.ndarray]]:
    out = []
    for point, v in sensors.items():
        for kind, comps, units, start in BIDS_STREAMS:
            out += [
                (MotionChannel(f"{point}_{kind}_{c}", kind, c, point, units), v[:, start + j])
                for j, c in enumerate(comps)
            ]
        out += [
            (MotionChannel(f"{point}_q{c}", "ORNT", f"quat_{c}", point, "n/a"), v[:, 9 + j])
            for j, c in enumerate("wxyz")
        ]
    return out


@PROPERTY
@given(case=recordings())
def test_placed_motion_bids_records_give_the_trial_of_the_rows(case):
    n, sensors, gap = case
    channels = _bids_channels(sensors)
    with tempfile.TemporaryDirectory() as tmp:
        motion = write_motion_bids(Path(tmp) / "bids", np.arange(n) / RATE_HZ, channels, RATE_HZ)
        (kind, rows), (placed_kind, placed) = (
            _outcome(read_bids_records, motion),
            _outcome(read_bids_records, motion, placed=True),
        )
        assert kind == placed_kind and (kind == "ok" or rows == placed), (rows, placed)
        if kind == "error":
            assert any(why in str(rows) for why in REFUSALS), rows
            return
        assert [r.device_id for r in rows] == [p.device_id for p in placed]
        for r, p in zip(rows, placed, strict=True):
            assert r.placed is None and p.placed is not None  # a LATENCY of one sample per row: consecutive
            assert p.acc_in_sensor_mps2 is None and p.global_from_sensor_quat_wxyz is None
            _same(r.masked_rows, p.masked_rows)
            _same(r.counter, p.counter)
            assert r.warnings == p.warnings
        _same_trial(rows, placed, gap)


def test_placed_signals_are_the_rows_on_the_counter_axis(tmp_path):
    """The placed form of a sensor that starts late, drops a sample and has one impossible row: row i is counter
    first_counter + i, the rows' values where the file has the sample, NaN elsewhere; masked rows are the rows'
    indices."""
    n = 12
    values = np.tile(np.r_[0.1 * np.arange(1, 10), 1.0, 0.0, 0.0, 0.0], (n, 1))
    values[:3] = np.nan  # starts at row 3
    values[6] = np.nan  # drops row 6
    values[8, 4] = 1e300  # impossible: masked
    path = tmp_path / "t.csv"
    layout = _write_table(path, np.arange(n) / RATE_HZ, {"s0": values}, (1, 1, 1))
    (rows,) = read_table(path, layout)
    (placed,) = read_table(path, layout, placed=True)
    p = placed.placed
    assert isinstance(p, PlacedSignals) and p.first_counter == 3 and p.gyr_in_sensor_rad_s.shape == (9, 3)
    assert rows.counter.tolist() == placed.counter.tolist() == [3, 4, 5, 7, 8, 9, 10, 11]
    assert rows.masked_rows.tolist() == placed.masked_rows.tolist() == [4]  # row 8 is the 5th row read
    assert p.nbytes == 9 * 13 * 8
    for name in (
        "acc_in_sensor_mps2",
        "gyr_in_sensor_rad_s",
        "mag_in_sensor_au",
        "global_from_sensor_quat_wxyz",
    ):
        on_axis, per_row = getattr(p, name), getattr(rows, name)
        np.testing.assert_array_equal(on_axis[rows.counter - 3], per_row)
        assert np.isnan(on_axis[6 - 3]).all() and np.isnan(on_axis[8 - 3]).all()
    np.testing.assert_allclose(p.gyr_in_sensor_rad_s[0], np.radians([0.4, 0.5, 0.6]), rtol=1e-15)


def test_signal_blocks_are_disjoint_contiguous_views_of_one_buffer():
    a, b, c = signal_blocks(5, [3, 4, 1])
    assert [x.shape for x in (a, b, c)] == [(5, 3), (5, 4), (5, 1)]
    assert all(x.flags["C_CONTIGUOUS"] for x in (a, b, c)) and a.base is b.base is c.base
    a[:], b[:], c[:] = 1.0, 2.0, 3.0
    assert (a == 1.0).all() and (b == 2.0).all() and (c == 3.0).all()
    assert signal_blocks(0, [3])[0].shape == (0, 3)


def test_a_large_buffer_starts_on_a_huge_page():
    """From 4 MiB on (numpy's huge-page threshold) the buffer starts on a 2 MiB boundary, its blocks in order and
    disjoint; the padding is only address space."""
    n = 60_000
    blocks = signal_blocks(n, [3, 3, 3, 4])
    assert blocks[0].ctypes.data % (2 << 20) == 0
    for a, b in zip(blocks, blocks[1:], strict=False):
        assert b.ctypes.data == a.ctypes.data + a.nbytes
    for k, block in enumerate(blocks):
        block[:] = k
    assert [float(b.min()) for b in blocks] == [float(b.max()) for b in blocks] == [0.0, 1.0, 2.0, 3.0]
    small = signal_blocks(100, [3])[0]
    assert small.shape == (100, 3) and small.base.nbytes == 100 * 3 * 8


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_table_after_a_preamble_reads_every_row_once(tmp_path, newline):
    """The file is opened at its data block (not parsed with skiprows): the first and last rows are read once,
    as pandas reads the same lines from memory."""
    rows = [f"{k / RATE_HZ:.2f};{k}.5;{-k}.25;{2 * k}".replace(".", ",") for k in range(7)]
    text = newline.join(["Vendor export v2", "", "units: deg/s", "time;gx;gy;gz", *rows]) + newline
    path = tmp_path / "pre.csv"
    path.write_bytes(text.encode())
    layout = TableLayout(
        sensors=(TableSensor("u", gyr=("gx", "gy", "gz")),), delimiter=";", decimal=",", skip_rows=3
    )
    (rec,) = read_table(path, layout)
    expected = pd.read_csv(io.StringIO(newline.join(rows)), sep=";", decimal=",", header=None).to_numpy()[
        :, 1:
    ]
    np.testing.assert_array_equal(rec.gyr_in_sensor_rad_s, expected)
    assert rec.gyr_in_sensor_rad_s[-1].tolist() == [6.5, -6.25, 12.0]
    assert rec.counter.tolist() == list(range(7))


def test_motion_recording_data_is_its_columns(tmp_path):
    values = np.tile(np.r_[np.arange(9.0), 1.0, 0.0, 0.0, 0.0], (4, 1))
    values[2] = np.nan
    motion = write_motion_bids(
        tmp_path / "b", np.arange(4) / RATE_HZ, _bids_channels({"shank": values}), RATE_HZ
    )
    rec = read_motion_tsv(motion)
    assert rec.n_rows == 4 and rec.data.shape == (4, len(rec.channels))
    np.testing.assert_array_equal(rec.data, np.column_stack(rec.values))
    for j, ch in enumerate(rec.channels):
        np.testing.assert_array_equal(rec.column(ch.name), rec.data[:, j])
