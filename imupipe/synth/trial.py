"""Generate a synthetic trial in memory: true motion, per-sensor truth and MTw-like signals.

Time base: one master grid of samples ``k`` at ``rate_hz``, shared by every sensor (Awinda: equal counters are the
same instant). ``time_s`` is 0 at the first sample common to all sensors' files (earlier samples are negative);
``common`` marks the samples every file contains (before dropped packets), the span ``read_trial`` synchronises.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from scipy.spatial.transform import Rotation

from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.rotations import rotation_from_wxyz, wxyz_from_rotation
from imupipe.synth import kinematics, motion, mounting, protocols, sensors, strategies
from imupipe.synth.config import SensorSpec, SynthConfig, SynthConfigError
from imupipe.synth.motion import Motion
from imupipe.synth.timeline import TimelineOptions, build_motion


@dataclass(frozen=True)
class SynthSensor:
    """One simulated MTw on the master grid, shape (N, ...); ``kept`` says which rows its file contains.

    Attributes:
        device_id, segment: Identity and the segment it is strapped to.
        sensor_from_segment_quat_wxyz: (4,) mounting rotation (segment -> sensor), scalar first.
        position_in_segment_m: (3,) nominal sensor origin in the segment frame [m].
        kept: (N,) True where the file has a row (inside its span and not dropped).
        acc_in_sensor_mps2, gyr_in_sensor_rad_s, mag_in_sensor_au: (N, 3) signals as written (with errors).
        acc_true_in_sensor_mps2, gyr_true_in_sensor_rad_s, mag_true_in_sensor_au: (N, 3) error-free signals.
            Specific force and angular rate are means over the interval (t_{k-1}, t_k] ending at the sample (the
            MTw's convention, see :mod:`imupipe.synth.sensors`); the magnetic field is instantaneous.
        world_from_sensor_quat_wxyz: (N, 4) true orientation (sensor -> world NWU), artefact included.
        onboard_quat_wxyz: (N, 4) the simulated on-board estimate (truth plus noise), or None.
        position_in_world_m: (N, 3) true sensor origin in the world (ankle above the world origin) [m].
        gyr_bias_rad_s: (N, 3) the true gyro bias; acc_bias_mps2: (3,) the constant accelerometer bias.
    """

    device_id: str
    segment: str
    sensor_from_segment_quat_wxyz: np.ndarray
    position_in_segment_m: np.ndarray
    kept: np.ndarray
    acc_in_sensor_mps2: np.ndarray
    gyr_in_sensor_rad_s: np.ndarray
    mag_in_sensor_au: np.ndarray
    acc_true_in_sensor_mps2: np.ndarray
    gyr_true_in_sensor_rad_s: np.ndarray
    mag_true_in_sensor_au: np.ndarray
    world_from_sensor_quat_wxyz: np.ndarray
    onboard_quat_wxyz: np.ndarray | None
    position_in_world_m: np.ndarray
    gyr_bias_rad_s: np.ndarray
    acc_bias_mps2: np.ndarray


@dataclass(frozen=True)
class SynthTrial:
    """A synthetic trial with its ground truth (joint angles follow ``imupipe.conventions``).

    Attributes:
        config: The config it was generated from.
        time_s: (N,) time [s], 0 at the first common sample. counter: (N,) unwrapped PacketCounter.
        common: (N,) True on the span all files cover.
        q, qd, qdd: (N, 4) true joint angles [ankle, knee, hip, shoulder] and derivatives [rad, /s, /s^2].
        segment_angles: (N, 4) true absolute angles [shank, thigh, trunk, arm] [rad].
        theta: (N,) the generator's value [rad].
        world_from_segment_quat_wxyz: segment -> (N, 4) true segment orientation in the world.
        body: Anthropometry and heading. motion: The timeline and VHC of every transition.
        sensors: Device ID -> :class:`SynthSensor` (config order).
    """

    config: SynthConfig
    time_s: np.ndarray
    counter: np.ndarray
    common: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    segment_angles: np.ndarray
    theta: np.ndarray
    world_from_segment_quat_wxyz: dict[str, np.ndarray]
    body: kinematics.Body
    motion: Motion
    sensors: dict[str, SynthSensor]

    @property
    def rate_hz(self) -> float:
        """Sample rate of the trial [Hz]."""
        return self.config.rate_hz

    def angles_frame(self) -> pd.DataFrame:
        """True angles on the common span as the contract's ``angles.csv`` table (``time_s`` then 8 names)."""
        c = self.common
        data = np.column_stack([self.time_s[c], self.q[c], self.segment_angles[c]])
        return pd.DataFrame(data, columns=["time_s", *JOINTS, *SEGMENTS])

    def phases(self) -> list[dict[str, object]]:
        """Contract ``phases.json`` entries: kind, start_s, end_s (common time base)."""
        return [{"kind": t.kind, "start_s": t.start_s, "end_s": t.end_s} for t in self.motion.transitions]


def _rng(seed: int, *stream: int) -> np.random.Generator:
    return np.random.default_rng([seed, *stream])


def _durations(cfg: SynthConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Durations (n_repetitions, 4) [s], seated-pose offsets (n_seated, 4) [rad], relative jitter (n, 4) [-]."""
    rng = _rng(cfg.seed, 1)
    nominal = np.array([cfg.stand_to_sit_s, cfg.seated_rest_s, cfg.sit_to_stand_s, cfg.standing_rest_s])
    jitter = rng.uniform(-cfg.duration_jitter, cfg.duration_jitter, size=(cfg.n_repetitions, 4))
    # A seated start has one seated rest more than repetitions (the initial one); drawn after the jitter, so the
    # durations of a seated start equal those of a standing start with the same seed.
    n_seated = cfg.n_repetitions + (1 if cfg.initial_posture == "seated" else 0)
    offsets = rng.standard_normal((n_seated, 4)) * cfg.amplitude_jitter_rad
    durations = nominal[None, :] * (1.0 + jitter)
    if cfg.duration_trend > 0:
        durations = durations * (1.0 + cfg.duration_trend * np.arange(cfg.n_repetitions))[:, None]
    scale = strategies.RISE_STYLES[cfg.rise_strategy].duration_scale
    if scale != 1.0:
        durations[:, 2] *= scale
    return durations, offsets, jitter


def _timeline_options(cfg: SynthConfig, body: kinematics.Body, jitter: np.ndarray) -> TimelineOptions:
    """The timeline's additions for ``cfg`` (none for the original layout)."""
    style = strategies.RISE_STYLES[cfg.rise_strategy]
    nodes = None
    if cfg.arm_strategy != "arms_along_trunk" or cfg.rise_strategy != "standard":
        nodes = {
            k: strategies.strategy_joint_nodes(k, cfg.arm_strategy, cfg.rise_strategy)
            for k in (motion.STAND_TO_SIT, motion.SIT_TO_STAND)
        }
    overlap = None
    if cfg.turn_overlap_s > 0:  # the standing rest's jitter column varies the overlap (that rest is 0)
        overlap = cfg.turn_overlap_s * (1.0 + jitter[:, 3])
    landing = None
    if cfg.sit_overshoot > 0:
        scale = cfg.sit_overshoot

        def landing(pose: np.ndarray) -> np.ndarray:
            return strategies.landing_overshoot(body, pose, scale)

    window = protocols.TEST_WINDOW_S.get(cfg.protocol)
    return TimelineOptions(
        nodes_by_kind=nodes,
        turn_overlap_s=overlap,
        final_rest_s=cfg.final_rest_s,
        window_s=window,
        trunk_lead_s=style.trunk_lead_s,
        trunk_lead_rad=style.trunk_lead_rad,
        landing=landing,
        landing_lead_fraction=strategies.LANDING_LEAD_FRACTION,
        landing_settle_s=strategies.LANDING_SETTLE_S,
    )


class _SensorMotion:
    """The true motion of one sensor (segment motion, mount, skin-motion artefacts) at arbitrary times."""

    def __init__(
        self,
        mot: Motion,
        body: kinematics.Body,
        segment: str,
        sensor_from_segment: Rotation,
        position_in_segment_m: np.ndarray,
        artefact_axes_rad: np.ndarray,
        artefact_dirs_m: np.ndarray,
    ) -> None:
        self._mot, self._body, self._segment = mot, body, segment
        self._segment_from_sensor = sensor_from_segment.inv()
        self._r0 = position_in_segment_m
        self._axes, self._dirs = artefact_axes_rad, artefact_dirs_m
        trs = mot.transitions
        self._overlapping = any(b.start_s < a.end_s for a, b in zip(trs[:-1], trs[1:], strict=True))

    def _summed_artefacts(self, time_s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Artefact rotation vector and displacement (with its derivatives), each (N, 3), summed over the
        transitions, so that two overlapping transitions (a standing turn-round) hand over smoothly."""
        rotvec = np.zeros((np.size(time_s), 3))
        b, db, ddb = np.zeros_like(rotvec), np.zeros_like(rotvec), np.zeros_like(rotvec)
        for i, tr in enumerate(self._mot.transitions):
            g, dg, ddg = motion.bump_profile(time_s, tr.start_s, tr.end_s)
            rotvec += g[:, None] * self._axes[i]
            b += g[:, None] * self._dirs[i]
            db += dg[:, None] * self._dirs[i]
            ddb += ddg[:, None] * self._dirs[i]
        return rotvec, b, db, ddb

    def _state(self, time_s: np.ndarray) -> tuple[Rotation, np.ndarray, np.ndarray]:
        """world_from_sensor, position and acceleration (N, 3) of the sensor origin in the world."""
        q, qd, qdd, _ = self._mot.evaluate(time_s)
        seg = kinematics.chain_motion(self._body, q, qd, qdd)[self._segment]
        if self._overlapping:
            rotvec, b, db, ddb = self._summed_artefacts(time_s)
        else:
            bump_idx, g, dg, ddg = motion.transition_bump(self._mot, time_s)
            active = bump_idx >= 0
            sel = np.where(active, bump_idx, 0)
            rot_dir = np.where(active[:, None], self._axes[sel], 0.0)
            tr_dir = np.where(active[:, None], self._dirs[sel], 0.0)
            b, db, ddb = tr_dir * g[:, None], tr_dir * dg[:, None], tr_dir * ddg[:, None]
            rotvec = rot_dir * g[:, None]
        pos, _vel, acc_world = kinematics.point_motion(self._body, seg, self._r0[None, :] + b, db, ddb)
        artefact = Rotation.from_rotvec(rotvec)
        world_from_sensor = (
            kinematics.world_from_segment(self._body, seg) * artefact * self._segment_from_sensor
        )
        return world_from_sensor, pos, acc_world

    def __call__(self, time_s: np.ndarray) -> tuple[Rotation, np.ndarray]:
        world_from_sensor, _pos, acc_world = self._state(time_s)
        return world_from_sensor, acc_world

    def position_in_world_m(self, time_s: np.ndarray) -> np.ndarray:
        return self._state(time_s)[1]


def _mount(
    cfg: SynthConfig, spec: SensorSpec, body: kinematics.Body, rng: np.random.Generator
) -> tuple[Rotation, np.ndarray]:
    """sensor_from_segment and the sensor origin (3,) in the segment frame [m] of one sensor: the explicit
    rotation / position of its spec, else its face's (:mod:`imupipe.synth.mounting`), the rotation tilted by a
    random rotation of ``mount_tilt_rad``."""
    if spec.sensor_from_segment_quat_wxyz is not None:
        s_from_seg = rotation_from_wxyz(np.asarray(spec.sensor_from_segment_quat_wxyz, dtype=float))
    else:
        tilt = Rotation.from_rotvec(sensors.random_unit_vectors(rng, 1)[0] * cfg.mount_tilt_rad)
        s_from_seg = tilt * mounting.mount_rotation(spec.segment, spec.face, cfg.side, spec.upside_down)
    length = body.segment_lengths_m[spec.segment]
    if spec.position_in_segment is not None:
        x, y, frac = spec.position_in_segment
        return s_from_seg, np.array([x, y, frac * length])
    return s_from_seg, mounting.mount_position(spec.segment, spec.face, cfg.side, length)


def generate_trial(cfg: SynthConfig) -> SynthTrial:
    """Simulate the trial described by ``cfg`` (deterministic for a given config and seed).

    Raises:
        SynthConfigError: When the timeline cannot be laid out (a generator that is not monotonic along a path,
            too few repetitions to fill the 30-s window).
    """
    dt_s = 1.0 / cfg.rate_hz
    heading = cfg.heading_rad
    if heading is None:
        heading = float(_rng(cfg.seed, 3).uniform(-np.pi, np.pi))
    body = kinematics.make_body(cfg.height_m, heading)
    durations, offsets, jitter = _durations(cfg)
    try:
        mot = build_motion(
            generator=cfg.generator,
            initial_standing_s=cfg.initial_standing_s,
            initial_posture=cfg.initial_posture,
            durations_s=durations,
            seated_offsets_rad=offsets,
            options=_timeline_options(cfg, body, jitter),
        )
    except ValueError as err:  # a config the timeline cannot lay out
        raise SynthConfigError(f"invalid SynthConfig: {err}") from err
    nominal_seated = strategies.strategy_joint_nodes(
        motion.STAND_TO_SIT, cfg.arm_strategy, cfg.rise_strategy
    )[-1]
    support = strategies.arm_support(body, cfg.arm_strategy, nominal_seated)
    if support is not None:
        mot = replace(mot, arm_rule=support)
    rng_edges = _rng(cfg.seed, 2)
    n_sens = len(cfg.sensors)
    starts = rng_edges.integers(0, cfg.edge_jitter_samples + 1, size=n_sens)
    tails = rng_edges.integers(0, cfg.edge_jitter_samples + 1, size=n_sens)
    k0 = int(starts.max())
    n_common = int(np.floor(mot.end_s * cfg.rate_hz + 1e-9)) + 1
    n = k0 + n_common + int(tails.max())
    ends = n - 1 - tails
    k = np.arange(n)
    time_s = (k - k0) * dt_s
    common = (k >= k0) & (k <= int(ends.min()))

    q, qd, qdd, theta = mot.evaluate(time_s)
    chain = kinematics.chain_motion(body, q, qd, qdd)
    w_from_seg = {s: kinematics.world_from_segment(body, chain[s]) for s in SEGMENTS}

    world_dipole = body.world_from_model.apply(np.asarray(cfg.chair_dipole_in_model_m))
    earth = sensors.earth_field_in_world(cfg.mag_dip_rad)
    out: dict[str, SynthSensor] = {}
    for i, spec in enumerate(cfg.sensors):
        rng_mount = _rng(cfg.seed, 10, i)
        s_from_seg, r0 = _mount(cfg, spec, body, rng_mount)

        # Skin-motion artefacts: per transition a random axis/direction, shaped by the transition's bump.
        rng_art = _rng(cfg.seed, 20, i)
        n_tr = max(len(mot.transitions), 1)
        axes = sensors.random_unit_vectors(rng_art, n_tr) * cfg.artefact_rotation_rad
        dirs = sensors.random_unit_vectors(rng_art, n_tr) * cfg.artefact_translation_m
        motion_of_sensor = _SensorMotion(mot, body, spec.segment, s_from_seg, r0, axes, dirs)
        w_from_s, acc_true, gyr_true = sensors.ideal_readings(motion_of_sensor, time_s, dt_s)
        pos = motion_of_sensor.position_in_world_m(time_s)
        field = earth[None, :] + sensors.dipole_field_in_world(
            pos, world_dipole, cfg.mag_disturbance_au, cfg.mag_disturbance_ref_m
        )
        mag_true = w_from_s.inv().apply(field)

        rng_err = _rng(cfg.seed, 30, i)
        sq = np.sqrt(cfg.rate_hz)
        gyr_bias = sensors.bias_walk(
            rng_err, n, dt_s, cfg.gyr_bias_std_rad_s, cfg.gyr_bias_random_walk_rad_s_rts
        )
        acc_bias = rng_err.standard_normal(3) * cfg.acc_bias_std_mps2
        acc = acc_true + acc_bias + rng_err.standard_normal((n, 3)) * cfg.acc_noise_density_mps2_rthz * sq
        gyr = gyr_true + gyr_bias + rng_err.standard_normal((n, 3)) * cfg.gyr_noise_density_rad_s_rthz * sq
        mag = mag_true + rng_err.standard_normal((n, 3)) * cfg.mag_noise_density_au_rthz * sq
        onboard = None
        if cfg.onboard_orientation:
            noise = Rotation.from_rotvec(rng_err.standard_normal((n, 3)) * cfg.onboard_orientation_noise_rad)
            onboard = wxyz_from_rotation(w_from_s * noise)

        kept = (k >= starts[i]) & (k <= ends[i])
        span = np.flatnonzero(kept)
        drops = sensors.dropped_rows(
            _rng(cfg.seed, 40, i), span.size, cfg.rate_hz, cfg.drop_bursts_per_s, cfg.drop_burst_mean_samples
        )
        kept[span[drops]] = False
        out[spec.device_id] = SynthSensor(
            device_id=spec.device_id,
            segment=spec.segment,
            sensor_from_segment_quat_wxyz=wxyz_from_rotation(s_from_seg),
            position_in_segment_m=r0,
            kept=kept,
            acc_in_sensor_mps2=acc,
            gyr_in_sensor_rad_s=gyr,
            mag_in_sensor_au=mag,
            acc_true_in_sensor_mps2=acc_true,
            gyr_true_in_sensor_rad_s=gyr_true,
            mag_true_in_sensor_au=mag_true,
            world_from_sensor_quat_wxyz=wxyz_from_rotation(w_from_s),
            onboard_quat_wxyz=onboard,
            position_in_world_m=pos,
            gyr_bias_rad_s=gyr_bias,
            acc_bias_mps2=acc_bias,
        )
    return SynthTrial(
        config=cfg,
        time_s=time_s,
        counter=cfg.counter_start + k.astype(np.int64),
        common=common,
        q=q,
        qd=qd,
        qdd=qdd,
        segment_angles=np.cumsum(q, axis=1),
        theta=theta,
        world_from_segment_quat_wxyz={s: wxyz_from_rotation(w_from_seg[s]) for s in SEGMENTS},
        body=body,
        motion=mot,
        sensors=out,
    )
