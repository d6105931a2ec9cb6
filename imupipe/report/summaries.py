"""Each stage's summary as a typed record: what the run table, the report and ``summary.json`` show.

One frozen dataclass per stage. The fields the report reads are typed; the documents a library already writes
as JSON (the recording's :func:`imupipe.io.trial.summarise`, the data-quality checks, the calibration evidence)
are kept whole as mappings and passed through to ``summary.json`` unchanged. :meth:`Summary.to_json` gives the
stage's ``summary.json`` entry exactly as the stages wrote it as a dict before these types (same keys, same
order, same values); headline keys that a stage leaves out when they do not apply are left out here too.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from imupipe.report.status import Summary

if TYPE_CHECKING:
    from imupipe.motion.generator import GeneratorChoice
    from imupipe.motion.phases import PhasesResult
    from imupipe.vhc.fit import VhcResult


def _given(**values: Any) -> dict[str, Any]:
    """The items whose value is not None, in order."""
    return {k: v for k, v in values.items() if v is not None}


@dataclass(frozen=True)
class SensorLine:
    """One sensor of the recording as the report lists it."""

    device_id: str
    segment: str | None
    rows: int
    dropped_packets: int


@dataclass(frozen=True)
class IngestSummary(Summary):
    """The recording: sensors, rate, samples, dropped packets and masked rows.

    Attributes:
        recording: :func:`imupipe.io.trial.summarise` of the trial (``imupipe ingest --json``), kept whole.
        sensors: How many sensors. rate_hz: The common rate [Hz]. samples: Samples of the common time base.
        dropped_packets, masked_rows: Over every sensor.
        rate_source: Where the rate came from. global_frame: The trial's world frame (``NWU``, ``ENU``).
        duration_s: Of the common time base [s].
        sensor_lines: One per sensor, in the recording's order.
    """

    recording: Mapping[str, Any]
    sensors: int
    rate_hz: float
    samples: int
    dropped_packets: int
    masked_rows: int
    rate_source: str
    global_frame: str
    duration_s: float
    sensor_lines: tuple[SensorLine, ...] = ()

    @classmethod
    def from_recording(cls, recording: Mapping[str, Any], sensors: int) -> IngestSummary:
        """From :func:`imupipe.io.trial.summarise` (the one place its keys are read) and the trial's number of
        sensors."""
        lines = tuple(
            SensorLine(s["device_id"], s.get("segment"), int(s["rows"]), int(s["dropped_packets"]))
            for s in recording.get("sensors", [])
        )
        return cls(
            recording=recording,
            sensors=sensors,
            rate_hz=recording["rate_hz"],
            samples=int(recording["n_samples"]),
            dropped_packets=int(recording["dropped_packets"]),
            masked_rows=int(recording["masked_rows"]),
            rate_source=str(recording["rate_source"]),
            global_frame=str(recording["global_frame"]),
            duration_s=float(recording["duration_s"]),
            sensor_lines=lines,
        )

    def headline(self) -> dict[str, Any]:
        """Sensors, rate, samples, dropped packets, masked rows."""
        return {
            "sensors": self.sensors,
            "rate_hz": self.rate_hz,
            "samples": self.samples,
            "dropped_packets": self.dropped_packets,
            "masked_rows": self.masked_rows,
        }

    def to_json(self) -> dict[str, Any]:
        """The recording's summary, then the headline."""
        return {**self.recording, "headline": self.headline()}

    @property
    def warnings(self) -> tuple[str, ...]:
        """File and frame disagreements found while reading."""
        return tuple(self.recording.get("warnings", []) or [])


