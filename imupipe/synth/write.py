"""Write a synthetic trial as MT Manager exports with its ground truth beside them.

Layout of ``out_dir``::

    <prefix>_<DeviceID>.txt   one MT Manager 4.x export per sensor (dropped rows absent, counter wraps at 65535)
    trial.toml                config snippet: [input] path/rate_hz, [input.sensors] device ID -> segment
    truth/angles.csv          contract columns time_s, ankle..shoulder, shank..arm [rad], common time base
    truth/truth.json          phases, VHC per transition, mounts, heading, biases, noise levels, lengths, seed
    <prefix>.mvnx             (optional) the same motion as an MVN Analyze export
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from imupipe.constants import GRAVITY_MPS2
from imupipe.conventions import ISB_SIGN, JOINTS, SEGMENTS
from imupipe.io.atomic import write_json, write_text
from imupipe.io.xsens_text import write_mt_export
from imupipe.rotations import rotation_from_wxyz, wxyz_from_rotation
from imupipe.synth.config import SynthConfig
from imupipe.synth.events import events_dict
from imupipe.synth.motion import SIT_TO_STAND, STAND_TO_SIT, Motion, nominal_joint_nodes, vhc_coefficients
from imupipe.synth.mounting import canonical_face
from imupipe.synth.trial import SynthTrial, generate_trial

_AXES = ("X", "Y", "Z")
_MVN_SEGMENT = {"shank": "RightLowerLeg", "thigh": "RightUpperLeg", "trunk": "T8", "arm": "RightUpperArm"}
_MVN_JOINT = {"ankle": "jRightAnkle", "knee": "jRightKnee", "hip": "jRightHip", "shoulder": "jRightShoulder"}


def _columns(trial: SynthTrial, dev: str) -> dict[str, np.ndarray]:
    s = trial.sensors[dev]
    cols: dict[str, np.ndarray] = {}
    groups = [("Acc", s.acc_in_sensor_mps2), ("Gyr", s.gyr_in_sensor_rad_s), ("Mag", s.mag_in_sensor_au)]
    if not trial.config.magnetometer:  # a 6-axis unit
        groups = groups[:2]
    for name, arr in groups:
        for j, ax in enumerate(_AXES):
            cols[f"{name}_{ax}"] = arr[s.kept, j]
    if s.onboard_quat_wxyz is not None:
        for j in range(4):
            cols[f"Quat_q{j}"] = s.onboard_quat_wxyz[s.kept, j]
    return cols


def angles_table(trial: SynthTrial) -> tuple[list[str], np.ndarray]:
    """Contract ``angles.csv`` header and (M, 9) rows on the common span (time 0 at the first common sample)."""
    frame = trial.angles_frame()
    return list(frame.columns), frame.to_numpy()


def _csv(header: list[str], data: np.ndarray) -> str:
    lines = [",".join(header)]
    lines.extend(",".join(f"{v:.7f}" for v in row) for row in data)
    return "\n".join(lines) + "\n"


def _config_json(cfg: SynthConfig) -> dict[str, Any]:
    d = dataclasses.asdict(cfg)
    if d["initial_posture"] == "standing":
        # Written only when not the default, so that a default trial's files (the bundled demo among them) stay
        # identical to those written before the field existed.
        del d["initial_posture"]
    d["sensors"] = [dataclasses.asdict(s) for s in cfg.sensors]
    return d


def truth_dict(trial: SynthTrial) -> dict[str, Any]:
    """Everything the generator knows, JSON-ready (units in the key names)."""
    cfg = trial.config
    mot = trial.motion
    coeff = lambda c: {j: [float(x) for x in c[i]] for i, j in enumerate(JOINTS)}  # noqa: E731
    nominal = {
        k: coeff(vhc_coefficients(nominal_joint_nodes(k), mot.generator))
        for k in (STAND_TO_SIT, SIT_TO_STAND)
    }
    c0 = int(np.flatnonzero(trial.common)[0])
    sensors = {}
    for dev, s in trial.sensors.items():
        spec = next(x for x in cfg.sensors if x.device_id == dev)
        sensors[dev] = {
            "segment": s.segment,
            "face": canonical_face(s.segment, spec.face),
            "upside_down": spec.upside_down,
            "side": cfg.side,
            "sensor_from_segment_quat_wxyz": s.sensor_from_segment_quat_wxyz.tolist(),
            "position_in_segment_m": s.position_in_segment_m.tolist(),
            "gyr_bias_rad_s_start": s.gyr_bias_rad_s[c0].tolist(),
            "gyr_bias_rad_s_mean": s.gyr_bias_rad_s[trial.common].mean(axis=0).tolist(),
            "acc_bias_mps2": s.acc_bias_mps2.tolist(),
            "rows": int(s.kept.sum()),
            "dropped_packets": int(
                (~s.kept[np.flatnonzero(s.kept)[0] : np.flatnonzero(s.kept)[-1] + 1]).sum()
            ),
            "first_counter": int(trial.counter[s.kept][0]),
            "last_counter": int(trial.counter[s.kept][-1]),
        }
    return {
        "phases": trial.phases(),
        "generator": mot.generator,
        "vhc": {
            "generator": mot.generator,
            "degree": 3,
            "phases": [
                {
                    "kind": t.kind,
                    "start_s": t.start_s,
                    "end_s": t.end_s,
                    "theta_range": sorted([t.theta_start, t.theta_end]),
                    "coefficients": coeff(t.coefficients),
                    "path_span_s": list(t.path_span_s),
                    "bumps": [
                        {
                            "role": b.role,
                            "start_s": b.start_s,
                            "end_s": b.end_s,
                            "joints_rad": dict(zip(JOINTS, b.joints_rad.tolist(), strict=True)),
                        }
                        for b in t.bumps
                    ],
                    "exact_joints": exact_joints(trial, i),
                }
                for i, t in enumerate(mot.transitions)
            ],
            "nominal_by_kind": nominal,
        },  # fmt: skip
        **events_dict(mot, trial.body, cfg.protocol),
        "scenario": {
            "protocol": cfg.protocol,
            "initial_posture": mot.initial_posture,
            "arm_strategy": cfg.arm_strategy,
            "rise_strategy": cfg.rise_strategy,
            "sit_overshoot": cfg.sit_overshoot,
            "side": cfg.side,
            "magnetometer": cfg.magnetometer,
            "standing_pose_rad": dict(zip(JOINTS, _standing(mot).tolist(), strict=True)),
        },
        "seated_poses_rad": {j: mot.seated_poses[:, i].tolist() for i, j in enumerate(JOINTS)},
        "heading_rad": trial.body.heading_rad,
        "global_frame": "NWU",
        "segment_lengths_m": trial.body.segment_lengths_m,
        "ankle_height_m": trial.body.ankle_height_m,
        "height_m": trial.body.height_m,
        "rate_hz": cfg.rate_hz,
        "seed": cfg.seed,
        "common_counter_range": [int(trial.counter[trial.common][0]), int(trial.counter[trial.common][-1])],
        "sensors": sensors,
        "noise": {
            "acc_noise_density_mps2_rthz": cfg.acc_noise_density_mps2_rthz,
            "gyr_noise_density_rad_s_rthz": cfg.gyr_noise_density_rad_s_rthz,
            "mag_noise_density_au_rthz": cfg.mag_noise_density_au_rthz,
            "gyr_bias_random_walk_rad_s_rts": cfg.gyr_bias_random_walk_rad_s_rts,
            "onboard_orientation_noise_rad": cfg.onboard_orientation_noise_rad,
        },
        "config": _config_json(cfg),
    }


def _standing(mot: Motion) -> np.ndarray:
    return np.zeros(4) if mot.standing_pose is None else mot.standing_pose


def exact_joints(trial: SynthTrial, index: int) -> list[str]:
    """The joints that follow transition ``index``'s VHC polynomials exactly over its whole interval: none with a
    bump (trunk lead, landing) or a turn-round overlap; not the shoulder under a support rule."""
    mot = trial.motion
    tr = mot.transitions[index]
    overlaps = any(o is not tr and o.start_s < tr.end_s and tr.start_s < o.end_s for o in mot.transitions)
    if tr.bumps or overlaps:
        return []
    return [j for j in JOINTS if not (j == "shoulder" and mot.arm_rule is not None)]


def _trial_toml(trial: SynthTrial) -> str:
    lines = [
        "# Generated by imupipe synth: the pipeline's [input] for this folder (paths relative to this file).",
        "[input]",
        'path = "."',
        f"rate_hz = {float(trial.config.rate_hz)}",
        "",
        "[input.sensors]",
    ]
    lines.extend(f'{dev} = "{s.segment}"' for dev, s in trial.sensors.items())
    return "\n".join(lines) + "\n"


def _write_mvnx(trial: SynthTrial, path: Path) -> None:
    from imupipe.io.mvnx import MvnxData, write_mvnx

    c = trial.common
    n = int(c.sum())
    data: dict[str, np.ndarray] = {}
    body_rot = trial.body.world_from_model
    orient = [trial.world_from_segment_quat_wxyz[s][c] for s in SEGMENTS]
    data["orientation"] = np.hstack(orient)
    # Segment origins (ankle, knee, hip, shoulder) from the joint angles, in the world.
    from imupipe.synth.kinematics import model_point

    pos = [body_rot.apply(model_point(trial.body, trial.q[c], s, np.zeros(3))) for s in SEGMENTS]
    data["position"] = np.hstack(pos)
    sens = list(trial.sensors.values())
    data["sensorOrientation"] = np.hstack([s.world_from_sensor_quat_wxyz[c] for s in sens])
    free = []
    for s in sens:
        rot = rotation_from_wxyz(s.world_from_sensor_quat_wxyz[c])
        free.append(rot.apply(s.acc_true_in_sensor_mps2[c]) - np.array([0.0, 0.0, GRAVITY_MPS2]))
    data["sensorFreeAcceleration"] = np.hstack(free)
    data["sensorMagneticField"] = np.hstack([s.mag_in_sensor_au[c] for s in sens])
    ja = np.zeros((n, 3 * len(JOINTS)))
    for i, j in enumerate(JOINTS):
        ja[:, 3 * i + 2] = np.degrees(ISB_SIGN[j] * trial.q[c, i])  # Euler ZXY: Z = flexion/extension
    data["jointAngle"] = ja
    identity = wxyz_from_rotation(Rotation.identity(len(SEGMENTS))).ravel()
    side = "Left" if trial.config.side == "left" else "Right"

    def named(text: str) -> str:
        return text.replace("Right", side)

    mvnx = MvnxData(
        frame_rate_hz=trial.config.rate_hz,
        segments=tuple(named(_MVN_SEGMENT[s]) for s in SEGMENTS),
        sensors=tuple(named(_MVN_SEGMENT[s.segment]) for s in sens),
        joints=tuple(named(_MVN_JOINT[j]) for j in JOINTS),
        time_ms=trial.time_s[c] * 1000.0,
        index=np.arange(n),
        tc=tuple("" for _ in range(n)),
        data=data,
        calibration={"identity": {"orientation": identity}},
        joint_connectors={
            named(_MVN_JOINT[j]): (named(a), named(b))
            for j, (a, b) in (
                ("ankle", ("RightLowerLeg/jRightAnkle", "RightFoot/jRightAnkle")),
                ("knee", ("RightUpperLeg/jRightKnee", "RightLowerLeg/jRightKnee")),
                ("hip", ("Pelvis/jRightHip", "RightUpperLeg/jRightHip")),
                ("shoulder", ("T8/jRightShoulder", "RightUpperArm/jRightShoulder")),
            )
        },
    )
    write_mvnx(path, mvnx)


def write_trial(
    trial: SynthTrial, out_dir: str | os.PathLike[str], *, mvnx: bool = False, prefix: str = "synth"
) -> Path:
    """Write the trial's MT Manager exports, ground truth and ``trial.toml`` into ``out_dir``; return it.

    Args:
        trial: From :func:`imupipe.synth.generate_trial`.
        out_dir: Folder to write (created if needed; existing files of the same names are replaced).
        mvnx: Also write ``<prefix>.mvnx`` (the true motion as MVN Analyze would export it).
        prefix: File-name prefix of the exports, ``<prefix>_<DeviceID>.txt``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for dev, s in trial.sensors.items():
        write_mt_export(
            out / f"{prefix}_{dev}.txt",
            device_id=dev,
            counter=trial.counter[s.kept],
            columns=_columns(trial, dev),
            rate_hz=trial.config.rate_hz,
        )
    header, data = angles_table(trial)
    write_text(out / "truth" / "angles.csv", _csv(header, data))
    write_json(out / "truth" / "truth.json", truth_dict(trial))
    write_text(out / "trial.toml", _trial_toml(trial))
    if mvnx:
        _write_mvnx(trial, out / f"{prefix}.mvnx")
    return out


def synthesize(
    out_dir: str | os.PathLike[str], *, seed: int | None = None, config: SynthConfig | None = None
) -> Path:
    """Generate and write a trial: ``config`` (default: the realistic :class:`SynthConfig`), its seed replaced by
    ``seed`` when given. This is ``imupipe synth -o DIR --seed N``."""
    cfg = config if config is not None else SynthConfig()
    if seed is not None:
        cfg = cfg.with_(seed=int(seed))
    return write_trial(generate_trial(cfg), out_dir)
