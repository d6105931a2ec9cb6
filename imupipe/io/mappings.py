"""OpenSense ``myIMUMappings.xml`` (``XsensDataReaderSettings``): which Xsens sensor sits on which model frame.

::

    <OpenSimDocument Version="40000"><XsensDataReaderSettings>
      <trial_prefix>MT_012005D6_009-001</trial_prefix>
      <ExperimentalSensors>
        <ExperimentalSensor name="_00B42279"><name_in_model>pelvis_imu</name_in_model></ExperimentalSensor>

The sensor ``name`` is ``_`` + the device ID (the suffix of the export's file name).
"""

from __future__ import annotations

import os
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from imupipe.errors import InputFormatError

_DEVICE_ID = re.compile(r"^_?([0-9A-Fa-f]{8})$")
#: OpenSim model bodies (the Rajagopal and gait2392 names OpenSense mapping files use) -> our segments. Pelvis,
#: feet (calcn) and the rest have no segment here.
MODEL_BODY_SEGMENT: dict[str, str] = {"tibia": "shank", "femur": "thigh", "torso": "trunk", "humerus": "arm"}
_MODEL_FRAME = re.compile(r"^(?P<body>[a-z]+?)(?:_(?P<side>[rl]))?(?:_imu)?$")


@dataclass(frozen=True)
class OpenSenseSettings:
    """The content of an ``XsensDataReaderSettings`` file.

    Attributes:
        trial_prefix: Common prefix of the trial's export files, or None when the file has none.
        name_of_sensor: Device ID (upper case) -> ``name_in_model`` (e.g. ``"pelvis_imu"``), in file order.
    """

    trial_prefix: str | None
    name_of_sensor: dict[str, str] = field(default_factory=dict)


def read_opensense_settings(path: str | os.PathLike[str]) -> OpenSenseSettings:
    """Read the trial prefix and the sensor mapping of an OpenSense ``XsensDataReaderSettings`` XML file.

    Raises:
        InputFormatError: Not XML (or an encoding it cannot be decoded with), no ``<ExperimentalSensor>``, a sensor name that is not ``_<8 hex digits>``, a
            missing ``<name_in_model>``, a device ID listed twice or two devices with one ``name_in_model``.
    """
    p = Path(path)
    try:
        root = ET.parse(p).getroot()
    except ET.ParseError as err:
        raise InputFormatError(f"{p}: not well-formed XML ({err})") from err
    except (LookupError, UnicodeError) as err:  # an XML declaration naming an unknown or wrong encoding
        raise InputFormatError(f"{p}: cannot decode the XML ({err})") from err
    except OSError as err:
        raise InputFormatError(f"{p}: cannot read ({err.strerror})") from err
    prefix_elem = root.find(".//trial_prefix")
    prefix = (prefix_elem.text or "").strip() if prefix_elem is not None else ""
    names: dict[str, str] = {}
    for sensor in root.iter("ExperimentalSensor"):
        raw_name = (sensor.get("name") or "").strip()
        match = _DEVICE_ID.match(raw_name)
        if match is None:
            raise InputFormatError(
                f'{p}: <ExperimentalSensor name={raw_name!r}>: expected name="_<8 hex digit device ID>"'
            )
        device_id = match.group(1).upper()
        model_elem = sensor.find("name_in_model")
        model_name = (model_elem.text or "").strip() if model_elem is not None else ""
        if not model_name:
            raise InputFormatError(f"{p}: <ExperimentalSensor name={raw_name!r}> has no <name_in_model>")
        if device_id in names:
            raise InputFormatError(f"{p}: device {device_id} is listed twice in <ExperimentalSensors>")
        twin = next((dev for dev, name in names.items() if name == model_name), None)
        if twin is not None:
            raise InputFormatError(
                f"{p}: devices {twin} and {device_id} both have <name_in_model>{model_name}</name_in_model>"
            )
        names[device_id] = model_name
    if not names:
        raise InputFormatError(f'{p}: no <ExperimentalSensor name="_<device ID>"> entries found')
    return OpenSenseSettings(trial_prefix=prefix or None, name_of_sensor=names)


def segment_of_model_frame(name: str, side: str = "r") -> str | None:
    """The segment (``shank``, ``thigh``, ``trunk``, ``arm``) of an OpenSim model frame name such as
    ``tibia_r_imu``, for the body side ``side`` (``"r"`` or ``"l"``; a body without a side, ``torso_imu``, on
    either); None for a body we do not model (``pelvis_imu``, ``calcn_r_imu``) or one of the other side."""
    m = _MODEL_FRAME.match(name.strip().lower())
    if m is None or m.group("body") not in MODEL_BODY_SEGMENT:
        return None
    if m.group("side") is not None and m.group("side") != side:
        return None
    return MODEL_BODY_SEGMENT[m.group("body")]


def read_opensense_mapping(path: str | os.PathLike[str]) -> dict[str, str]:
    """Device ID -> ``name_in_model`` from an OpenSense ``myIMUMappings.xml`` (see :func:`read_opensense_settings`)."""
    return read_opensense_settings(path).name_of_sensor
