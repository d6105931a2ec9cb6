"""The layout of a column-mapped table (``[input] format = "table"``): which columns hold which sensor's signals, in
which units and signs. Plain frozen dataclasses without numpy, so the config schema takes its defaults from here.

One table file may hold several sensors (``Ax1 Ay1 Az1 Gx1 ... Gz6``), or each sensor its own file (``file``); a
time column (any unit) or a counter column gives the sample instants. Units are converted on reading: specific
force to m/s^2, angular rate to rad/s, the magnetic field to Gauss (uT / 100) or kept in arbitrary units.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

from imupipe.constants import RAD_PER_DEG, STANDARD_GRAVITY_MPS2
from imupipe.errors import InputFormatError

#: Multipliers to SI / the record's units.
ACC_UNITS = {"m/s^2": 1.0, "g": STANDARD_GRAVITY_MPS2}
GYR_UNITS = {"rad/s": 1.0, "deg/s": RAD_PER_DEG}
MAG_UNITS = {"a.u.": 1.0, "gauss": 1.0, "uT": 0.01}
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}


@dataclass(frozen=True)
class TableSensor:
    """One sensor's columns in a table.

    Attributes:
        name: The sensor's name (what ``[input.sensors]`` maps to a segment), e.g. ``"imu1"``.
        file: Its file, relative to the input folder; empty: the input path itself (one table for every sensor).
        acc: Accelerometer columns x, y, z (specific force in the sensor frame), or empty.
        gyr: Gyroscope columns x, y, z (angular rate in the sensor frame), or empty.
        mag: Magnetometer columns x, y, z, or empty.
        quat_wxyz: On-board orientation columns w, x, y, z (sensor -> global, scalar first), or empty.
        acc_sign: Per-axis sign applied to ``acc`` (+1 or -1), e.g. a left-handed axis.
        gyr_sign: Per-axis sign applied to ``gyr``.
        mag_sign: Per-axis sign applied to ``mag``.
    """

    name: str
    file: str = ""
    acc: tuple[str, ...] = ()
    gyr: tuple[str, ...] = ()
    mag: tuple[str, ...] = ()
    quat_wxyz: tuple[str, ...] = ()
    acc_sign: tuple[float, float, float] = (1.0, 1.0, 1.0)
    gyr_sign: tuple[float, float, float] = (1.0, 1.0, 1.0)
    mag_sign: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def columns(self) -> tuple[str, ...]:
        """Every column this sensor reads, in the order acc, gyr, mag, quat."""
        return (*self.acc, *self.gyr, *self.mag, *self.quat_wxyz)


@dataclass(frozen=True)
class TableLayout:
    r"""How to read a column-mapped table.

    Attributes:
        sensors: The sensors and their columns.
        time_column: Name of the time column (sample instants in ``time_unit``); empty: use ``counter_column``.
        time_unit: ``"s"``, ``"ms"`` or ``"us"``.
        counter_column: Name of an integer sample-counter column, used when ``time_column`` is empty (the rate then
            comes from ``input.rate_hz``).
        delimiter: Field separator (any single character, ``"\t"`` for TAB); empty: the first of TAB, ``;``,
            ``,``, space found on the column-names line.
        decimal: Decimal mark, ``"."`` or ``","``.
        skip_rows: Lines before the column names (a vendor's preamble); blank lines after them are skipped too.
        acc_unit: ``"m/s^2"`` or ``"g"``.
        gyr_unit: ``"rad/s"`` or ``"deg/s"``.
        mag_unit: ``"a.u."`` (kept as is), ``"gauss"`` or ``"uT"`` (stored in Gauss).
    """

    sensors: tuple[TableSensor, ...] = ()
    time_column: str = "time"
    time_unit: str = "s"
    counter_column: str = ""
    delimiter: str = ""
    decimal: str = "."
    skip_rows: int = 0
    acc_unit: str = "m/s^2"
    gyr_unit: str = "rad/s"
    mag_unit: str = "a.u."


#: The defaults the config schema shows (one source of truth).
DEFAULT_LAYOUT = TableLayout()
DEFAULT_SENSOR = TableSensor(name="")


def layout_from_mapping(values: Mapping[str, Any]) -> TableLayout:
    """A :class:`TableLayout` from plain values (the ``[input.table]`` config section as a dict): ``sensors`` is a
    mapping name -> sensor fields; lists become tuples. Unknown keys raise ``TypeError`` (a schema bug)."""
    names = {f.name for f in fields(TableLayout)} - {"sensors"}
    sensor_names = {f.name for f in fields(TableSensor)} - {"name"}
    unknown = sorted(set(values) - names - {"sensors"})
    if unknown:
        raise TypeError(f"TableLayout has no field(s) {unknown}")
    sensors = []
    for name, spec in dict(values.get("sensors", {})).items():
        bad = sorted(set(spec) - sensor_names)
        if bad:
            raise TypeError(f"TableSensor has no field(s) {bad}")
        converted: dict[str, Any] = {
            k: tuple(v) if isinstance(v, list | tuple) else v for k, v in spec.items()
        }
        sensors.append(TableSensor(name=name, **converted))
    return TableLayout(sensors=tuple(sensors), **{k: v for k, v in values.items() if k in names})


def validate_layout(layout: TableLayout) -> None:
    """Refuse a layout that cannot be read, naming the ``input.table`` key.

    Raises:
        InputFormatError: No sensor, a sensor without any stream, a triad without three columns, a quaternion
            without four, a sign that is not +-1, an unknown unit, no time or counter column, a bad delimiter or
            decimal mark.
    """
    key = "input.table"
    if not layout.sensors:
        raise InputFormatError(
            f"{key}.sensors: no sensor; give each its columns ([input.table.sensors.<name>])"
        )
    for unit, table, name in (
        (layout.acc_unit, ACC_UNITS, "acc_unit"),
        (layout.gyr_unit, GYR_UNITS, "gyr_unit"),
        (layout.mag_unit, MAG_UNITS, "mag_unit"),
        (layout.time_unit, TIME_UNITS, "time_unit"),
    ):
        if unit not in table:
            raise InputFormatError(f"{key}.{name}: {unit!r} is not one of {', '.join(table)}")
    if not layout.time_column and not layout.counter_column:
        raise InputFormatError(f"{key}: give time_column or counter_column")
    if len(layout.delimiter) > 1 or layout.delimiter in ("\n", "\r", '"'):
        raise InputFormatError(
            f"{key}.delimiter: expected one character (or empty to detect it), got {layout.delimiter!r}"
        )
    if layout.decimal not in (".", ","):
        raise InputFormatError(f"{key}.decimal: expected '.' or ',', got {layout.decimal!r}")
    if layout.decimal == layout.delimiter:
        raise InputFormatError(f"{key}: the decimal mark and the delimiter are both {layout.decimal!r}")
    if layout.skip_rows < 0:
        raise InputFormatError(f"{key}.skip_rows: must be >= 0, got {layout.skip_rows}")
    for s in layout.sensors:
        where = f"{key}.sensors.{s.name}"
        if not s.columns():
            raise InputFormatError(f"{where}: no columns (give acc, gyr, mag or quat_wxyz)")
        for name, cols, n in (
            ("acc", s.acc, 3),
            ("gyr", s.gyr, 3),
            ("mag", s.mag, 3),
            ("quat_wxyz", s.quat_wxyz, 4),
        ):
            if cols and len(cols) != n:
                raise InputFormatError(f"{where}.{name}: expected {n} column names, got {len(cols)}")
        for name, sign in (("acc_sign", s.acc_sign), ("gyr_sign", s.gyr_sign), ("mag_sign", s.mag_sign)):
            if len(sign) != 3 or any(v not in (1, -1) for v in sign):
                raise InputFormatError(f"{where}.{name}: expected three signs of +1 or -1, got {list(sign)}")
