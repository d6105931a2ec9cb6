"""Xsens MVN Analyze ``.mvnx`` (XML): a streaming reader and a writer.

Layout (namespace ``http://www.xsens.com/mvn/mvnx``)::

    <mvnx version="4"><subject frameRate="60" segmentCount="23">
      <segments><segment label="Pelvis" id="1"/>...</segments>
      <sensors><sensor label="Pelvis"/>...</sensors>
      <joints><joint label="jL5S1"><connector1>Pelvis/jL5S1</connector1><connector2>L5/jL5S1</connector2></joint>
      <frames><frame type="identity|tpose|tpose-isb|npose" ...>  calibration poses
              <frame time="0" index="0" tc="00:00:00:00" ms="..." type="normal"><orientation>q0 q1 q2 q3 ...

Per frame each data element holds whitespace-separated numbers: ``orientation`` (4 per segment, q0..q3,
segment -> global), ``position`` (3 per segment [m]), ``sensorOrientation`` (4 per sensor), ``jointAngle`` (3 per
joint, degrees, Euler ZXY, ISB)... Which elements exist depends on the export settings, so they are looked up by
tag name and only the ones present are returned (asking for an absent one raises, it never returns empty).
The reader streams (``iterparse``, each frame removed once read): files reach hundreds of MB.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from array import array
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from imupipe.errors import XsensFormatError
from imupipe.io.atomic import atomic_path

MVNX_NAMESPACE = "http://www.xsens.com/mvn/mvnx"
CALIBRATION_TYPES = ("identity", "tpose", "tpose-isb", "npose")


@dataclass(frozen=True)
class MvnxData:
    """The content of one .mvnx file.

    Attributes:
        frame_rate_hz: ``<subject frameRate>`` [Hz].
        segments: Segment labels in file order (``orientation``/``position``... are per segment in this order).
        sensors: Sensor labels in file order (``sensor*`` elements are per sensor).
        joints: Joint labels in file order (``joint*`` elements are per joint).
        time_ms: (N,) ``time`` of each normal frame [ms].
        index: (N,) ``index`` of each normal frame.
        tc: (N,) timecodes ``hh:mm:ss:ff`` (empty strings where absent).
        data: Element tag -> (N, k) numbers of the normal frames; only the tags present in the file.
        calibration: Frame type (``identity``, ``tpose``, ``npose``...) -> tag -> (k,) numbers.
        joint_connectors: Joint label -> (connector1, connector2).
        version: ``<mvnx version>``.
        path: The file read (empty when built in memory).
    """

    frame_rate_hz: float
    segments: tuple[str, ...]
    sensors: tuple[str, ...]
    joints: tuple[str, ...]
    time_ms: np.ndarray
    index: np.ndarray
    tc: tuple[str, ...]
    data: dict[str, np.ndarray]
    calibration: dict[str, dict[str, np.ndarray]] = field(default_factory=dict)
    joint_connectors: dict[str, tuple[str, str]] = field(default_factory=dict)
    version: str = "4"
    path: str = ""

    @property
    def n_frames(self) -> int:
        """Number of frames."""
        return int(self.time_ms.shape[0])

    def labels_for(self, tag: str) -> tuple[str, ...]:
        """The item labels a per-frame element is laid out over: sensors, joints or segments."""
        if tag.startswith("sensor"):
            return self.sensors
        if tag.startswith("joint"):
            return self.joints
        return self.segments

    def channel(self, tag: str, label: str) -> np.ndarray:
        """(N, k) values of element ``tag`` for one segment/sensor/joint ``label``.

        Raises:
            XsensFormatError: When the file has no ``tag`` element or no item ``label``.
        """
        if tag not in self.data:
            raise XsensFormatError(
                f"{self.path or '<mvnx>'}: no <{tag}> data in this file (present: {', '.join(sorted(self.data))})"
            )
        labels = self.labels_for(tag)
        if label not in labels:
            raise XsensFormatError(f"{self.path or '<mvnx>'}: no item {label!r} for <{tag}> (have {labels})")
        values = self.data[tag]
        width = values.shape[1] // max(len(labels), 1)
        i = labels.index(label)
        return values[:, i * width : (i + 1) * width]


# ----------------------------------------------------------------------------------------------------- writing
def _numbers(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(values))


def write_mvnx(path: str | os.PathLike[str], data: MvnxData) -> None:
    """Write ``data`` as an MVNX 4 file (atomically). Numbers are written with full float precision."""
    n = data.n_frames
    for tag, values in data.data.items():
        if values.ndim != 2 or values.shape[0] != n:
            raise ValueError(f"data[{tag!r}] has shape {values.shape}, expected ({n}, k)")
    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f'<mvnx version={quoteattr(data.version)} xmlns="{MVNX_NAMESPACE}">',
    ]
    out.append('<mvn version="2022.0.0" build="imupipe"/>')
    out.append(
        f'<subject label="imupipe" frameRate={quoteattr(repr(float(data.frame_rate_hz)))} '
        f'segmentCount="{len(data.segments)}" configuration="FullBody">'
    )
    out.append("<segments>")
    out.extend(f'<segment label={quoteattr(s)} id="{i + 1}"/>' for i, s in enumerate(data.segments))
    out.append("</segments>")
    out.append("<sensors>")
    out.extend(f"<sensor label={quoteattr(s)}/>" for s in data.sensors)
    out.append("</sensors>")
    out.append("<joints>")
    for j in data.joints:
        c1, c2 = data.joint_connectors.get(j, ("", ""))
        out.append(
            f"<joint label={quoteattr(j)}><connector1>{c1}</connector1><connector2>{c2}</connector2></joint>"
        )
    out.append("</joints>")
    out.append(
        f'<frames segmentCount="{len(data.segments)}" sensorCount="{len(data.sensors)}" '
        f'jointCount="{len(data.joints)}">'
    )
    for kind, tags in data.calibration.items():
        body = "".join(f"<{t}>{_numbers(v)}</{t}>" for t, v in tags.items())
        out.append(f'<frame time="0" type={quoteattr(kind)}>{body}</frame>')
    for k in range(n):
        tc = data.tc[k] if k < len(data.tc) else ""
        body = "".join(f"<{t}>{_numbers(v[k])}</{t}>" for t, v in data.data.items())
        out.append(
            f'<frame time="{float(data.time_ms[k]):g}" index="{int(data.index[k])}" tc={quoteattr(tc)} '
            f'type="normal">{body}</frame>'
        )
    out.extend(["</frames>", "</subject>", "</mvnx>"])
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(out) + "\n", encoding="utf-8")


# ----------------------------------------------------------------------------------------------------- reading
def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _floats(text: str | None, where: str) -> np.ndarray:
    try:
        return np.array((text or "").split(), dtype=float)
    except ValueError as err:
        raise XsensFormatError(f"{where}: expected whitespace-separated numbers") from err


def read_mvnx(path: str | os.PathLike[str]) -> MvnxData:
    """Read an .mvnx file, streaming frame by frame.

    Raises:
        XsensFormatError: Not XML, not an mvnx document, no ``frameRate``, non-numeric data, or a data element
            whose width changes between frames or that some normal frames lack.
    """
    p = Path(path)
    segments: list[str] = []
    sensors: list[str] = []
    joints: list[str] = []
    connectors: dict[str, tuple[str, str]] = {}
    calibration: dict[str, dict[str, np.ndarray]] = {}
    columns: dict[str, _Column] = {}
    time_ms: list[float] = []
    index: list[int] = []
    tc: list[str] = []
    rate: float | None = None
    version = ""
    parent: ET.Element | None = None
    try:
        for event, elem in ET.iterparse(p, events=("start", "end")):
            tag = _local(elem.tag)
            if event == "start":
                if tag == "mvnx":
                    version = elem.get("version", "")
                elif tag == "subject":
                    try:
                        rate = float(elem.get("frameRate", ""))
                    except ValueError as err:
                        raise XsensFormatError(f"{p}: <subject> has no numeric frameRate attribute") from err
                elif tag == "frames":
                    parent = elem
                continue
            if tag == "segment" and elem.get("label") is not None:
                segments.append(elem.get("label", ""))
            elif tag == "sensor" and elem.get("label") is not None:
                sensors.append(elem.get("label", ""))
            elif tag == "joint" and elem.get("label") is not None:
                label = elem.get("label", "")
                joints.append(label)
                c = {_local(ch.tag): (ch.text or "") for ch in elem}
                connectors[label] = (c.get("connector1", ""), c.get("connector2", ""))
            elif tag == "frame":
                _take_frame(p, elem, calibration, columns, time_ms, index, tc)
                elem.clear()
                if parent is not None and len(parent) and parent[0] is elem:
                    parent.remove(elem)
    except ET.ParseError as err:
        raise XsensFormatError(f"{p}: not well-formed XML ({err})") from err
    except (LookupError, UnicodeError) as err:  # an XML declaration naming an unknown or wrong encoding
        raise XsensFormatError(f"{p}: cannot decode the XML ({err})") from err
    except OSError as err:
        raise XsensFormatError(f"{p}: cannot read ({err.strerror})") from err
    if not version and rate is None:
        raise XsensFormatError(f"{p}: not an MVNX file (expected <mvnx><subject frameRate=...>)")
    if rate is None:
        raise XsensFormatError(f"{p}: <subject> with a frameRate attribute expected")
    n = len(time_ms)
    data: dict[str, np.ndarray] = {}
    for tag, col in columns.items():
        if col.rows != n:
            raise XsensFormatError(f"{p}: <{tag}> is in {col.rows} of {n} normal frames (expected all)")
        data[tag] = np.frombuffer(col.values, dtype=np.float64).reshape(n, col.width)
    return MvnxData(
        frame_rate_hz=rate,
        segments=tuple(segments),
        sensors=tuple(sensors),
        joints=tuple(joints),
        time_ms=np.asarray(time_ms, dtype=float),
        index=np.asarray(index, dtype=np.int64),
        tc=tuple(tc),
        data=data,
        calibration=calibration,
        joint_connectors=connectors,
        version=version,
        path=str(p),
    )


def _take_frame(
    p: Path,
    elem: ET.Element,
    calibration: dict[str, dict[str, np.ndarray]],
    columns: dict[str, _Column],
    time_ms: list[float],
    index: list[int],
    tc: list[str],
) -> None:
    kind = elem.get("type", "normal")
    where = f"{p}: frame index={elem.get('index', '?')} type={kind}"
    values = {_local(ch.tag): _floats(ch.text, f"{where} <{_local(ch.tag)}>") for ch in elem}
    if kind != "normal":
        calibration[kind] = values
        return
    try:
        time_ms.append(float(elem.get("time", "")))
        index.append(int(elem.get("index", "")))
    except ValueError as err:
        raise XsensFormatError(f"{where}: numeric 'time' and 'index' attributes expected") from err
    tc.append(elem.get("tc", ""))
    k = len(time_ms) - 1
    for tag, v in values.items():
        col = columns.setdefault(tag, _Column(width=v.size))
        if col.rows != k:
            raise XsensFormatError(f"{where}: <{tag}> first appears after {k} normal frames without it")
        if v.size != col.width:
            raise XsensFormatError(f"{where}: <{tag}> has {v.size} numbers, earlier frames {col.width}")
        col.values.frombytes(v.tobytes())
        col.rows += 1
    for tag, col in columns.items():
        if col.rows != k + 1:
            raise XsensFormatError(f"{where}: <{tag}> missing (present in earlier frames)")


@dataclass
class _Column:
    """A growing (rows, width) table stored flat in a compact float buffer (no per-frame objects)."""

    width: int
    rows: int = 0
    values: array = field(default_factory=lambda: array("d"))
