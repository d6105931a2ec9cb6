"""Synthetic sit-to-stand trials with ground truth: the test bed of every later stage.

``generate_trial(SynthConfig(...))`` simulates a planar 4-segment subject (``imupipe.conventions``) doing
stand-to-sit / sit-to-stand repetitions under known virtual holonomic constraints q_j = φ_j(θ) (cubics in the
generator θ, seed 004 eq. (5.1)), and MTw Awinda sensors strapped to its segments; ``write_trial`` writes MT
Manager exports plus ``truth/`` and ``trial.toml``; ``synthesize(out_dir, seed=N)`` does both.
"""

from imupipe.synth.config import CLEAN, DEFAULT_DEVICE_IDS, SensorSpec, SynthConfig, default_sensors
from imupipe.synth.trial import SynthSensor, SynthTrial, generate_trial
from imupipe.synth.write import angles_table, synthesize, truth_dict, write_trial

__all__ = [
    "CLEAN",
    "DEFAULT_DEVICE_IDS",
    "SensorSpec",
    "SynthConfig",
    "SynthSensor",
    "SynthTrial",
    "angles_table",
    "default_sensors",
    "generate_trial",
    "synthesize",
    "truth_dict",
    "write_trial",
]