@dataclass(frozen=True)
class FusionSummary(Summary):
    """The fused orientations and the data-quality checks.

    Attributes:
        sensor_stats: Per device ID the filter's statistics (innovations, gated fractions; JSON-ready).
        mode: ``fusion.mode``.
        quality: :meth:`imupipe.quality.QualityReport.summary`, kept whole (``enabled``, ``sensors``...).
        quality_warnings: The data-quality warnings.
        rows_without_orientation: Samples at which some sensor has no orientation (left out of the .sto).
        max_acc_gated_fraction, max_mag_gated_fraction: Largest fraction of a sensor's samples at which the
            accelerometer / magnetometer update was gated [-]; None when no sensor reports one.
    """

    sensor_stats: Mapping[str, Any]
    mode: str
    quality: Mapping[str, Any]
    quality_warnings: tuple[str, ...] = ()
    rows_without_orientation: int = 0
    max_acc_gated_fraction: float | None = None
    max_mag_gated_fraction: float | None = None

    @classmethod
    def from_stats(
        cls,
        sensor_stats: Mapping[str, Any],
        mode: str,
        quality: Any,
        rows_without_orientation: int,
    ) -> FusionSummary:
        """The summary of a fusion run.

        Args:
            sensor_stats: Per device ID the filter's statistics, JSON-ready.
            mode: ``fusion.mode``.
            quality: The :class:`imupipe.quality.QualityReport` (its ``summary()`` and ``warnings``).
            rows_without_orientation: Samples left out of the .sto.
        """
        acc = [s.get("acc_gated_fraction") for s in sensor_stats.values()]
        mag = [s.get("mag_gated_fraction") for s in sensor_stats.values()]
        acc = [a for a in acc if isinstance(a, float)]
        mag = [m for m in mag if isinstance(m, float)]
        return cls(
            sensor_stats=sensor_stats,
            mode=mode,
            quality=quality.summary(),
            quality_warnings=tuple(quality.warnings),
            rows_without_orientation=rows_without_orientation,
            max_acc_gated_fraction=max(acc) if acc else None,
            max_mag_gated_fraction=max(mag) if mag else None,
        )

    def headline(self) -> dict[str, Any]:
        """Sensors, mode, rows without an orientation (when any), the largest gated fractions (when known)."""
        return {
            "sensors": len(self.sensor_stats),
            "mode": self.mode,
            **_given(rows_without_orientation=self.rows_without_orientation or None),
            **_given(max_acc_gated_fraction=self.max_acc_gated_fraction),
            **_given(max_mag_gated_fraction=self.max_mag_gated_fraction),
        }

    def to_json(self) -> dict[str, Any]:
        """``sensors``, ``headline``, ``quality``, ``warnings``."""
        return {
            "sensors": dict(self.sensor_stats),
            "headline": self.headline(),
            "quality": self.quality,
            "warnings": list(self.quality_warnings),
        }

    @property
    def warnings(self) -> tuple[str, ...]:
        """The data-quality warnings."""
        return self.quality_warnings


@dataclass(frozen=True)
class AnglesSummary(Summary):
    """The angles: which coordinates are available and why the others are not.

    Attributes:
        calibration: :meth:`imupipe.kinematics.AnglesResult.summary`, JSON-ready, kept whole.
        available: The available coordinates. unavailable: Coordinate -> why not.
        calibrated_from_trial: Sensors calibrated from the session's calibration recording (None: none given).
    """

    calibration: Mapping[str, Any]
    available: tuple[str, ...]
    unavailable: Mapping[str, str]
    calibrated_from_trial: int | None = None

    def headline(self) -> dict[str, Any]:
        """Available and unavailable counts (and the sensors calibrated from a calibration recording)."""
        return {
            "available": len(self.available),
            "unavailable": len(self.unavailable),
            **_given(calibrated_from_trial=self.calibrated_from_trial),
        }

    def to_json(self) -> dict[str, Any]:
        """The calibration summary, then the headline."""
        return {**self.calibration, "headline": self.headline()}


