"""``log_<artifact>(rec, artifact)``: whole columns per entity with ``send_columns`` (never per-sample loops).

The functions take a :class:`rerun.RecordingStream` and in-memory artifacts, and never read files. Entity paths
come from :mod:`imupipe.viz.paths`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.viz import paths
from imupipe.viz.stick import SEGMENT_FRACTIONS, stick_points

if TYPE_CHECKING:
    from imupipe.motion.generator import GeneratorChoice
    from imupipe.vhc.fit import VhcResult

_AXES = ["x", "y", "z"]

#: The most rows one per-sample series (a signal, an orientation, a stick figure, a VHC's points) puts in the
#: recording: a longer one is logged at every k-th sample, k = ceil(N / MAX_SERIES_ROWS) (100 000 rows: a
#: 16-minute recording at 100 Hz in full; 60 minutes at every 4th sample, 25 Hz, about a tenth of a pixel
#: apart on a screen-wide plot). rerun keeps what is logged in memory until the recording is saved, and then
#: the encoded file too: a 60-minute trial logged in full cost ~0.9 GB of peak memory for a 354 MB run.rrd
#: (benchmarks/SCALE.md). The result files keep every sample.
MAX_SERIES_ROWS = 100_000


def series_step(n_rows: int, max_rows: int | None = None) -> int:
    """The smallest stride that logs at most ``max_rows`` (None: :data:`MAX_SERIES_ROWS`) of ``n_rows`` rows
    (1: every row) [-]."""
    cap = MAX_SERIES_ROWS if max_rows is None else max_rows
    return max(1, math.ceil(n_rows / cap))


_COLORS = [[230, 60, 60], [60, 170, 60], [60, 90, 230]]


def _time(rr: Any, t: np.ndarray, timeline: str = paths.TIME) -> list[Any]:
    return [rr.TimeColumn(timeline, duration=np.asarray(t, dtype=float))]


def _scalars(
    rec: Any,
    entity: str,
    t: np.ndarray,
    values: np.ndarray,
    names: list[str] | None = None,
    timeline: str = paths.TIME,
    every_row: bool = False,
) -> None:
    """One scalar series (``values`` (N,) or (N, k) at ``t`` (N,)), at most :data:`MAX_SERIES_ROWS` rows of it
    (``every_row``: every row given, for rows already chosen to draw the same line)."""
    import rerun as rr

    step = 1 if every_row else series_step(len(t))
    v = np.asarray(values, dtype=float)[::step]
    t = np.asarray(t)[::step]
    rec.send_columns(entity, indexes=_time(rr, t, timeline), columns=rr.Scalars.columns(scalars=v))
    if names is not None:
        rec.log(entity, rr.SeriesLines(names=names, colors=_COLORS[: len(names)] or None), static=True)


def log_raw(rec: Any, trial: Any, *, max_rate_hz: float | None = None) -> None:
    """Raw acc [m/s^2], gyr [rad/s], mag [-] of every sensor of a :class:`~imupipe.io.streams.SyncedTrial`."""
    step = 1 if max_rate_hz is None else max(1, math.ceil(trial.rate_hz / max_rate_hz))
    t = np.asarray(trial.time_s)[::step]
    for dev, s in trial.sensors.items():
        for kind, arr in (
            ("acc", s.acc_in_sensor_mps2),
            ("gyr", s.gyr_in_sensor_rad_s),
            ("mag", s.mag_in_sensor_au),
        ):
            if arr is not None:
                _scalars(rec, paths.raw(dev, kind), t, np.asarray(arr)[::step], _AXES)


def log_fusion(rec: Any, fusion: Any) -> None:
    """Each sensor's fused orientation as a 3D frame (sensor -> world; the rows that keep the view within
    ORIENTATION_TOLERANCE_RAD, :func:`turn_points`) plus its 1-sigma attitude error [rad]
    (the rows a line plot needs to within STD_TOLERANCE_RAD, :func:`polyline_points`) and its update flags (0 no
    sample, 1 used, 2 gated; the rows a line plot of them needs, :func:`step_points`)."""
    import rerun as rr

    t = np.asarray(fusion.time_s, dtype=float)
    for i, (dev, s) in enumerate(_sensor_items(fusion)):
        wxyz = np.asarray(s.world_from_sensor_quat_wxyz, dtype=float)
        rows = np.arange(0, wxyz.shape[0], series_step(wxyz.shape[0]))  # at most MAX_SERIES_ROWS samples
        rows = rows[turn_points(wxyz[rows], ORIENTATION_TOLERANCE_RAD)]
        # float32: what rerun stores a quaternion as
        xyzw = wxyz[rows][:, [1, 2, 3, 0]].astype(np.float32)
        rec.log(paths.fusion_frame(dev), rr.Transform3D(translation=[0.4 * i, 0.0, 0.0]), static=True)
        rec.log(paths.fusion_orientation(dev), rr.TransformAxes3D(0.15), static=True)
        rec.send_columns(
            paths.fusion_orientation(dev),
            indexes=_time(rr, t[rows]),
            columns=rr.Transform3D.columns(quaternion=xyzw),
        )
        std = getattr(s, "attitude_std_rad", None)
        if std is not None:
            std = np.asarray(std, dtype=float)
            keep = polyline_points(t, std, STD_STRIDE, STD_TOLERANCE_RAD)
            _scalars(rec, paths.fusion_std(dev), t[keep], std[keep], _AXES, every_row=True)
        acc_flag, mag_flag = getattr(s, "acc_flag", None), getattr(s, "mag_flag", None)
        if acc_flag is not None and mag_flag is not None:
            # the changes found on the flags as they are (small integers), only the rows logged made float
            flags = np.column_stack([np.asarray(acc_flag), np.asarray(mag_flag)])
            keep = step_points(flags.astype(np.int8) if flags.dtype == np.bool_ else flags)
            _scalars(
                rec,
                paths.fusion_gating(dev),
                t[keep],
                flags[keep].astype(float),
                ["acc", "mag"],
                every_row=True,
            )


#: A sensor's orientation is logged where it has turned by more than ORIENTATION_TOLERANCE_RAD (0.11 deg) from
#: the last row logged: rerun shows the latest row at or before the time in view, so the 3D view is within this
#: angle of the fused orientation at every sample (the attitude's own 1-sigma is 1e-3..1e-1 rad). A still sensor
#: needs a few rows a second: ~30 % of the rows of the 10-minute synthetic trial (benchmarks/SCALE.md).
ORIENTATION_TOLERANCE_RAD = 2e-3


def turn_points(quat_wxyz: np.ndarray, tol_rad: float) -> np.ndarray:
    """Indices of the rows of an (N, 4) quaternion series (any order of components, any norm) to log so that every
    finite row is within ``tol_rad`` of the last row logged at or before it: the first and the last finite row,
    and every row that turned by more than ``tol_rad`` from the last one kept. Non-finite rows are never logged.

    Args:
        quat_wxyz: (N, 4) orientations (NaN rows: no orientation).
        tol_rad: Largest angle between a row and the row logged for it [rad].
    """
    q = np.ascontiguousarray(quat_wxyz, dtype=float).reshape(-1, 4)
    return np.flatnonzero(_turn_keep(q, math.cos(0.5 * float(tol_rad))))


@njit(cache=True, nogil=True)
def _turn_keep(q: np.ndarray, cos_half_tol: float) -> np.ndarray:  # pragma: no cover
    n = q.shape[0]
    keep = np.zeros(n, dtype=np.bool_)
    last, end = -1, -1
    for i in range(n):
        w, x, y, z = q[i, 0], q[i, 1], q[i, 2], q[i, 3]
        if not (math.isfinite(w) and math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            continue
        end = i
        if last < 0:
            keep[i] = True
            last = i
            continue
        lw, lx, ly, lz = q[last, 0], q[last, 1], q[last, 2], q[last, 3]
        dot = abs(w * lw + x * lx + y * ly + z * lz)
        norms = math.sqrt((w * w + x * x + y * y + z * z) * (lw * lw + lx * lx + ly * ly + lz * lz))
        # the angle between the two is 2 acos(|cos|): beyond the tolerance, or a zero quaternion, is kept
        if not dot > cos_half_tol * norms:
            keep[i] = True
            last = i
    if end >= 0:
        keep[end] = True
    return keep


#: The attitude std is logged at every STD_STRIDE-th row, and at every row of a stretch where the straight line
#: between those rows would miss a sample by more than STD_TOLERANCE_RAD (0.0006 deg; the std is 1e-3..1e-1 rad).
STD_STRIDE = 8
STD_TOLERANCE_RAD = 1e-5


def polyline_points(time_s: np.ndarray, values: np.ndarray, stride: int, tol: float) -> np.ndarray:
    """Indices of the rows of an (N,) or (N, k) series to log so that the straight lines between them (as a
    time-series view draws them) pass within ``tol`` of every sample: every ``stride``-th row and the last, and
    every row of a stretch between two of those where the chord misses a sample by more than ``tol`` or meets a
    non-finite value (those stretches are kept whole, so gaps and jumps stay as they were)."""
    t = np.ascontiguousarray(time_s, dtype=float)
    v = np.ascontiguousarray(np.asarray(values, dtype=float).reshape(t.shape[0], -1))
    if t.shape[0] <= 2 or stride <= 1:
        return np.arange(t.shape[0])
    return np.flatnonzero(_polyline_keep(t, v, int(stride), float(tol)))


@njit(cache=True)
def _polyline_keep(t: np.ndarray, v: np.ndarray, stride: int, tol: float) -> np.ndarray:  # pragma: no cover
    n, m = v.shape
    keep = np.zeros(n, dtype=np.bool_)
    a = 0
    while a < n - 1:
        b = min(a + stride, n - 1)
        bad = False
        for i in range(a, b + 1):
            w = (t[i] - t[a]) / (t[b] - t[a])
            for j in range(m):
                line = v[a, j] + w * (v[b, j] - v[a, j])
                if not abs(line - v[i, j]) <= tol:  # NaN anywhere in the stretch: kept whole
                    bad = True
        keep[a] = True
        keep[b] = True
        if bad:
            for i in range(a, b + 1):
                keep[i] = True
        a = b
    return keep


def step_points(values: np.ndarray) -> np.ndarray:
    """Indices of the rows of a piecewise-constant (N,) or (N, k) series a line plot needs: the first and last
    row, and both rows on either side of every change. Joined by straight lines (as a time-series view draws
    them), these points draw exactly the line the full series draws; a flag that changes a few hundred times in
    60 k samples keeps a few hundred points."""
    v = np.asarray(values)
    n = v.shape[0]
    if n <= 2:
        return np.arange(n)
    step = np.diff(v, axis=0)
    change: np.ndarray = np.any(step != 0, axis=1) if step.ndim > 1 else step != 0
    keep = np.zeros(n, dtype=bool)
    keep[0] = keep[-1] = True
    keep[:-1] |= change
    keep[1:] |= change
    return np.flatnonzero(keep)


def _sensor_items(fusion: Any) -> list[tuple[str, Any]]:
    for name in ("sensors", "orientations"):
        d = getattr(fusion, name, None)
        if isinstance(d, Mapping):
            return list(d.items())
    raise AttributeError("FusionResult has neither .sensors nor .orientations")


def log_angles(rec: Any, angles: Any, *, height_m: float = 1.75) -> None:
    """q of every available coordinate [rad] and the recorded stick figure."""
    t = np.asarray(angles.time_s, dtype=float)
    for name in angles.available:
        _scalars(rec, paths.kinematics(name), t, np.asarray(angles.q[name]), [name])
    seg = _segment_matrix(angles.q, len(t))
    if seg is not None:
        _log_stick(rec, paths.body("recorded"), t, seg, height_m, [80, 80, 220])


def _segment_matrix(q: Mapping[str, np.ndarray], n: int) -> np.ndarray | None:
    """(N, 4) absolute segment angles; unavailable segments default to 0 (upright), None if none is known."""
    cols = [np.asarray(q[s], dtype=float) if s in q else np.full(n, np.nan) for s in SEGMENTS]
    m = np.stack(cols, axis=1)
    if not np.isfinite(m).any():
        return None
    return np.where(np.isfinite(m), m, 0.0)


def _log_stick(
    rec: Any, entity: str, t: np.ndarray, seg: np.ndarray, height_m: float, color: list[int]
) -> None:
    import rerun as rr

    step = series_step(len(t))
    t, seg = np.asarray(t)[::step], np.asarray(seg)[::step]
    pts = stick_points(seg, {k: v * height_m for k, v in SEGMENT_FRACTIONS.items()})
    # an (N, 5, 3) array takes rerun's numpy path: one strip per row, ~100x faster than a list of N strips
    rec.send_columns(entity, indexes=_time(rr, t), columns=rr.LineStrips3D.columns(strips=pts))
    rec.log(entity, rr.LineStrips3D.from_fields(colors=[color], radii=[0.01]), static=True)


@dataclass(frozen=True)
class VhcPhaseSeries:
    """One transition phase of the VHC fit, as the recording shows it.

    Attributes:
        label: ``"<kind> <n>"``.
        time_s: (M,) the phase's samples [s].
        generator: theta's name.
        theta_rad: (M,) the monotone generator theta [rad].
        q_rad: Coordinate -> (M,) its recorded angle [rad] (every fitted coordinate but the generator).
        coefficients: Coordinate -> its polynomial in theta (monomials, low to high).
    """

    label: str
    time_s: np.ndarray
    generator: str
    theta_rad: np.ndarray
    q_rad: Mapping[str, np.ndarray]
    coefficients: Mapping[str, Sequence[float]]


def vhc_phase_series(
    time_s: np.ndarray, q_rad: Mapping[str, np.ndarray], result: VhcResult, choice: GeneratorChoice
) -> tuple[VhcPhaseSeries, ...]:
    """Every fitted transition phase as the recording shows it.

    Args:
        time_s: (N,) the recording's time [s].
        q_rad: Coordinate -> (N,) its angle [rad] (the fitted coordinates and the generator).
        result: The fit (its phases in the order of ``choice.phases``).
        choice: The motion generator with each phase's sample range and monotone theta.
    """
    return tuple(
        VhcPhaseSeries(
            label=f"{ph.kind} {i + 1}",
            time_s=time_s[gen.start_index : gen.end_index + 1],
            generator=result.generator,
            theta_rad=np.asarray(gen.theta.theta_rad),
            q_rad={
                k: v[gen.start_index : gen.end_index + 1] for k, v in q_rad.items() if k != result.generator
            },
            coefficients=ph.coefficients(),
        )
        for i, (ph, gen) in enumerate(zip(result.phases, choice.phases, strict=True))
    )


def log_vhc(rec: Any, phases: Sequence[VhcPhaseSeries]) -> None:
    """q_j against theta per phase: measured points (``data``) and the fitted polynomial (``fit``).

    Args:
        rec: The recording stream.
        phases: The fitted phases.
    """
    import rerun as rr

    for coord in sorted({c for p in phases for c in p.q_rad}):
        pts, strips, labels = [], [], []
        for p in phases:
            if coord not in p.q_rad:
                continue
            th = np.asarray(p.theta_rad, dtype=float)
            qj = np.asarray(p.q_rad[coord], dtype=float)
            ok = np.isfinite(th) & np.isfinite(qj)
            pts.append(np.stack([th[ok], qj[ok]], axis=1))
            coef = p.coefficients.get(coord)
            if coef is not None and ok.any():
                grid = np.linspace(th[ok].min(), th[ok].max(), 100)
                strips.append(np.stack([grid, np.polynomial.polynomial.polyval(grid, coef)], axis=1))
                labels.append(p.label)
        if pts:
            every = np.concatenate(pts)
            every = every[:: series_step(len(every))]
            rec.log(paths.vhc_data(coord), rr.Points2D(every, radii=0.004), static=True)
        if strips:
            rec.log(paths.vhc_fit(coord), rr.LineStrips2D(strips, labels=labels, radii=0.003), static=True)


def log_vhc_fit_body(rec: Any, phases: Sequence[VhcPhaseSeries], *, height_m: float = 1.75) -> None:
    """The stick figure rebuilt from theta through the constraints over the fitted phases (``/body/vhc``): the
    coordinates every phase fits, evaluated along its theta, and the generator itself.

    Args:
        rec: The recording stream.
        phases: The fitted phases (nothing is logged without one).
        height_m: Body height [m] (segment lengths).
    """
    if not phases:
        return
    t = np.concatenate([p.time_s for p in phases])
    coords = set.intersection(*(set(p.coefficients) for p in phases))
    fit = {
        c: np.concatenate([np.polynomial.polynomial.polyval(p.theta_rad, p.coefficients[c]) for p in phases])
        for c in coords
    }
    fit[phases[0].generator] = np.concatenate([p.theta_rad for p in phases])
    log_vhc_body(rec, t, fit, height_m=height_m)


def log_vhc_body(
    rec: Any, time_s: np.ndarray, q_fit: Mapping[str, np.ndarray], *, height_m: float = 1.75
) -> None:
    """The stick figure rebuilt from theta through the constraints (``/body/vhc``)."""
    seg = _segment_matrix(_segments_from(q_fit), len(time_s))
    if seg is not None:
        _log_stick(rec, paths.body("vhc"), np.asarray(time_s, dtype=float), seg, height_m, [220, 120, 40])


def _segments_from(q: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Segment angles from whatever the mapping holds: segments as given, else cumulative joints."""
    if all(s in q for s in SEGMENTS):
        return dict(q)
    if all(j in q for j in JOINTS):
        cum = np.cumsum(np.stack([np.asarray(q[j], dtype=float) for j in JOINTS], axis=1), axis=1)
        return {s: cum[:, i] for i, s in enumerate(SEGMENTS)}
    return dict(q)


