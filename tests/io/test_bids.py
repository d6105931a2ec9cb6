"""Motion-BIDS: reading a recording (channels, units, tracked points, n/a, LATENCY), its errors (each naming the
file), and the derivative imupipe writes beside the OpenSim files, read back."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation
from xsens_fixture_paths import PAIR_PREFIX, one_line

from imupipe.errors import ImupipeError, InputFormatError
from imupipe.io.bids_read import MotionChannel, find_motion_tsv, read_bids_records, read_motion_tsv
from imupipe.io.bids_write import DERIVATIVE_FOLDER, tsv_block, write_motion_bids, write_results_derivative
from imupipe.io.opensense import read_orientations_sto
from imupipe.io.recording import read_recording, recording_files


def _recording(
    tmp_path: Path, n: int = 50, *, units=("m/s^2", "deg/s", "uT")
) -> tuple[Path, dict[str, np.ndarray]]:
    rng = np.random.default_rng(1)
    acc, gyr, mag = rng.normal(0, 3, (n, 3)), rng.normal(0, 1, (n, 3)), rng.normal(0, 40, (n, 3))
    quat = Rotation.random(n, random_state=2).as_quat(scalar_first=True)
    channels = []
    for kind, values, unit in (("ACCEL", acc, units[0]), ("GYRO", gyr, units[1]), ("MAGN", mag, units[2])):
        for j, c in enumerate("xyz"):
            channels.append((MotionChannel(f"t1_{kind}_{c}", kind, c, "LeftShank", unit), values[:, j]))
    for j, c in enumerate(("quat_w", "quat_x", "quat_y", "quat_z")):
        channels.append((MotionChannel(f"t1_{c}", "ORNT", c, "LeftShank", "n/a"), quat[:, j]))
    channels.append(
        (MotionChannel("t2_pos_x", "POS", "x", "Head", "m"), np.arange(n) * 0.1)
    )  # not an IMU stream
    motion = write_motion_bids(tmp_path, np.arange(n) / 60.0, channels, 60.0)
    return motion, {"acc": acc, "gyr": gyr, "mag": mag, "quat": quat}


def test_recording_reads_with_units_converted(tmp_path):
    motion, truth = _recording(tmp_path)
    (rec,) = read_bids_records(motion)
    assert rec.device_id == "LeftShank" and rec.device_id_source == "tracked point" and rec.rate_hz == 60.0
    np.testing.assert_allclose(rec.acc_in_sensor_mps2, truth["acc"], rtol=1e-15)
    np.testing.assert_allclose(rec.gyr_in_sensor_rad_s, np.radians(truth["gyr"]), rtol=1e-15)
    np.testing.assert_allclose(rec.mag_in_sensor_au, truth["mag"] / 100.0, rtol=1e-15)  # uT -> Gauss
    np.testing.assert_allclose(rec.global_from_sensor_quat_wxyz, truth["quat"], rtol=1e-15)
    assert find_motion_tsv(tmp_path) == motion
    trial = read_recording(tmp_path, sensors={"leftshank": "shank"})  # matched without case
    assert trial.sensor_of_segment("shank") == "LeftShank" and trial.rate_source == "sidecar"


def test_absent_samples_and_header_row(tmp_path):
    motion, _ = _recording(tmp_path)
    rows = motion.read_text().splitlines()
    cells = rows[10].split("\t")
    rows[10] = "\t".join([cells[0], *["n/a"] * 13, cells[-1]])  # LeftShank absent at sample 10
    names = [
        r.split("\t")[0]
        for r in motion.with_name(motion.name.replace("_motion.tsv", "_channels.tsv"))
        .read_text()
        .splitlines()[1:]
    ]
    motion.write_text(
        "\t".join(names) + "\n" + "\n".join(rows) + "\n"
    )  # a header row the standard does not have
    trial = read_recording(motion)
    s = trial.sensors["LeftShank"]
    assert trial.n_samples == 50 and s.valid.sum() == 49 and not s.valid[10]
    assert trial.reports[0].dropped_packets == 1


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda d: (d / "x_channels.tsv").unlink(), "needs its *_channels.tsv"),
        (lambda d: (d / "x_motion.json").write_text("{}"), "SamplingFrequency"),
        (lambda d: (d / "x_motion.json").write_text("{oops"), "not valid JSON"),
        (lambda d: (d / "x_channels.tsv").write_text("name\ttype\nA\tACCEL\n"), "no column 'component'"),
        (
            lambda d: (d / "x_motion.tsv").write_text("0\t1\t2\n0\t1\n"),
            "line 2: 2 TAB-separated fields, expected 3",
        ),
        (lambda d: (d / "x_motion.tsv").write_text("0\t1\tabc\n"), "line 1, channel a_z: 'abc'"),
        (
            lambda d: (d / "x_channels.tsv").write_text(
                "name\tcomponent\ttype\ttracked_point\tunits\na_x\tx\tACCEL\tP\tm/s^2\na_y\ty\tACCEL\tP\tm/s^2\nb\tz\tPOS\tP\tm\n"
            ),
            "lack component(s) z",
        ),
        (
            lambda d: (d / "x_channels.tsv").write_text(
                "name\tcomponent\ttype\ttracked_point\tunits\na_x\tx\tACCEL\tP\tfurlong\na_y\ty\tACCEL\tP\tm/s^2\na_z\tz\tACCEL\tP\tm/s^2\n"
            ),
            "ACCEL units 'furlong'",
        ),
    ],
)
def test_errors_name_the_file(tmp_path, edit, expected):
    (tmp_path / "x_channels.tsv").write_text(
        "name\tcomponent\ttype\ttracked_point\tunits\na_x\tx\tACCEL\tP\tm/s^2\na_y\ty\tACCEL\tP\tm/s^2\na_z\tz\tACCEL\tP\tm/s^2\n"
    )
    (tmp_path / "x_motion.json").write_text(json.dumps({"SamplingFrequency": 100}))
    (tmp_path / "x_motion.tsv").write_text("0\t1\t9.8\n0\t1\t9.8\n")
    assert len(read_bids_records(tmp_path / "x_motion.tsv")) == 1
    edit(tmp_path)
    with pytest.raises(InputFormatError) as info:
        read_bids_records(tmp_path / "x_motion.tsv")
    message = str(info.value)
    assert one_line(message) and expected in message and str(tmp_path) in message


def test_a_folder_with_two_recordings_is_refused(tmp_path):
    _recording(tmp_path / "a")
    _recording(tmp_path / "b")
    with pytest.raises(InputFormatError, match="2 Motion-BIDS recordings"):
        find_motion_tsv(tmp_path)


def test_results_derivative_reads_back(tmp_path):
    n = 200
    t = np.arange(n) / 100.0
    quats = {"shank_imu": Rotation.random(n, random_state=3).as_quat(scalar_first=True)}
    quats["shank_imu"][5] = np.nan  # no orientation at one sample
    joints = {"knee": np.linspace(-1.7, 0.0, n)}
    segments = {"thigh": np.linspace(-1.4, 0.1, n)}
    written = write_results_derivative(tmp_path / DERIVATIVE_FOLDER, t, quats, joints, segments, 100.0)
    assert all(p.is_file() for p in written)
    rec = read_motion_tsv(written[1])
    np.testing.assert_allclose(rec.column("shank_imu_quat_w"), quats["shank_imu"][:, 0], atol=1e-11)
    assert np.isnan(rec.column("shank_imu_quat_x")[5])
    np.testing.assert_allclose(np.radians(rec.column("knee_angle")), joints["knee"], atol=1e-9)
    np.testing.assert_allclose(np.radians(rec.column("thigh_angle")), segments["thigh"], atol=1e-9)
    kinds = {c.name: (c.type, c.component, c.units) for c in rec.channels}
    assert kinds["knee_angle"] == ("JNTANG", "y", "deg") and kinds["latency"] == ("LATENCY", "n/a", "s")
    description = json.loads(written[0].read_text())
    assert description["DatasetType"] == "derivative" and description["BIDSVersion"] == "1.9.0"
    with pytest.raises(ImupipeError, match="letters and digits"):
        write_motion_bids(tmp_path, t, [], 100.0, subject="0-1")


def test_pipeline_writes_the_derivative_beside_the_opensim_files(run_dir: Path):
    """The demo run's motion_bids/ holds the fused orientations of orientations.sto and the angles of angles.csv."""
    motion = find_motion_tsv(run_dir / DERIVATIVE_FOLDER)
    rec = read_motion_tsv(motion)
    sto = read_orientations_sto(run_dir / "orientations.sto")
    angles = pd.read_csv(run_dir / "angles.csv")
    assert rec.sampling_frequency_hz == sto.rate_hz and rec.data.shape[0] == len(angles)
    for name, q in sto.quats_wxyz_by_name.items():
        rows = np.isin(np.round(rec.column("latency"), 6), np.round(sto.time_s, 6))
        got = np.column_stack(
            [rec.column(f"{name}_{c}")[rows] for c in ("quat_w", "quat_x", "quat_y", "quat_z")]
        )
        np.testing.assert_allclose(got, q, atol=2e-10)
    for joint in ("ankle", "knee", "hip", "shoulder"):
        np.testing.assert_allclose(np.radians(rec.column(f"{joint}_angle")), angles[joint], atol=2e-9)