@dataclass(frozen=True)
class MotionSummary(Summary):
    """Phases, repetitions, clinical figures and the motion generator.

    Attributes:
        transitions, stand_to_sit, sit_to_stand: Counts of transition phases.
        generator: The motion generator's name.
        repetitions: Paired repetitions.
        clinical: ``five_times_sts_s``, ``count_30s``, ``first_movement_s`` (None: not defined).
        posture_coordinates: The coordinates that voted on posture.
        max_theta_departure_rad: Largest departure of the monotone generator from the measured one [rad]
            (None: no phase).
        generator_residual_rad: Per candidate, its constraint-fit residual [rad] (the ranking of ``auto``).
        generator_trimmed: Per trimmed phase (a sit-down that overshoots, cut at the generator's turn, part
            ``"tail"``; a rise whose body leans on the seat before the generator moves, used from its onset, part
            ``"lead"``), its index among the transitions, kind and the trimmed interval (``Trim.to_json``:
            start/end [s], size [rad], coordinate); empty: every phase used whole.
    """

    transitions: int
    stand_to_sit: int
    sit_to_stand: int
    generator: str
    repetitions: int
    clinical: Mapping[str, Any]
    posture_coordinates: tuple[str, ...]
    max_theta_departure_rad: float | None
    generator_residual_rad: Mapping[str, float] = field(default_factory=dict)
    generator_trimmed: tuple[Mapping[str, Any], ...] = ()

    @classmethod
    def from_results(cls, phases: PhasesResult, choice: GeneratorChoice) -> MotionSummary:
        """The summary of the phases and the generator chosen on them."""
        kinds = [p.kind for p in phases.transitions]
        clinical = phases.clinical
        return cls(
            transitions=len(kinds),
            stand_to_sit=kinds.count("stand_to_sit"),
            sit_to_stand=kinds.count("sit_to_stand"),
            generator=choice.name,
            repetitions=len(phases.repetitions),
            clinical={k: clinical.get(k) for k in ("five_times_sts_s", "count_30s", "first_movement_s")},
            posture_coordinates=tuple(phases.posture.coordinates) if phases.posture is not None else (),
            max_theta_departure_rad=max((p.theta.max_departure_rad for p in choice.phases), default=None),
            generator_residual_rad=choice.constraint_residual_rad,
            generator_trimmed=tuple(
                {"phase": i, "kind": p.kind, **tr}
                for i, (p, tr) in enumerate(zip(choice.phases, choice.phase_trims(), strict=True))
                if tr is not None
            ),
        )

    def headline(self) -> dict[str, Any]:
        """Transitions by kind and the generator."""
        return {
            "transitions": self.transitions,
            "stand_to_sit": self.stand_to_sit,
            "sit_to_stand": self.sit_to_stand,
            "generator": self.generator,
        }

    def details(self) -> dict[str, Any]:
        """Repetitions, clinical figures, posture coordinates, generator departure and residuals."""
        return {
            "repetitions": self.repetitions,
            "clinical": dict(self.clinical),
            "posture_coordinates": list(self.posture_coordinates),
            "max_theta_departure_rad": self.max_theta_departure_rad,
            "generator_residual_rad": self.generator_residual_rad,
            "generator_trimmed": [dict(x) for x in self.generator_trimmed],
        }


@dataclass(frozen=True)
class VhcSummary(Summary):
    """The fitted constraints.

    Attributes:
        generator: theta's name. degree: Polynomial degree. phases: Phases fitted.
        worst_rms_deg: The worst per-phase RMS residual [deg] (NaN without phases).
        pooled_kinds: The kinds with a pooled fit.
    """

    generator: str
    degree: int
    phases: int
    worst_rms_deg: float
    pooled_kinds: tuple[str, ...] = ()

    @classmethod
    def from_document(cls, result: VhcResult, doc: Mapping[str, Any]) -> VhcSummary:
        """The summary of a fit and its ``vhc.json`` document (``result.to_json()``)."""
        worst = max(
            (max(p["rms_residual_rad"].values(), default=0.0) for p in doc["phases"]), default=float("nan")
        )
        return cls(
            generator=result.generator,
            degree=result.degree,
            phases=len(result.phases),
            worst_rms_deg=float(np.degrees(worst)),
            pooled_kinds=tuple(p.kind for p in result.pooled),
        )

    def headline(self) -> dict[str, Any]:
        """Generator, degree, phases, worst RMS residual [deg]."""
        return {
            "generator": self.generator,
            "degree": self.degree,
            "phases": self.phases,
            "worst_rms_deg": self.worst_rms_deg,
        }

    def details(self) -> dict[str, Any]:
        """The pooled kinds."""
        return {"pooled_kinds": list(self.pooled_kinds)}


