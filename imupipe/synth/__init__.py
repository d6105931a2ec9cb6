"""Synthetic sit-to-stand trials with ground truth: the test bed of every later stage.

``generate_trial(SynthConfig(...))`` simulates a planar 4-segment subject (``imupipe.conventions``) doing
stand-to-sit / sit-to-stand repetitions under known virtual holonomic constraints q_j = φ_j(θ) (cubics in the
generator θ, seed 004 eq. (5.1)), and MTw Awinda sensors strapped to its segments; ``write_trial`` writes MT
Manager exports plus ``truth/`` and ``trial.toml``; ``synthesize(out_dir, seed=N)`` does both.

Clinical protocols (5xSTS, 30-s chair stand, continuous cycles: :mod:`~imupipe.synth.protocols`), movement
strategies (arms, rise, landing overshoot: :mod:`~imupipe.synth.strategies`), sensor faces, sides and 6-axis
units (:mod:`~imupipe.synth.mounting`) are opt-in; ``preset(name, seed=N)`` names the scenarios
(:mod:`~imupipe.synth.presets`) and ``truth.json`` holds each repetition's body events and the clinical figures
(:mod:`~imupipe.synth.events`); ``write_calibration_recording`` writes the session's calibration recording of a
trial (same sensors and mounts, a standing start: :mod:`~imupipe.synth.calibration`).
"""

from imupipe.synth.calibration import calibration_recording_config, write_calibration_recording
from imupipe.synth.config import (
    CLEAN,
    DEFAULT_DEVICE_IDS,
    SensorSpec,
    SynthConfig,
    SynthConfigError,
    default_sensors,
)
from imupipe.synth.events import RepetitionEvents, repetition_events
from imupipe.synth.presets import PRESETS, parse_mounts, preset, preset_names, scenario
from imupipe.synth.protocols import apply_protocol
from imupipe.synth.trial import SynthSensor, SynthTrial, generate_trial
from imupipe.synth.write import angles_table, synthesize, truth_dict, write_trial

__all__ = [
    "CLEAN",
    "DEFAULT_DEVICE_IDS",
    "PRESETS",
    "RepetitionEvents",
    "SensorSpec",
    "SynthConfig",
    "SynthConfigError",
    "SynthSensor",
    "SynthTrial",
    "angles_table",
    "apply_protocol",
    "calibration_recording_config",
    "default_sensors",
    "generate_trial",
    "parse_mounts",
    "preset",
    "preset_names",
    "repetition_events",
    "scenario",
    "synthesize",
    "truth_dict",
    "write_calibration_recording",
    "write_trial",
]
