"""OpenSense myIMUMappings.xml."""

from __future__ import annotations

import pytest
from xsens_fixture_paths import OPENSENSE, one_line

from imupipe.errors import ImupipeError, InputFormatError
from imupipe.io.mappings import read_opensense_mapping, read_opensense_settings, segment_of_model_frame
from imupipe.io.opensense import sto_column_names
from imupipe.io.trial import read_trial


def test_real_mapping_file():
    mapping = read_opensense_mapping(OPENSENSE / "myIMUMappings.xml")
    assert mapping == {
        "00B42268": "torso_imu",
        "00B42279": "pelvis_imu",
        "00B4227D": "tibia_r_imu",
        "00B4227C": "femur_r_imu",
        "00B421ED": "tibia_l_imu",
        "00B421EE": "femur_l_imu",
        "00B421EF": "calcn_r_imu",
        "00B421E6": "calcn_l_imu",
    }
    assert read_opensense_settings(OPENSENSE / "myIMUMappings.xml").trial_prefix == "MT_012005D6_009-001"


@pytest.mark.parametrize(
    ("name", "side", "segment"),
    [
        ("tibia_r_imu", "r", "shank"),
        ("tibia_l_imu", "r", None),
        ("tibia_l_imu", "l", "shank"),
        ("femur_r_imu", "r", "thigh"),
        ("torso_imu", "l", "trunk"),
        ("humerus_r_imu", "r", "arm"),
        ("pelvis_imu", "r", None),
        ("calcn_r_imu", "r", None),
        ("Tibia_R", "r", "shank"),
        ("tibial_r_imu", "r", None),
    ],
)
def test_segment_of_model_frame(name, side, segment):
    assert segment_of_model_frame(name, side) == segment


@pytest.mark.parametrize(
    ("body", "match"),
    [
        ("<ExperimentalSensors/>", "no <ExperimentalSensor"),
        ('<ExperimentalSensor name="pelvis"><name_in_model>p</name_in_model></ExperimentalSensor>', "8 hex"),
        ('<ExperimentalSensor name="_00B42268"></ExperimentalSensor>', "no <name_in_model>"),
        (
            '<ExperimentalSensor name="_00B42268"><name_in_model>a</name_in_model></ExperimentalSensor>'
            '<ExperimentalSensor name="_00b42268"><name_in_model>b</name_in_model></ExperimentalSensor>',
            "twice",
        ),
        ("<unclosed>", "not well-formed"),
    ],
)
def test_errors(tmp_path, body, match):
    p = tmp_path / "m.xml"
    p.write_text(
        f"<OpenSimDocument><XsensDataReaderSettings>{body}</XsensDataReaderSettings></OpenSimDocument>"
    )
    with pytest.raises(InputFormatError, match=match) as info:
        read_opensense_mapping(p)
    assert one_line(str(info.value)) and str(p) in str(info.value)


@pytest.mark.parametrize("encoding", ["ATF-8", "utf-16"])
def test_an_xml_declaration_with_a_wrong_encoding_is_one_line(tmp_path, encoding):
    """Found by the reader fuzz test: an unknown encoding was a LookupError traceback; a wrong one, one line too."""
    p = tmp_path / "m.xml"
    p.write_bytes(
        f'<?xml version="1.0" encoding="{encoding}"?><OpenSimDocument><XsensDataReaderSettings>'
        '<ExperimentalSensors><ExperimentalSensor name="_00B42268"><name_in_model>a</name_in_model>'
        "</ExperimentalSensor></ExperimentalSensors></XsensDataReaderSettings></OpenSimDocument>".encode()
    )
    with pytest.raises(InputFormatError) as info:
        read_opensense_mapping(p)
    assert one_line(str(info.value)) and str(p) in str(info.value)


def test_two_devices_with_one_name_in_model(tmp_path):
    p = tmp_path / "m.xml"
    p.write_text(
        "<OpenSimDocument><XsensDataReaderSettings><ExperimentalSensors>"
        '<ExperimentalSensor name="_00B42279"><name_in_model>tibia_r_imu</name_in_model></ExperimentalSensor>'
        '<ExperimentalSensor name="_00B4227D"><name_in_model>tibia_r_imu</name_in_model></ExperimentalSensor>'
        "</ExperimentalSensors></XsensDataReaderSettings></OpenSimDocument>"
    )
    with pytest.raises(InputFormatError) as info:
        read_opensense_mapping(p)
    assert one_line(str(info.value)) and "00B42279" in str(info.value) and "00B4227D" in str(info.value)


def test_sto_columns_are_the_mapping_names_for_mapped_sensors():
    """Issue 13: with a mapping the columns are name_in_model (tibia_r_imu...), otherwise <DeviceID>_imu."""
    trial = read_trial(OPENSENSE, mapping_xml=OPENSENSE / "myIMUMappings.xml")
    assert trial.model_frame_of_sensor == read_opensense_mapping(OPENSENSE / "myIMUMappings.xml")
    names = sto_column_names(list(trial.sensors), trial.model_frame_of_sensor)
    assert names["00B4227D"] == "tibia_r_imu" and names["00B42279"] == "pelvis_imu"
    assert sto_column_names(list(read_trial(OPENSENSE).sensors))["00B4227D"] == "00B4227D_imu"
    with pytest.raises(ImupipeError, match="both be column"):
        sto_column_names(["A", "B"], {"A": "B_imu"})