@dataclass(frozen=True)
class ModelSummary(Summary):
    """The planar model.

    Attributes:
        model: The URDF path or the built-in model's name. joints: Its joints, in order.
        passive: The passive joint (``model.passive_joint``).
    """

    model: str
    joints: tuple[str, ...]
    passive: str | None

    def headline(self) -> dict[str, Any]:
        """Model, number of joints, passive joint."""
        return {"model": self.model, "joints": len(self.joints), "passive": self.passive}

    def details(self) -> dict[str, Any]:
        """The joint names."""
        return {"joints": list(self.joints)}


@dataclass(frozen=True)
class ControlSummary(Summary):
    """The controller, from its ``control.json``.

    Attributes:
        generator, kind, period_s: control.json's. residual: ``riccati_residual``.
        max_closed_loop_multiplier: Largest |closed-loop multiplier| (None: none given).
        constraint: ``fitted`` or ``feasible``. orbit_within_fitted_range: validity's.
        path_passable_with_passive: The passive joints the fitted path allows, comma-separated (``none``).
        feasible_rms_deg: The feasible constraint's RMS deviation per joint [deg], as text (None: fitted).
        riccati_solve_time_s: Wall time of the Riccati solve [s] (not in the report: reruns are identical).
    """

    generator: str
    kind: str
    period_s: float
    residual: float | None
    max_closed_loop_multiplier: float | None
    constraint: str
    orbit_within_fitted_range: bool
    path_passable_with_passive: str
    feasible_rms_deg: str | None
    riccati_solve_time_s: float

    @classmethod
    def from_control_json(cls, doc: Mapping[str, Any], solve_time_s: float) -> ControlSummary:
        """From the control stage's ``control.json`` document (the one place its keys are read here)."""
        mags = [abs(complex(*m)) for m in doc.get("closed_loop_multipliers", [])]
        validity = doc["validity"]
        feasible = doc.get("feasible_constraint")
        return cls(
            generator=doc["generator"],
            kind=doc["kind"],
            period_s=doc["period_s"],
            residual=doc["riccati_residual"],
            max_closed_loop_multiplier=max(mags) if mags else None,
            constraint=doc["constraint"],
            orbit_within_fitted_range=validity["orbit_within_fitted_range"],
            path_passable_with_passive=",".join(validity["passive_joints_allowing_the_path"]) or "none",
            feasible_rms_deg=None
            if feasible is None
            else ",".join(f"{j} {v:.2f}" for j, v in feasible["rms_deviation_deg"].items()),
            riccati_solve_time_s=solve_time_s,
        )

    def headline(self) -> dict[str, Any]:
        """Generator, kind, period, residual, largest multiplier, constraint, validity, feasible deviation."""
        return {
            "generator": self.generator,
            "kind": self.kind,
            "period_s": self.period_s,
            "residual": self.residual,
            **_given(max_closed_loop_multiplier=self.max_closed_loop_multiplier),
            "constraint": self.constraint,
            "orbit_within_fitted_range": self.orbit_within_fitted_range,
            "path_passable_with_passive": self.path_passable_with_passive,
            **_given(feasible_rms_deg=self.feasible_rms_deg),
        }

    def details(self) -> dict[str, Any]:
        """The Riccati solve's wall time."""
        return {"riccati_solve_time_s": self.riccati_solve_time_s}


#: simulation.json figures the simulation headline shows, in order (those the document has).
SIMULATION_HEADLINE = (
    "status",
    "reason",
    "diverged_at_s",
    "distance_at_divergence",
    "orbit_distance_initial",
    "orbit_distance_final",
    "max_abs_torque_nm",
    "within_capacity",
    "converging",
)


