"""Every data-quality check of a trial, and the rules that turn findings into warnings or a refusal.

Per sensor (:func:`check_trial`): its still windows from the accelerometer (:mod:`.rest`); the accelerometer norm
at rest; flat tops of the gyro and the accelerometer (:mod:`.signals`); the integrated gyro against the change of
gravity direction between still windows (:mod:`.gravity`); the filter's innovation statistics.

Each finding is a warning. It is a refusal (:class:`~imupipe.errors.DataQualityError`, exit 2) when the result
would be meaningless, and only for a stream the orientation uses (the filter modes; in ``"onboard"`` mode the
file's orientation is taken and every finding is a warning):

* the gyro disagrees with gravity by ``gyro_gravity_refuse_rad`` or more (median over the movements), or by more
  than ``gyro_gravity_warn_rad`` when one axis sign or unit explains the data unambiguously (the fault is then
  certain): the orientation integrates that gyro;
* the accelerometer's norm at rest is off g by more than ``fusion.acc_gate_mps2``: the filter rejects every
  sample at rest and never corrects the tilt.

Saturation and innovations far beyond the noise model stay warnings: they say some samples or the noise model
are off; where they make the orientation meaningless the gyro check sees it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from imupipe.constants import STANDARD_GRAVITY_MPS2
from imupipe.errors import DataQualityError
from imupipe.fusion import FusionResult
from imupipe.io.streams import SyncedSensor, SyncedTrial
from imupipe.quality import messages
from imupipe.quality.gravity import GravityCheck, check_gyro_against_gravity
from imupipe.quality.params import QualityParams
from imupipe.quality.rest import rest_windows
from imupipe.quality.signals import flat_tops

#: Degrees of freedom of the filter's innovations (tilt: world x and y; heading: one angle).
NIS_DOF = {"acc": 2, "mag": 1}


@dataclass(frozen=True)
class Finding:
    """One thing the checks found.

    Attributes:
        device_id: The sensor.
        check: ``"gyro_gravity"``, ``"acc_norm"``, ``"gyro_saturation"``, ``"acc_saturation"``,
            ``"innovation"`` or ``"acc_gated"``.
        refuse: True when the finding makes the result meaningless (see the module docstring).
        message: One line: the sensor, the numbers, the fix where the data say.
    """

    device_id: str
    check: str
    refuse: bool
    message: str


@dataclass(frozen=True)
class QualityReport:
    """The checks of one trial.

    Attributes:
        sensors: Device ID -> the numbers of each check, JSON-ready (angles in degrees, for reading).
        findings: Every finding, in sensor order.
        enabled: False when the checks were switched off (``quality.enabled``).
    """

    sensors: dict[str, dict[str, Any]] = field(default_factory=dict)
    findings: tuple[Finding, ...] = ()
    enabled: bool = True

    @property
    def warnings(self) -> list[str]:
        """Every finding's line (refusals included: with ``quality.refuse = false`` they are warnings)."""
        return [f.message for f in self.findings]

    @property
    def refusals(self) -> list[Finding]:
        """The findings that refuse the trial."""
        return [f for f in self.findings if f.refuse]

    def raise_if_refused(self) -> None:
        """Raise :class:`DataQualityError` with the first refusal (and how many others) on one line.

        Raises:
            DataQualityError: Some finding makes the result meaningless.
        """
        refusals = self.refusals
        if refusals:
            more = f" (and {len(refusals) - 1} more refusal(s))" if len(refusals) > 1 else ""
            raise DataQualityError(f"quality: {refusals[0].message}{more}", device_id=refusals[0].device_id)

    def summary(self) -> dict[str, Any]:
        """The ``quality`` block of the fusion stage in ``summary.json``."""
        return {
            "enabled": self.enabled,
            "sensors": self.sensors,
            "warnings": len(self.findings),
            "refusals": len(self.refusals),
        }


def _deg(x: float) -> float | None:
    return round(math.degrees(x), 3) if math.isfinite(x) else None


def _gravity_json(g: GravityCheck) -> dict[str, Any]:
    return {
        "status": g.status,
        "movements": g.movements,
        "median_disagreement_deg": _deg(g.median_rad),
        "worst_disagreement_deg": _deg(g.worst_rad),
        "median_tilt_change_deg": _deg(g.median_tilt_change_rad),
        "candidates_deg": {k: _deg(v) for k, v in g.candidates_rad.items()},
        "fits": list(g.fits),
        "explained_by": g.explained_by,
    }


def _finding(dev: str, check: str, meaningless: bool, message: str, params: QualityParams) -> Finding:
    """A finding; a meaningless result says why, and is a refusal when ``params.refuse``."""
    if not meaningless:
        return Finding(dev, check, False, message)
    message += f"; {messages.WHY_MEANINGLESS[check]}"
    if params.refuse:
        return Finding(dev, check, True, message + messages.REFUSED)
    return Finding(dev, check, False, message)