def log_orbit(rec: Any, theta: np.ndarray, theta_dot: np.ndarray) -> None:
    """Phase portrait (theta [rad], theta_dot [rad/s]) of the reference motion."""
    import rerun as rr

    strip = np.stack([np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)], axis=1)
    rec.log(paths.control_orbit(), rr.LineStrips2D([strip], labels=["orbit"], radii=0.002), static=True)


def level_set_strips(
    integral: Any, levels: np.ndarray, theta_range: tuple[float, float], points: int = 400
) -> list[tuple[float, np.ndarray]]:
    """Curves ``H(theta, thetad) = h`` of the first integral ``H = e^Psi thetad^2 + J`` (seed 004 eq. 4.40-4.41,
    :meth:`~imupipe.dynamics.integral.IntegralOfMotion.first_integral`): ``thetad = +-sqrt((h - J) e^-Psi)``
    where that is real, as (level, (k, 2) strip) pairs; a branch is cut where the root turns imaginary."""
    lo, hi = max(theta_range[0], integral.domain[0]), min(theta_range[1], integral.domain[1])
    th = np.linspace(lo, hi, points)
    psi, j = integral.psi_series(th), integral.j_series(th)
    out = []
    for h in np.asarray(levels, dtype=float):
        sq = (h - j) * np.exp(-psi)
        real = sq >= 0.0
        edges = np.flatnonzero(np.diff(np.r_[0, real.astype(np.int8), 0]))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if b - a < 2:
                continue
            rate = np.sqrt(sq[a:b])
            for sign in (1.0, -1.0):
                out.append((float(h), np.stack([th[a:b], sign * rate], axis=1)))
    return out


