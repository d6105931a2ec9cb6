"""Write one sensor's MT Manager text export as real files look (the inverse of :func:`imupipe.io.xsens_text.read_export`).

Used by the synthetic-trial generator and the benchmarks: a 5-line MT Manager 4.x or a 12-line MT Manager 2022
header, the counter modulo 65536 zero-padded to 5 digits, ``%.6f`` values, empty fields for NaN.
"""

from __future__ import annotations

import csv
import os
from collections.abc import Mapping
from typing import Literal

import numpy as np
import pandas as pd

from imupipe.io.atomic import atomic_path
from imupipe.io.xsens_header import DELIMITERS

#: MT Manager 4.x header (``// Update Rate`` line inserted when the rate is known).
_MT4_HEADER = (
    "// Start Time: Unknown",
    "// Filter Profile: human (46.1)",
    "// Option Flags: AHS Disabled ICC Disabled ",
    "// Firmware Version: 4.0.2",
)
_MT2022_HEADER = (
    "// General information: ",
    "//  MT Manager version: 2022.2.0 ",
    "//  XDA version: 2022.2.0 build 7381 rev 124627 built on 2023-07-19",
    "// Device information: ",
    "//  DeviceId: {device_id}",
    "//  ProductCode: MTW2-3A7G6",
    "//  Firmware Version: 4.4.0",
    "//  Hardware Version: 1.1.0",
    "// Device settings: ",
    "//  Filter Profile: human(46.1)",
    "//  Option Flags: Orientation Smoother Disabled, Position/Velocity Smoother Disabled, Continuous Zero "
    "Rotation Update Disabled, AHS Disabled, ICC Disabled",
)


def _format_column(values: np.ndarray, *, integer: bool) -> pd.Series:
    """Strings of one column: ``%.6f`` (or integers), empty where NaN."""
    v = np.asarray(values, dtype=float)
    finite = np.isfinite(v)
    out = np.full(v.shape, "", dtype=object)
    if integer:
        out[finite] = [str(int(x)) for x in v[finite]]
    else:
        out[finite] = np.char.mod("%.6f", v[finite])
    return pd.Series(out)


def write_mt_export(
    path: str | os.PathLike[str],
    *,
    device_id: str,
    counter: np.ndarray,
    columns: Mapping[str, np.ndarray],
    rate_hz: float | None = 100.0,
    header: Literal["mt4", "mt2022"] = "mt4",
    delimiter: str = "\t",
    coordinate_system: str | None = None,
) -> None:
    """Write one sensor's MT Manager text export as real files look, atomically.

    Args:
        path: Output file, conventionally ``<prefix>_<device_id>.txt``.
        device_id: 8 hex digits (written in the ``mt2022`` header).
        counter: (N,) unwrapped packet counters, strictly increasing; absent values are dropped packets. Written
            modulo 65536, zero-padded to 5 digits.
        columns: Xsens column name -> (N,) values in file order (``Acc_X``..., ``Gyr_X``..., ``Mag_X``...,
            ``Quat_q0``..``Quat_q3``, ``Mat[1][1]``..., ``Roll``/``Pitch``/``Yaw`` [deg]). NaN is written as an empty
            field. A ``SampleTimeFine`` entry (0.1 ms ticks) is written as integers; otherwise the column is empty.
        rate_hz: Rate for the ``// Update Rate:`` line of the ``mt4`` header [Hz]; None leaves the line out (the
            ``mt2022`` header never has one).
        header: ``"mt4"`` (5-line MT Manager 4.x block) or ``"mt2022"`` (12-line block with ``DeviceId``).
        delimiter: TAB, ``,``, ``;`` or a single space.
        coordinate_system: ``"ENU"``/``"NWU"``... written as ``// Coordinate system:`` (``mt2022`` only).

    Raises:
        ValueError: On inconsistent arguments (lengths, decreasing counters, unknown delimiter/header).
    """
    if delimiter not in DELIMITERS:
        raise ValueError(f"delimiter must be one of {DELIMITERS!r}, got {delimiter!r}")
    if header not in ("mt4", "mt2022"):
        raise ValueError(f"header must be 'mt4' or 'mt2022', got {header!r}")
    cnt = np.asarray(counter)
    if cnt.ndim != 1 or (cnt.size and (np.any(np.diff(cnt) <= 0) or cnt.min() < 0)):
        raise ValueError("counter must be a 1-D strictly increasing array of non-negative integers")
    names = [n for n in columns if n != "SampleTimeFine"]
    for name, vals in columns.items():
        if np.asarray(vals).shape != cnt.shape:
            raise ValueError(f"column {name!r} has shape {np.asarray(vals).shape}, expected {cnt.shape}")
        if name in ("PacketCounter", "Counter"):
            raise ValueError(f"column {name!r}: the counter is the `counter` argument")
        if delimiter in name or not name:
            raise ValueError(f"column name {name!r} is empty or contains the delimiter")
    if header == "mt4":
        lines = [_MT4_HEADER[0]]
        if rate_hz is not None:
            rate = float(rate_hz)
            lines.append(
                f"// Update Rate: {rate:.1f}Hz"
                if rate * 10 == round(rate * 10)
                else f"// Update Rate: {rate!r}Hz"
            )
        lines.extend(_MT4_HEADER[1:])
    else:
        lines = [h.format(device_id=device_id) for h in _MT2022_HEADER]
        if coordinate_system is not None:
            lines.append(f"// Coordinate system: {coordinate_system}")
    lines.append(delimiter.join(["PacketCounter", "SampleTimeFine", *names]))
    table = {
        "PacketCounter": pd.Series(np.char.mod("%05d", np.asarray(cnt, dtype=np.int64) % 65536)),
        "SampleTimeFine": (
            _format_column(np.asarray(columns["SampleTimeFine"], dtype=float) % 2**32, integer=True)
            if "SampleTimeFine" in columns
            else pd.Series([""] * cnt.size, dtype=object)
        ),
    }
    for name in names:
        table[name] = _format_column(np.asarray(columns[name]), integer=False)
    frame = pd.DataFrame(table)
    with atomic_path(path) as tmp, open(tmp, "w", encoding="ascii", newline="\n") as fh:
        fh.write("\n".join(lines) + "\n")
        frame.to_csv(
            fh, sep=delimiter, header=False, index=False, quoting=csv.QUOTE_NONE, lineterminator="\n"
        )
