"""The session's calibration recording of a synthetic test (``calibration.trial``, issue 12 item 2a).

Clinical protocols record the standing pose and a few functional movements before the test, with the same
sensors on the same mounts. :func:`calibration_recording_config` makes that recording for any trial config: the
test's sensors (device IDs, segments, the exact mounting rotations its trial was generated with, so a mounting
tilt drawn from the test's seed carries over), its device mode and rate, a standing start with a 3.5-s rest,
arms along the trunk, two stand-sit-stand cycles; its own noise seed. :func:`write_calibration_recording` writes
it as MT Manager exports (plus ``truth/`` and ``trial.toml``), for ``calibration.trial`` in the test's config.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

from imupipe.synth.config import SynthConfig
from imupipe.synth.presets import scenario
from imupipe.synth.trial import generate_trial
from imupipe.synth.write import write_trial

#: Stand-sit-stand cycles of the calibration recording (the functional movements of the thigh and trunk).
CALIBRATION_REPETITIONS = 2


def calibration_recording_config(cfg: SynthConfig, seed: int | None = None) -> SynthConfig:
    """The calibration recording of the session whose test trial is ``cfg``.

    Args:
        cfg: The test trial's config (any protocol, strategy, mounting, side or device mode).
        seed: Seed of the calibration recording's noise and timing; None: ``cfg.seed + 1`` (another recording
            than the test, the same sensors).

    Returns:
        A standing-start standard trial with ``cfg``'s sensors on their exact mounts (explicit
        ``sensor_from_segment_quat_wxyz``), side, device mode and rate, and :data:`CALIBRATION_REPETITIONS`
        cycles.

    Raises:
        SynthConfigError: When the combination is invalid (a ``ConfigError``: exit 2 on the command line).
    """
    synth = generate_trial(cfg)
    specs = []
    for spec in cfg.sensors:
        w, x, y, z = (float(v) for v in synth.sensors[spec.device_id].sensor_from_segment_quat_wxyz)
        specs.append(dataclasses.replace(spec, sensor_from_segment_quat_wxyz=(w, x, y, z)))
    mode = "9axis" if cfg.magnetometer else "6axis"
    base = scenario(
        protocol="standard",
        side=cfg.side,
        mode=mode,
        rate_hz=cfg.rate_hz,
        seed=cfg.seed + 1 if seed is None else seed,
    )
    return base.with_(sensors=tuple(specs), n_repetitions=CALIBRATION_REPETITIONS)


def write_calibration_recording(
    cfg: SynthConfig, out_dir: str | os.PathLike[str], seed: int | None = None
) -> Path:
    """Write the calibration recording of ``cfg``'s session into ``out_dir`` (MT Manager exports, ``truth/``,
    ``trial.toml``) and return the folder; its device IDs are the test's, so ``calibration.trial = "<folder>"``
    calibrates the test's sensors (:func:`calibration_recording_config`)."""
    return write_trial(generate_trial(calibration_recording_config(cfg, seed)), out_dir, prefix="calibration")


__all__ = ["CALIBRATION_REPETITIONS", "calibration_recording_config", "write_calibration_recording"]