def log_phase_portrait(
    rec: Any,
    integral: Any,
    theta: np.ndarray,
    theta_dot: np.ndarray,
    singular_theta: list[float] | None = None,
    n_levels: int = 9,
) -> None:
    """Level sets of ``H`` around the orbit (``n_levels`` values spread over the orbit's kinetic part) on the
    integral's domain, and vertical lines where alpha = 0 (``singular_theta`` [rad])."""
    import rerun as rr

    th, thd = np.asarray(theta, dtype=float), np.asarray(theta_dot, dtype=float)
    h0 = float(np.mean(integral.first_integral(th, thd)))
    spread = float(np.ptp(np.exp(integral.psi_series(th)) * thd**2)) or max(abs(h0), 1.0)
    levels = h0 + spread * np.linspace(-1.0, 1.0, n_levels)
    strips = level_set_strips(integral, levels, integral.domain)
    if strips:
        rec.log(
            paths.control_levels(),
            rr.LineStrips2D([s for _, s in strips], labels=[f"H = {h:.4g}" for h, _ in strips], radii=0.001),
            static=True,
        )
    if singular_theta:
        top = float(np.max(np.abs(thd))) * 1.5 or 1.0
        lines = [np.array([[t, -top], [t, top]]) for t in singular_theta]
        rec.log(
            paths.control_singular(),
            rr.LineStrips2D(lines, labels=["alpha = 0"] * len(lines), radii=0.003),
            static=True,
        )