def _label(dev: str, trial: SyncedTrial) -> str:
    seg = trial.segment_of_sensor.get(dev)
    return f"sensor {dev} ({seg})" if seg else f"sensor {dev}"


def _check_sensor(
    dev: str, sensor: SyncedSensor, trial: SyncedTrial, stats: dict[str, Any], filter_mode: bool,
    gate_mps2: float, params: QualityParams, dt_s: float | None,
) -> tuple[dict[str, Any], list[Finding]]:  # fmt: skip
    label = _label(dev, trial)
    out: dict[str, Any] = {"segment": trial.segment_of_sensor.get(dev)}
    found: list[Finding] = []
    acc, gyr = sensor.acc_in_sensor_mps2, sensor.gyr_in_sensor_rad_s
    for stream, sig, unit, check, loses in (
        ("gyroscope", gyr, "rad/s", "gyro_saturation", "rotation beyond it is lost (a larger range fixes it)"),
        ("accelerometer", acc, "m/s^2", "acc_saturation", "acceleration beyond it is lost (the filter gates "
         "those samples; the height cue of the angles stage integrates them)"),
    ):  # fmt: skip
        if sig is None:
            continue
        tops = flat_tops(
            trial.time_s,
            np.where(sensor.valid[:, None], sig, np.nan),
            params.saturation_min_samples,
            dt_s=dt_s,
        )
        out[check] = [
            {"axis": f.axis, "level": f.level, "samples": f.samples, "runs": f.runs, "first_s": f.first_s}
            for f in tops
        ]
        found += [
            Finding(dev, check, False, messages.saturation(label, stream, unit, f, loses)) for f in tops
        ]
    if acc is None:
        out["gyro_gravity"] = {"status": "no accelerometer"}
        return out, found
    rest = rest_windows(trial.rate_hz, acc, sensor.valid, params)
    off = rest.rest_norm_mps2 / STANDARD_GRAVITY_MPS2 - 1.0
    out.update(
        still_windows=len(rest.runs),
        rest_norm_mps2=rest.rest_norm_mps2 if math.isfinite(rest.rest_norm_mps2) else None,
        rest_norm_off_g_fraction=off if math.isfinite(off) else None,
    )
    if math.isfinite(off) and abs(off) > params.acc_norm_warn_fraction:
        refuse = filter_mode and abs(rest.rest_norm_mps2 - STANDARD_GRAVITY_MPS2) > gate_mps2
        message = messages.acc_norm(label, rest.rest_norm_mps2, STANDARD_GRAVITY_MPS2, off)
        found.append(_finding(dev, "acc_norm", refuse, message, params))
    g = check_gyro_against_gravity(trial.time_s, sensor.valid, acc, gyr, rest.runs, params, dt_s=dt_s)
    out["gyro_gravity"] = _gravity_json(g)
    if g.status == "checked" and g.median_rad > params.gyro_gravity_warn_rad:
        certain = g.median_rad >= params.gyro_gravity_refuse_rad or g.explained_by is not None
        found.append(
            _finding(dev, "gyro_gravity", filter_mode and certain, messages.gyro_gravity(label, g), params)
        )
    for kind, what in (("acc", "tilt"), ("mag", "heading")):
        nis = stats.get(f"{kind}_nis_mean")
        if isinstance(nis, float) and math.isfinite(nis) and nis > params.nis_warn_factor * NIS_DOF[kind]:
            found.append(
                Finding(dev, "innovation", False, messages.innovation(label, what, nis, NIS_DOF[kind]))
            )
    gated = stats.get("acc_gated_fraction")
    if isinstance(gated, float) and gated > params.acc_gated_warn_fraction:
        found.append(Finding(dev, "acc_gated", False, messages.gated(label, gated)))
    return out, found


def check_trial(
    trial: SyncedTrial, fusion: FusionResult, params: QualityParams | None = None
) -> QualityReport:
    """Run every check on every sensor of ``trial`` (see the module docstring).

    Args:
        trial: The synchronised streams, as read.
        fusion: Their orientations (its ``params`` give the mode and the accelerometer gate; its per-sensor
            ``stats`` the innovation statistics).
        params: Thresholds (defaults: :class:`QualityParams`).

    Returns:
        The report; with ``params.refuse`` False no finding is a refusal.
    """
    params = params or QualityParams()
    if not params.enabled:
        return QualityReport(enabled=False)
    filter_mode = fusion.params.mode != "onboard"
    t = np.asarray(trial.time_s, dtype=float)
    dt_s = float(np.median(np.diff(t))) if t.size > 1 else None  # the time base's step, once for every check
    sensors: dict[str, dict[str, Any]] = {}
    findings: list[Finding] = []
    for dev, sensor in trial.sensors.items():
        so = fusion.sensors.get(dev)
        stats = so.stats if so is not None else {}
        sensors[dev], found = _check_sensor(
            dev, sensor, trial, stats, filter_mode, fusion.params.acc_gate_mps2, params, dt_s
        )
        findings += found
    return QualityReport(sensors=sensors, findings=tuple(findings))