@dataclass(frozen=True)
class SimulationSummary(Summary):
    """The closed loop, from its ``simulation.json``.

    Attributes:
        status: ``completed`` or ``diverged``.
        figures: The :data:`SIMULATION_HEADLINE` figures the document has, in that order (values as in the
            file: a figure the loop did not reach is absent, one it could not measure is None).
    """

    status: str
    figures: Mapping[str, Any]

    @classmethod
    def from_simulation_json(cls, doc: Mapping[str, Any]) -> SimulationSummary:
        """From the simulation stage's ``simulation.json`` document."""
        return cls(str(doc["status"]), {k: doc[k] for k in SIMULATION_HEADLINE if k in doc})

    def headline(self) -> dict[str, Any]:
        """The figures."""
        return dict(self.figures)


@dataclass(frozen=True)
class InteractionSummary(Summary):
    """Balance of the recorded and simulated motion, the admittance loop and the beta sweep.

    Attributes:
        zmp_margin_min_m: Minimum ZMP margin of the recorded motion [m] (None: not computed).
        falling_risk_intervals: Their count.
        simulated: The simulated motion's status (None: no block).
        simulated_zmp_margin_min_m: Its minimum ZMP margin [m].
        non_physical_samples, simulated_non_physical_samples: Samples with a non-physical ZMP (None: none).
        admittance_passive: Whether the admittance loop is passive.
        betas: Rows of the beta sweep. loop_tracking_rms_deg: The admittance loop's tracking [deg RMS].
        seat: balance.json's ``seat`` block (None: no human4 balance). beta_sweep: The sweep's rows.
    """

    zmp_margin_min_m: float | None
    falling_risk_intervals: int
    simulated: str | None
    simulated_zmp_margin_min_m: float | None
    non_physical_samples: int | None
    simulated_non_physical_samples: int | None
    admittance_passive: bool
    betas: int
    loop_tracking_rms_deg: float | None
    seat: Mapping[str, Any] | None = None
    beta_sweep: tuple[Mapping[str, Any], ...] = ()

    @classmethod
    def from_documents(
        cls,
        balance: Mapping[str, Any],
        admittance: Mapping[str, Any],
        sweep: tuple[Mapping[str, Any], ...],
    ) -> InteractionSummary:
        """From ``balance.json``, ``admittance.json`` and the sweep's rows (the one place their keys are read
        here)."""
        sim = balance.get("simulated") or {}
        loop = admittance.get("loop") or {}
        return cls(
            zmp_margin_min_m=balance["zmp_margin_min_m"],
            falling_risk_intervals=len(balance["falling_risk_intervals"]),
            simulated=sim.get("status"),
            simulated_zmp_margin_min_m=sim.get("zmp_margin_min_m"),
            non_physical_samples=((balance.get("recorded") or {}).get("non_physical") or {}).get("samples")
            or None,
            simulated_non_physical_samples=(sim.get("non_physical") or {}).get("samples") or None,
            admittance_passive=admittance["passive"],
            betas=len(sweep),
            loop_tracking_rms_deg=loop.get("tracking_rms_deg"),
            seat=balance.get("seat"),
            beta_sweep=sweep,
        )

    def headline(self) -> dict[str, Any]:
        """The figures that are known."""
        return _given(
            zmp_margin_min_m=self.zmp_margin_min_m,
            falling_risk_intervals=self.falling_risk_intervals,
            simulated=self.simulated,
            simulated_zmp_margin_min_m=self.simulated_zmp_margin_min_m,
            non_physical_samples=self.non_physical_samples,
            simulated_non_physical_samples=self.simulated_non_physical_samples,
            admittance_passive=self.admittance_passive,
            betas=self.betas,
            loop_tracking_rms_deg=self.loop_tracking_rms_deg,
        )

    def details(self) -> dict[str, Any]:
        """The seat block and the sweep's rows."""
        return {"seat": self.seat, "beta_sweep": list(self.beta_sweep)}


@dataclass(frozen=True)
class ReportSummary(Summary):
    """The report: files written (None: ``report.enabled = false``)."""

    files: int | None

    def headline(self) -> dict[str, Any]:
        """Files written, or that the report is disabled."""
        return {"report": "disabled"} if self.files is None else {"files": self.files}