def log_gains(rec: Any, tau_s: np.ndarray, gains: np.ndarray) -> None:
    """K(tau) over one period/horizon [s]: ``gains`` (M, n_in, n_state); one entity per input row, one series
    per transverse state (``/control/K/<i>``), on the ``orbit_time`` timeline."""
    k = np.asarray(gains, dtype=float)
    if k.ndim == 2:
        k = k[:, None, :]
    for i in range(k.shape[1]):
        _scalars(rec, paths.control_gain(i), tau_s, k[:, i, :], timeline=paths.ORBIT_TIME)


def log_simulation(
    rec: Any,
    time_s: np.ndarray,
    distance: np.ndarray,
    torques_nm: Mapping[str, np.ndarray],
    q_joints: Mapping[str, np.ndarray] | None = None,
    *,
    height_m: float = 1.75,
) -> None:
    """Closed loop: distance to the orbit [-], torque per actuated joint [N m], and the stick figure."""
    t = np.asarray(time_s, dtype=float)
    _scalars(rec, paths.sim_distance(), t, np.asarray(distance), ["distance"], timeline=paths.SIM_TIME)
    for joint, tau in torques_nm.items():
        _scalars(rec, paths.sim_torque(joint), t, np.asarray(tau), [joint], timeline=paths.SIM_TIME)
    if q_joints:
        import rerun as rr

        seg = _segment_matrix(_segments_from(q_joints), len(t))
        if seg is not None:
            pts = stick_points(seg, {k: v * height_m for k, v in SEGMENT_FRACTIONS.items()})
            rec.send_columns(
                paths.sim_body(),
                indexes=_time(rr, t, paths.SIM_TIME),
                columns=rr.LineStrips3D.columns(strips=pts),
            )