def test_recording_files_include_the_sidecars_and_a_prefix_trial(tmp_path):
    """The cache key and the provenance hash what the reader reads: a Motion-BIDS recording with its two sidecars,
    the exports a prefix path stands for (a prefix path used to hash nothing)."""
    motion, _ = _recording(tmp_path)
    stem = motion.name[: -len("_motion.tsv")]
    assert recording_files(motion) == [
        motion,
        motion.with_name(f"{stem}_channels.tsv"),
        motion.with_name(f"{stem}_motion.json"),
    ]
    exports = recording_files(PAIR_PREFIX)
    assert [p.name[-12:] for p in exports] == ["00B421AF.txt", "00B4227B.txt"]


def test_orientation_channels_that_are_mostly_not_rotations_are_refused(tmp_path):
    motion, _ = _recording(tmp_path)
    sidecar = motion.with_name(motion.name.replace("_motion.tsv", "_channels.tsv"))
    names = [r.split("\t")[0] for r in sidecar.read_text().splitlines()[1:]]
    w = names.index("t1_quat_w")
    rows = [r.split("\t") for r in motion.read_text().splitlines()]
    for cells in rows:
        cells[w] = "3.0"  # norm >= 2: not a rotation, on every row
    motion.write_text("".join("\t".join(cells) + "\n" for cells in rows))
    with pytest.raises(InputFormatError) as err:
        read_bids_records(motion)
    msg = str(err.value)
    assert one_line(msg) and "ORNT quat_w..z is not a unit quaternion (50 of 50 rows)" in msg
    assert msg.startswith(f"{motion}: line 1: tracked point LeftShank")


_FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64) | st.sampled_from([0.0, -0.0, 1e-5, 1e16])


@given(
    st.integers(1, 6).flatmap(
        lambda k: st.lists(st.lists(_FLOATS, min_size=k, max_size=k), min_size=1, max_size=40)
    ),
    st.sampled_from(["%.12g", "%.17g", "%.3f"]),
)
def test_the_tsv_block_is_what_pandas_writes(rows: list[list[float]], float_format: str) -> None:
    """The motion.tsv writer's formatting against pandas' to_csv, the writer it replaced (issue 15: ~4x faster)."""
    table = np.array(rows, dtype=float)
    columns = [table[:, j] for j in range(table.shape[1])]
    buf = io.StringIO()
    pd.DataFrame({f"c{j}": c for j, c in enumerate(columns)}).to_csv(
        buf, sep="\t", header=False, index=False, na_rep="n/a", float_format=float_format, lineterminator="\n"
    )
    assert tsv_block(columns, float_format, "n/a") == buf.getvalue()
