"""Config sections of the sensing stages: ``[input]``, ``[fusion]``, ``[calibration]``.

``[fusion]`` and ``[calibration]`` mirror the library's parameter classes field for field
(:class:`imupipe.fusion.params.FusionParams`, :class:`imupipe.kinematics.params.AnglesParams`, whose defaults
``[calibration]`` reads); a test checks that names and defaults agree.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field

from imupipe.config._base import Segment, _Section
from imupipe.fusion.params import FusionParams
from imupipe.io.table_layout import (
    ACC_UNITS,
    DEFAULT_LAYOUT,
    DEFAULT_SENSOR,
    GYR_UNITS,
    MAG_UNITS,
    TIME_UNITS,
)
from imupipe.kinematics.params import AnglesParams

_FUSION = FusionParams()

_SIGN = (
    "[-] Per-axis sign (+1 or -1) applied to the {what} columns, e.g. [1, -1, 1] for a left-handed y axis."
)


class TableSensorConfig(_Section):
    """One sensor's columns in a column-mapped table (`[input.table.sensors.<name>]`); `<name>` is what
    `[input.sensors]` maps to a segment."""

    file: str = Field(
        default=DEFAULT_SENSOR.file,
        description="[-] The sensor's own file, relative to `input.path` (a folder). Empty: `input.path` is the one "
        "table holding every sensor.",
        examples=["shank.csv"],
    )
    acc: list[str] = Field(
        default_factory=lambda: list(DEFAULT_SENSOR.acc),
        description="[-] Accelerometer columns x, y, z (specific force, sensor frame; unit `input.table.acc_unit`). "
        "Empty: no accelerometer.",
        examples=[["Ax1", "Ay1", "Az1"]],
    )
    gyr: list[str] = Field(
        default_factory=lambda: list(DEFAULT_SENSOR.gyr),
        description="[-] Gyroscope columns x, y, z (angular rate, sensor frame; unit `input.table.gyr_unit`). "
        "Empty: no gyroscope.",
        examples=[["Gx1", "Gy1", "Gz1"]],
    )
    mag: list[str] = Field(
        default_factory=lambda: list(DEFAULT_SENSOR.mag),
        description="[-] Magnetometer columns x, y, z (unit `input.table.mag_unit`). Empty: no magnetometer.",
        examples=[["Mx1", "My1", "Mz1"]],
    )
    quat_wxyz: list[str] = Field(
        default_factory=lambda: list(DEFAULT_SENSOR.quat_wxyz),
        description="[-] On-board orientation columns w, x, y, z (sensor -> global, unit quaternion). Empty: none.",
        examples=[["q0", "q1", "q2", "q3"]],
    )
    acc_sign: tuple[float, float, float] = Field(
        default=DEFAULT_SENSOR.acc_sign, description=_SIGN.format(what="accelerometer"), examples=[[1, 1, 1]]
    )
    gyr_sign: tuple[float, float, float] = Field(
        default=DEFAULT_SENSOR.gyr_sign, description=_SIGN.format(what="gyroscope"), examples=[[1, -1, 1]]
    )
    mag_sign: tuple[float, float, float] = Field(
        default=DEFAULT_SENSOR.mag_sign, description=_SIGN.format(what="magnetometer"), examples=[[1, 1, 1]]
    )


class TableConfig(_Section):
    """How to read a column-mapped table (`input.format = "table"`): columns, units, delimiter, decimal mark.

    Defaults are those of :class:`imupipe.io.table_layout.TableLayout`.
    """

    sensors: dict[str, TableSensorConfig] = Field(
        default_factory=dict,
        description='[-] Sensor name -> its columns. Empty: not a table (required with `format = "table"`).',
        examples=[{"imu1": {"acc": ["Ax1", "Ay1", "Az1"], "gyr": ["Gx1", "Gy1", "Gz1"]}}],
    )
    time_column: str = Field(
        default=DEFAULT_LAYOUT.time_column,
        description="[-] Column of the sample instants (unit `time_unit`); the rate is measured on it (with its "
        "jitter, in the ingest summary) unless `input.rate_hz` is given. Empty: use `counter_column`.",
        examples=["time"],
    )
    time_unit: Literal[tuple(TIME_UNITS)] = Field(  # type: ignore[valid-type]
        default=DEFAULT_LAYOUT.time_unit,
        description="[-] Unit of `time_column`: s, ms or us.",
        examples=["s"],
    )
    counter_column: str = Field(
        default=DEFAULT_LAYOUT.counter_column,
        description="[-] Integer sample-counter column, used when `time_column` is empty (then `input.rate_hz` is "
        "required). Empty: none.",
        examples=["PacketCounter"],
    )
    delimiter: str = Field(
        default=DEFAULT_LAYOUT.delimiter,
        max_length=1,
        description="[-] Field separator, one character (\"\\t\" for TAB). Empty: the first of TAB, ';', ',', "
        "space found on the column-names line.",
        examples=[","],
    )
    decimal: Literal[".", ","] = Field(
        default=DEFAULT_LAYOUT.decimal,  # type: ignore[arg-type]
        description="[-] Decimal mark: '.' or ','.",
        examples=["."],
    )
    skip_rows: int = Field(
        default=DEFAULT_LAYOUT.skip_rows,
        ge=0,
        description="[lines] Lines before the column names (a vendor's preamble); 0: the names come first.",
        examples=[7],
    )
    acc_unit: Literal[tuple(ACC_UNITS)] = Field(  # type: ignore[valid-type]
        default=DEFAULT_LAYOUT.acc_unit, description="[-] Accelerometer unit: m/s^2 or g.", examples=["g"]
    )
    gyr_unit: Literal[tuple(GYR_UNITS)] = Field(  # type: ignore[valid-type]
        default=DEFAULT_LAYOUT.gyr_unit, description="[-] Gyroscope unit: rad/s or deg/s.", examples=["deg/s"]
    )
    mag_unit: Literal[tuple(MAG_UNITS)] = Field(  # type: ignore[valid-type]
        default=DEFAULT_LAYOUT.mag_unit,
        description="[-] Magnetometer unit: a.u. (kept as is), gauss, or uT (stored in Gauss); the fusion uses "
        "only the field's direction and its norm relative to the start.",
        examples=["uT"],
    )


class InputConfig(_Section):
    """The recording: which files, at which rate, which sensor on which segment."""

    format: Literal["auto", "xsens", "table", "bids"] = Field(
        default="auto",
        description="[-] `xsens`: MT Manager / Movella DOT exports (one file per sensor); `table`: a column-mapped "
        "table of any vendor (`[input.table]`); `bids`: a Motion-BIDS `*_motion.tsv` with its `*_channels.tsv` and "
        "`*_motion.json`; `auto`: `bids` for a `*_motion.tsv` (or a folder holding one), `table` when "
        "`[input.table.sensors]` is given, else `xsens`.",
        examples=["table"],
    )
    path: str | list[str] = Field(
        default="",
        description="[-] A folder of MT Manager exports (one per sensor), a list of export files, a table (or the "
        "folder of its files), or a Motion-BIDS `*_motion.tsv`; relative to the config file. Required by `run` "
        "(empty means not set).",
        examples=["../datasets/demo/trial"],
    )
    rate_hz: float | None = Field(
        default=None,
        gt=0,
        description="[Hz] Sample rate, used only when the files do not state it (header or SampleTimeFine). "
        "None: the files must state it.",
        examples=[100.0],
    )
    sensors: dict[str, Segment] = Field(
        default_factory=dict,
        description="[-] Sensor -> segment (shank, thigh, trunk, arm), one sensor per segment. The sensor is the "
        "device ID (else the file stem of an export without one), a table's sensor name or a Motion-BIDS "
        "tracked_point. Empty: use `mapping_xml`, or keep every sensor unmapped.",
        examples=[{"00B4A1C2": "shank"}],
    )
    mapping_xml: str | None = Field(
        default=None,
        description="[-] OpenSense `myIMUMappings.xml` giving device ID -> model frame, for sensors not in "
        "`sensors`; frames of the modelled bodies on `side` become segments (tibia -> shank, femur -> thigh, "
        "torso -> trunk, humerus -> arm); relative to the config file. None: not used.",
        examples=["myIMUMappings.xml"],
    )
    side: Literal["right", "left"] = Field(
        default="right",
        description="[-] Body side whose `mapping_xml` sensors (tibia_r_imu or tibia_l_imu...) stand for the "
        "segments.",
        examples=["right"],
    )
    max_interp_gap: int = Field(
        default=0,
        ge=0,
        description="[samples] Longest gap of dropped packets filled by linear interpolation; 0: never interpolate, "
        "gaps stay NaN with a mask.",
        examples=[3],
    )
    table: TableConfig = Field(
        default_factory=TableConfig,
        description='[-] Columns, units and layout of a column-mapped table (`format = "table"`).',
        examples=[{"time_column": "time", "gyr_unit": "deg/s"}],
    )


class FusionConfig(_Section):
    """Orientation per sensor: error-state Kalman filter with gyro bias, plus an RTS smoother (or, in `onboard`
    mode, the file's own orientation).

    Field names, units and defaults mirror :class:`imupipe.fusion.params.FusionParams` (Xsens MTw Awinda).
    """

    mode: Literal["9axis", "6axis", "onboard"] = Field(
        default=_FUSION.mode,
        description="[-] `9axis` uses the magnetometer for heading; `6axis` ignores it (heading from the gyro); "
        "`onboard` runs no filter and takes each file's own (XKF3hm) orientation, for exports without a "
        "gyroscope (needs Quat, Mat or Roll/Pitch/Yaw columns).",
        examples=["9axis"],
    )
    onboard_attitude_std_rad: float = Field(
        default=_FUSION.onboard_attitude_std_rad,
        gt=0,
        description="[rad] `onboard` mode: tilt std given to the on-board orientation (the heading gets "
        "`mag_heading_std_rad`); MTw dynamic roll/pitch accuracy 0.75 deg RMS.",
        examples=[0.013],
    )
    gyro_noise_density_rad_s_rthz: float = Field(
        default=_FUSION.gyro_noise_density_rad_s_rthz,
        gt=0,
        description="[rad/s/sqrt(Hz)] Gyroscope white-noise density; MTw 0.01 deg/s/sqrt(Hz).",
        examples=[1.745e-4],
    )
    gyro_scale_std: float = Field(
        default=_FUSION.gyro_scale_std,
        ge=0,
        description="[-] Relative error of the measured rate (scale factor, misalignment); adds "
        "(value |omega| dt)^2 per step; 0 disables.",
        examples=[0.003],
    )
    gap_rate_std_rad_s: float = Field(
        default=_FUSION.gap_rate_std_rad_s,
        ge=0,
        description="[rad/s] Std of the rate assumed across a gap of dropped packets; 0: trust the "
        "interpolated rate fully.",
        examples=[0.1],
    )
    gyro_bias_random_walk_rad_s2_rthz: float = Field(
        default=_FUSION.gyro_bias_random_walk_rad_s2_rthz,
        gt=0,
        description="[rad/s^2/sqrt(Hz)] Gyro-bias random walk.",
        examples=[2e-5],
    )
    acc_noise_density_mps2_rthz: float = Field(
        default=_FUSION.acc_noise_density_mps2_rthz,
        gt=0,
        description="[m/s^2/sqrt(Hz)] Accelerometer white-noise density; MTw 200 ug/sqrt(Hz).",
        examples=[1.96e-3],
    )
    acc_motion_std_mps2: float = Field(
        default=_FUSION.acc_motion_std_mps2,
        ge=0,
        description="[m/s^2] Std of body (non-gravitational) acceleration during slow motion; "
        "0: the accelerometer sees gravity only.",
        examples=[0.5],
    )
    acc_adaptive_gain: float = Field(
        default=_FUSION.acc_adaptive_gain,
        ge=0,
        description="[-] Body-acceleration variance per unit of the moving mean of (|a| - g)^2 over "
        "`acc_motion_window_s`, weighed as a disturbance of correlation time `acc_motion_correlation_s`; "
        "0: disabled.",
        examples=[1.0],
    )
    acc_motion_window_s: float = Field(
        default=_FUSION.acc_motion_window_s,
        gt=0,
        description="[s] Centred window of the moving means of (|a| - g)^2 and |a| - g (the accelerometer's "
        "weight and gate), about a movement's duration.",
        examples=[2.0],
    )
    acc_motion_correlation_s: float = Field(
        default=_FUSION.acc_motion_correlation_s,
        ge=0,
        description="[s] Correlation time of the body's acceleration: a sample in a movement counts about "
        "2 tau / dt times less than a white one; 0: white (every sample independent).",
        examples=[0.1],
    )
    acc_gate_mps2: float = Field(
        default=_FUSION.acc_gate_mps2,
        gt=0,
        description="[m/s^2] Accelerometer samples where the moving mean of |a| - g over "
        "`acc_motion_window_s` is off by more than this are not used (a wrong scale or unit).",
        examples=[1.0],
    )
    mag_heading_std_rad: float = Field(
        default=_FUSION.mag_heading_std_rad,
        gt=0,
        description="[rad] Std of the magnetometer heading.",
        examples=[0.035],
    )
    mag_correlation_s: float = Field(
        default=_FUSION.mag_correlation_s,
        ge=0,
        description="[s] Correlation time of the heading error (a magnetic disturbance persists near its "
        "source): the heading update counts about 2 tau / dt times less than white noise; 0: white.",
        examples=[0.5],
    )
    mag_norm_gate: float = Field(
        default=_FUSION.mag_norm_gate,
        gt=0,
        description="[-] Skip magnetometer samples whose norm differs from the static-start norm by "
        "more than this fraction.",
        examples=[0.05],
    )
    mag_dip_gate_rad: float = Field(
        default=_FUSION.mag_dip_gate_rad,
        gt=0,
        description="[rad] Skip magnetometer samples whose dip differs from the static-start dip by more.",
        examples=[0.087],
    )
    static_window_s: float = Field(
        default=_FUSION.static_window_s,
        gt=0,
        description="[s] Length of the static start used to initialise tilt, heading and bias.",
        examples=[1.0],
    )
    static_max_rate_rad_s: float = Field(
        default=_FUSION.static_max_rate_rad_s,
        ge=0,
        description="[rad/s] The start counts as static below this mean gyro norm; 0: never "
        "static (bias starts at 0).",
        examples=[0.052],
    )
    bias_init_std_rad_s: float = Field(
        default=_FUSION.bias_init_std_rad_s,
        gt=0,
        description="[rad/s] Initial gyro-bias std.",
        examples=[0.0087],
    )
    heading_init_std_rad: float = Field(
        default=_FUSION.heading_init_std_rad, gt=0, description="[rad] Initial heading std.", examples=[0.087]
    )
    tilt_init_std_rad: float = Field(
        default=_FUSION.tilt_init_std_rad, gt=0, description="[rad] Initial tilt std.", examples=[0.017]
    )
    smoother: bool = Field(
        default=_FUSION.smoother,
        description="[-] Run the backward (RTS) pass: every sample uses past and future.",
        examples=[True],
    )


_A = AnglesParams()


def _a(name: str, text: str, example: Any, **bounds: Any) -> Any:
    """A ``[calibration]`` field whose default is :class:`AnglesParams`'s (one default, never copied)."""
    return Field(default=getattr(_A, name), description=text, examples=[example], **bounds)


class AnglesConfig(_Section):
    """Static pose, sensor-to-segment calibration and the angle smoother (section `calibration`, stage `angles`).

    Field names, units and defaults are those of :class:`imupipe.kinematics.params.AnglesParams` (defaults read
    from it, never copied).
    """

    static_window_s: tuple[float, float] | None = _a(
        "static_window_s", "[s] [start, end] of the standing-still window. None: detect it.", [0.0, 2.0]
    )
    static_min_duration_s: float = _a(
        "static_min_duration_s", "[s] Shortest still run accepted as the static pose.", 1.0, gt=0
    )
    static_search_s: float = _a(
        "static_search_s",
        "[s] The first still run must start within this time of the first sample (when it is seated, "
        "the first standing still run after it is taken, wherever it starts).",
        15.0,
        gt=0,
    )
    static_min_rise_m: float = _a(
        "static_min_rise_m",
        "[m] Height change of the sensors across a movement that tells seated from standing (still runs, "
        "and the thigh's turns of a trial without a standing rest), from the accelerometers.",
        0.1,
        gt=0,
    )
    static_gyro_max_rad_s: float = _a(
        "static_gyro_max_rad_s",
        "[rad/s] Still when the smoothed angular-rate norm is below this.",
        0.15,
        gt=0,
    )
    static_acc_tol_mps2: float = _a(
        "static_acc_tol_mps2", "[m/s^2] Still when the smoothed | |acc| - g | is below this.", 0.5, gt=0
    )
    static_smoothing_s: float = _a(
        "static_smoothing_s", "[s] Moving-average width of the still test.", 0.2, gt=0
    )
    static_pose_rad: tuple[float, float, float, float] = _a(
        "static_pose_rad",
        "[rad] Segment angles (shank, thigh, trunk, arm) during the static pose; 0: upright. A seated pose "
        "(thigh beyond 45 deg) takes the first still window (or static_window_s) as that pose.",
        [0.0, 0.0, 0.0, 0.0],
    )
    moving_rate_min_rad_s: float = _a(
        "moving_rate_min_rad_s",
        "[rad/s] Samples rotating faster than this enter the functional axis.",
        0.3,
        gt=0,
    )
    min_rotation_rad: float = _a(
        "min_rotation_rad", "[rad] Least total rotation that determines a functional axis.", 0.5, gt=0
    )
    max_axis_eigen_ratio: float = _a(
        "max_axis_eigen_ratio",
        "[-] Largest second/first eigenvalue ratio of the rate second moment (above: ambiguous axis).",
        0.25,
        gt=0,
        lt=1,
    )
    max_axis_tilt_rad: float = _a(
        "max_axis_tilt_rad",
        "[rad] Largest angle between the functional axis and the horizontal plane.",
        0.6,
        gt=0,
    )
    min_bout_rotation_rad: float = _a(
        "min_bout_rotation_rad",
        "[rad] A movement bout enters the per-repetition spread above this rotation.",
        0.2,
        gt=0,
    )
    borrow_axis: bool = _a(
        "borrow_axis",
        "[-] Borrow the mediolateral axis of a calibrated segment when a segment's own is undetermined.",
        True,
    )
    strict: bool = _a(
        "strict",
        "[-] Exit 2 when any mapped segment cannot be calibrated (false: mark it unavailable).",
        False,
    )
    jerk_psd_rad2_s5: float = _a(
        "jerk_psd_rad2_s5",
        "[rad^2/s^5] White-jerk PSD of the q/qd/qdd smoother (zero not allowed).",
        1000.0,
        gt=0,
    )
    angle_noise_floor_rad: float = _a(
        "angle_noise_floor_rad",
        "[rad] Measurement std added to the fusion's attitude std; 0: none.",
        0.005,
        ge=0,
    )
    default_attitude_std_rad: float = _a(
        "default_attitude_std_rad", "[rad] Attitude std used where the fusion gives none.", 0.01, gt=0
    )
    trial: str | list[str] | None = _a(
        "trial",
        "[-] The session's calibration recording: a folder of MT Manager exports or a list of files (relative to "
        "the config file), recorded with the same sensors before the test (a standing pose and functional "
        "movements such as a few sit-to-stands). It is read and fused with the test's settings and its "
        "sensor-to-segment rotations are applied to the test's sensors by device ID (summary.json says which); "
        "every mapped sensor must be in it. None: calibrate on the test itself.",
        "../session/calibration",
    )
