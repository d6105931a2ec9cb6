"""Configuration of a synthetic sit-to-stand trial: timing, body, sensors, error sources (all SI units).

Every field states its unit, what zero/None means and a typical value. :data:`CLEAN` is the preset without any
error source (no noise, bias, artefact, disturbance, drops, no start/end jitter), for physics tests.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from imupipe.constants import GRAVITY_MPS2
from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.errors import ConfigError
from imupipe.synth.mounting import DEFAULT_FACE, FACES, SIDES, canonical_face
from imupipe.synth.strategies import ARM_STRATEGIES, RISE_STRATEGIES, RISE_STYLES

#: Coordinate names a motion generator may be (joints first, then segments).
COORDINATE_NAMES: tuple[str, ...] = (*JOINTS, *SEGMENTS)

#: Postures a trial may start in (``SynthConfig.initial_posture``).
INITIAL_POSTURES: tuple[str, ...] = ("standing", "seated")

#: Test protocols (``SynthConfig.protocol``; timing presets and rules in :mod:`imupipe.synth.protocols`).
PROTOCOL_NAMES: tuple[str, ...] = ("standard", "continuous", "5xSTS", "30s_chair_stand")

#: Default device ID of the sensor on each segment (8 hex digits, like MTw Awinda IDs).
DEFAULT_DEVICE_IDS: dict[str, str] = {
    "shank": "00B4A1C2",
    "thigh": "00B4A1D7",
    "trunk": "00B4A1E3",
    "arm": "00B4A1F0",
}
#: Default mounting position of each sensor in its segment frame, as (x anterior, y left, z along) with z given
#: as a FRACTION of the segment length from the proximal-to-the-foot joint (ankle, knee, hip; for the arm, from
#: the shoulder downwards, hence negative). x, y in [m] (skin surface: shin anterior, thigh and arm lateral on the
#: right side, trunk on the lower back): the default faces of :mod:`imupipe.synth.mounting`.
DEFAULT_MOUNT_POSITION: dict[str, tuple[float, float, float]] = {
    s: FACES[s][DEFAULT_FACE[s]][0] for s in SEGMENTS
}


@dataclass(frozen=True)
class SensorSpec:
    """One simulated IMU strapped to one segment.

    Attributes:
        segment: ``shank``, ``thigh``, ``trunk`` or ``arm``.
        device_id: 8 hex digits, written into the file name ``<prefix>_<device_id>.txt``.
        sensor_from_segment_quat_wxyz: Mounting rotation (segment frame -> sensor frame), scalar first. None: the
            segment's nominal MTw placement (sensor x along the segment, z out of the skin) tilted by a random
            rotation of ``SynthConfig.mount_tilt_rad``.
        position_in_segment: (x [m], y [m], z [fraction of segment length]) of the sensor origin in the segment
            frame (see :data:`DEFAULT_MOUNT_POSITION`). None: that default, or the face's position when ``face``
            is given (mirrored on the left side).
        face: Skin face the sensor lies on (:data:`imupipe.synth.mounting.FACES`: ``anterior``, ``posterior``,
            ``lateral``, ``medial``; ``sternum`` / ``lower_back`` on the trunk). None: the original placement
            (shin, lateral thigh, lower back, lateral arm). Ignored for the rotation when
            ``sensor_from_segment_quat_wxyz`` is given.
        upside_down: The sensor's x axis points away from the trunk along the segment instead of towards it (a
            half turn about the skin normal). Typical False.
    """

    segment: str
    device_id: str
    sensor_from_segment_quat_wxyz: tuple[float, float, float, float] | None = None
    position_in_segment: tuple[float, float, float] | None = None
    face: str | None = None
    upside_down: bool = False


def default_sensors(segments: tuple[str, ...] = SEGMENTS) -> tuple[SensorSpec, ...]:
    """One :class:`SensorSpec` per segment in ``segments`` with the default device IDs."""
    return tuple(SensorSpec(segment=s, device_id=DEFAULT_DEVICE_IDS[s]) for s in segments)


@dataclass(frozen=True)
class SynthConfig:
    """Everything that defines a synthetic trial; the same config and seed give the same trial, bit for bit.

    Timing (durations [s]; each repetition's are multiplied by ``1 + U(-jitter, jitter)``):
        seed: Seed of every random draw (mounts, jitter, noise, bias, artefacts, drops). Typical 0.
        rate_hz: Sample rate of the simulated MTw [Hz]. Typical 100.
        n_repetitions: Cycles of stand-to-sit, seated rest, sit-to-stand, standing rest. Typical 3.
        initial_standing_s: Static rest before the first transition [s] (>= 3 for calibration): standing, or
            seated when ``initial_posture`` is ``"seated"``. Typical 5.
        initial_posture: ``"standing"`` (default): the trial starts standing and each repetition is stand-to-sit,
            seated rest, sit-to-stand, standing rest. ``"seated"``: it starts seated (as real recordings often
            do) and each repetition is sit-to-stand, standing rest, stand-to-sit, seated rest, so the trial also
            ends seated; there is one seated pose more than repetitions (the initial one).
        stand_to_sit_s, seated_rest_s, sit_to_stand_s, standing_rest_s: Nominal phase durations [s].
        duration_jitter: Relative jitter of each duration [-]; 0 = identical repetitions. Typical 0.1.
        amplitude_jitter_rad: Std of the per-repetition change of the seated pose (every joint) [rad]; 0 = the
            nominal pose every time. Typical 0.03.
        edge_jitter_samples: Each sensor's file starts up to this many samples after the first and ends up to this
            many before the last simulated sample (sensors never start together) [samples]. Typical 10.

    Body and motion:
        height_m: Body height for the anthropometry (segment lengths, Winter's fractions) [m]. Typical 1.75.
        heading_rad: Yaw of the subject's forward direction in the world (NWU: 0 = facing magnetic north, +pi/2 =
            facing west) [rad]. None: drawn uniformly from the seed.
        generator: The coordinate whose value is θ (``thigh``, ``knee``, any joint or segment name).
        sensors: The simulated IMUs (configurable subset of segments).
        mount_tilt_rad: Size of the random tilt added to the nominal mounting of sensors without an explicit
            rotation [rad]; 0 = nominal placement. Typical 0.2.

    Error sources (0 disables each):
        acc_noise_density_mps2_rthz: Accelerometer white noise density [m/s^2/sqrt(Hz)]; the per-sample std is
            density * sqrt(rate_hz). MTw: 200 ug/sqrt(Hz) = 1.96e-3.
        gyr_noise_density_rad_s_rthz: Gyroscope white noise density [rad/s/sqrt(Hz)]. MTw: 0.01 deg/s/sqrt(Hz).
        mag_noise_density_au_rthz: Magnetometer white noise density [a.u./sqrt(Hz)] (field norm ~1). Typical 5e-4.
        gyr_bias_std_rad_s: Std of each sensor's constant gyro bias per axis [rad/s]. Typical 0.2 deg/s.
        gyr_bias_random_walk_rad_s_rts: Bias random walk density [rad/s/sqrt(s)]. Typical 1e-4.
        acc_bias_std_mps2: Std of each sensor's constant accelerometer bias per axis [m/s^2]. Typical 0.02.
        artefact_rotation_rad: Peak extra rotation of a sensor relative to its segment during each transition
            (skin/strap motion, a bump that follows the segment's speed and vanishes at rest) [rad]. Typical 0.03.
        artefact_translation_m: Peak extra displacement of the sensor in the segment frame [m]. Typical 0.005.
        mag_dip_rad: Inclination of the Earth's field below the horizontal [rad] (the field points north and down
            in NWU). Typical 70 deg (Scandinavia).
        mag_disturbance_au: Field of the chair's dipole at ``mag_disturbance_ref_m`` from it [a.u.]; falls off with
            the cube of the distance. Typical 0.3.
        mag_disturbance_ref_m: Reference distance of the dipole strength [m]. Typical 0.25.
        chair_dipole_in_model_m: Dipole position (x anterior, y left, z up from the floor) in the subject's
            sagittal frame with the ankle at the origin on the floor [m]: under the seat.
        drop_bursts_per_s: Rate of dropped-packet bursts per sensor [1/s]; 0 = no drops. Typical 0.3.
        drop_burst_mean_samples: Mean burst length (geometric) [samples]. Typical 3.
        counter_start: PacketCounter of the first simulated sample (16-bit, wraps after 65535). Typical 64500.
        onboard_orientation: Write the sensor's own orientation (``Quat_q0..q3``, the truth plus noise).
        onboard_orientation_noise_rad: Std of the on-board orientation error per axis [rad]. Typical 0.01.

    Protocols, movement strategies, devices (opt-in; the defaults are the original trial, bit for bit):
        protocol: ``"standard"`` (rests between transitions), ``"continuous"``, ``"5xSTS"`` (five rises, seated
            start and end; the truth gives the total time) or ``"30s_chair_stand"`` (rises until 30 s after the
            first movement, then a last sit; the truth gives the count). The protocol's rules only: its typical
            timing comes with :func:`imupipe.synth.protocols.apply_protocol` or a preset.
        turn_overlap_s: At each standing turn-round, the sit-down starts this long before the rise ends, so the
            body never comes to rest standing [s] (needs ``standing_rest_s`` = 0). 0 = the rise ends before the
            sit-down begins. Typical 0.15 in a 5xSTS.
        final_rest_s: Rest after the last transition [s]. None: the last repetition's own rest. Typical 3.
        duration_trend: Relative lengthening of every duration per repetition (fatigue): repetition r lasts
            ``1 + duration_trend * r`` times its drawn duration [-]. 0 = none. Typical 0.02.
        arm_strategy: ``"arms_along_trunk"`` (original), ``"arms_crossed"`` (arms folded on the chest: the
            shoulder joint is constant, the arm follows the trunk), ``"arms_forward"`` (the arms swing forward up
            to about 100 deg of shoulder flexion in the rise), ``"hands_on_thighs"`` or ``"armrests"`` (the hand
            rests on the thigh / the armrest whenever it is within reach; :mod:`imupipe.synth.strategies`).
        rise_strategy: ``"standard"`` (original), ``"momentum"`` (fast rise, little trunk lean) or
            ``"quasi_static"`` (slow rise, the trunk leans far forward before the thigh leaves the seat).
        sit_overshoot: Scale of the landing overshoot of every sit-down [-]: the hip sinks into the seat
            (2 cm at 1), the trunk rocks back and the shank forward beyond their seated angles, then everything
            settles back, so no single joint is monotone over the sit. 0 = none. Typical 1.
        side: Body side the sensors are on, ``"right"`` (default) or ``"left"`` (positions and lateral/medial
            faces mirrored).
        magnetometer: False: 6-axis units, the exports have no ``Mag_*`` columns. Typical True (MTw).
    """

    seed: int = 0
    rate_hz: float = 100.0
    n_repetitions: int = 3
    initial_standing_s: float = 5.0
    initial_posture: str = "standing"
    stand_to_sit_s: float = 2.5
    seated_rest_s: float = 3.5
    sit_to_stand_s: float = 2.2
    standing_rest_s: float = 3.5
    duration_jitter: float = 0.1
    amplitude_jitter_rad: float = 0.03
    edge_jitter_samples: int = 10
    height_m: float = 1.75
    heading_rad: float | None = None
    generator: str = "thigh"
    sensors: tuple[SensorSpec, ...] = field(default_factory=default_sensors)
    mount_tilt_rad: float = 0.2
    acc_noise_density_mps2_rthz: float = 200e-6 * GRAVITY_MPS2  # 200 ug/sqrt(Hz) in the synthetic world's g
    gyr_noise_density_rad_s_rthz: float = math.radians(0.01)
    mag_noise_density_au_rthz: float = 5e-4
    gyr_bias_std_rad_s: float = math.radians(0.2)
    gyr_bias_random_walk_rad_s_rts: float = 1e-4
    acc_bias_std_mps2: float = 0.02
    artefact_rotation_rad: float = 0.03
    artefact_translation_m: float = 0.005
    mag_dip_rad: float = math.radians(70.0)
    mag_disturbance_au: float = 0.3
    mag_disturbance_ref_m: float = 0.25
    chair_dipole_in_model_m: tuple[float, float, float] = (-0.25, 0.0, 0.40)
    drop_bursts_per_s: float = 0.3
    drop_burst_mean_samples: float = 3.0
    counter_start: int = 64500
    onboard_orientation: bool = True
    onboard_orientation_noise_rad: float = 0.01
    protocol: str = "standard"
    turn_overlap_s: float = 0.0
    final_rest_s: float | None = None
    duration_trend: float = 0.0
    arm_strategy: str = "arms_along_trunk"
    rise_strategy: str = "standard"
    sit_overshoot: float = 0.0
    side: str = "right"
    magnetometer: bool = True

    def __post_init__(self) -> None:
        problems = _timing_problems(self) + _option_problems(self)
        if self.generator not in COORDINATE_NAMES:
            problems.append(f"generator must be one of {COORDINATE_NAMES}, got {self.generator!r}")
        if not 0 <= self.counter_start <= 65535:
            problems.append(f"counter_start must be in [0, 65535], got {self.counter_start}")
        segs = [s.segment for s in self.sensors]
        if any(s not in SEGMENTS for s in segs) or len(set(segs)) != len(segs) or not segs:
            problems.append(f"sensors must name distinct segments among {SEGMENTS}, got {segs}")
        ids = [s.device_id for s in self.sensors]
        if len(set(ids)) != len(ids) or any(len(i) != 8 or not _is_hex(i) for i in ids):
            problems.append(f"sensor device IDs must be distinct 8-digit hex strings, got {ids}")
        if problems:
            raise SynthConfigError("invalid SynthConfig: " + "; ".join(problems))

    def with_(self, **changes: object) -> SynthConfig:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)  # type: ignore[arg-type]


class SynthConfigError(ConfigError, ValueError):
    """An invalid :class:`SynthConfig` (a ``ValueError`` for library callers, exit 2 on the command line)."""


def _timing_problems(cfg: SynthConfig) -> list[str]:
    problems = []
    if cfg.rate_hz <= 0:
        problems.append(f"rate_hz must be > 0, got {cfg.rate_hz}")
    if cfg.n_repetitions < 0:
        problems.append(f"n_repetitions must be >= 0, got {cfg.n_repetitions}")
    if cfg.initial_standing_s < 0.5:
        problems.append(f"initial_standing_s must be >= 0.5, got {cfg.initial_standing_s}")
    if cfg.initial_posture not in INITIAL_POSTURES:
        problems.append(f"initial_posture must be one of {INITIAL_POSTURES}, got {cfg.initial_posture!r}")
    for name in ("stand_to_sit_s", "sit_to_stand_s"):
        if getattr(cfg, name) <= 0:
            problems.append(f"{name} must be > 0, got {getattr(cfg, name)}")
    for name in ("seated_rest_s", "standing_rest_s"):
        if getattr(cfg, name) < 0:
            problems.append(f"{name} must be >= 0, got {getattr(cfg, name)}")
    if not 0 <= cfg.duration_jitter < 0.5:
        problems.append(f"duration_jitter must be in [0, 0.5), got {cfg.duration_jitter}")
    rise_scale = RISE_STYLES[cfg.rise_strategy].duration_scale if cfg.rise_strategy in RISE_STYLES else 1.0
    shortest = min(cfg.stand_to_sit_s, cfg.sit_to_stand_s * rise_scale) * (1.0 - cfg.duration_jitter)
    if not 0 <= cfg.turn_overlap_s < 0.5 * shortest:
        problems.append(
            f"turn_overlap_s must be in [0, {0.5 * shortest:.3g}) (half the shortest transition), "
            f"got {cfg.turn_overlap_s}"
        )
    elif cfg.turn_overlap_s > 0 and cfg.standing_rest_s != 0:
        problems.append(f"turn_overlap_s > 0 needs standing_rest_s = 0, got {cfg.standing_rest_s}")
    if cfg.final_rest_s is not None and cfg.final_rest_s < 0:
        problems.append(f"final_rest_s must be >= 0 or None, got {cfg.final_rest_s}")
    if not 0 <= cfg.duration_trend <= 0.1:
        problems.append(f"duration_trend must be in [0, 0.1], got {cfg.duration_trend}")
    return problems


def _option_problems(cfg: SynthConfig) -> list[str]:
    problems = []
    if cfg.protocol not in PROTOCOL_NAMES:
        problems.append(f"protocol must be one of {PROTOCOL_NAMES}, got {cfg.protocol!r}")
    if cfg.protocol in ("5xSTS", "30s_chair_stand") and cfg.initial_posture != "seated":
        problems.append(f"protocol {cfg.protocol} starts seated: initial_posture must be 'seated'")
    if cfg.protocol == "5xSTS" and cfg.n_repetitions != 5:
        problems.append(f"protocol 5xSTS has 5 repetitions, got n_repetitions = {cfg.n_repetitions}")
    if cfg.arm_strategy not in ARM_STRATEGIES:
        problems.append(f"arm_strategy must be one of {ARM_STRATEGIES}, got {cfg.arm_strategy!r}")
    if cfg.rise_strategy not in RISE_STRATEGIES:
        problems.append(f"rise_strategy must be one of {RISE_STRATEGIES}, got {cfg.rise_strategy!r}")
    if not 1.0 <= cfg.height_m <= 2.3:
        problems.append(f"height_m must be in [1.0, 2.3], got {cfg.height_m}")
    if not 0 <= cfg.sit_overshoot <= 2:
        problems.append(f"sit_overshoot must be in [0, 2], got {cfg.sit_overshoot}")
    if cfg.side not in SIDES:
        problems.append(f"side must be one of {SIDES}, got {cfg.side!r}")
    for spec in cfg.sensors:
        if spec.segment in SEGMENTS:
            try:
                canonical_face(spec.segment, spec.face)
            except ValueError as err:
                problems.append(f"sensors: {err}")
    return problems


def _is_hex(text: str) -> bool:
    try:
        int(text, 16)
    except ValueError:
        return False
    return True


#: No error source at all: exact signals, every sample kept, sensors spanning the same samples.
CLEAN = SynthConfig(
    duration_jitter=0.0,
    amplitude_jitter_rad=0.0,
    edge_jitter_samples=0,
    heading_rad=0.7,
    mount_tilt_rad=0.2,
    acc_noise_density_mps2_rthz=0.0,
    gyr_noise_density_rad_s_rthz=0.0,
    mag_noise_density_au_rthz=0.0,
    gyr_bias_std_rad_s=0.0,
    gyr_bias_random_walk_rad_s_rts=0.0,
    acc_bias_std_mps2=0.0,
    artefact_rotation_rad=0.0,
    artefact_translation_m=0.0,
    mag_disturbance_au=0.0,
    drop_bursts_per_s=0.0,
    onboard_orientation_noise_rad=0.0,
)
