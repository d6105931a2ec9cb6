"""Least-squares fit of the virtual holonomic constraints q_j = phi_j(theta) (seed 004 eqs. 4.31, 5.1).

Per transition phase and pooled over every repetition of a kind, each coordinate j is fitted as a degree-d
polynomial of the monotone generator theta (:mod:`imupipe.motion.generator`) in the scaled Legendre basis
(:mod:`imupipe.vhc.basis`), optionally with equality constraints phi_j(theta_rest) = q_j_rest at the rest
poses on either side of the phase. The pooled fits (the controller's constraint) use the configured degree d;
given the angles' ``q_std``, each per-phase fit takes, per coordinate, the lowest degree from d up to
``VhcParams.max_degree`` that the data resolve (:func:`imupipe.vhc.degree.select_degree`; ``degrees`` in its
diagnostics). Diagnostics:

* ``rms_residual_rad``: RMS of q_j - phi_j(theta) over the phase;
* ``velocity_rms_rad_s``: RMS of qd_j - phi_j'(theta) theta_dot (consistency of the constraint with the
  measured velocities; theta_dot is the generator's measured velocity);
* ``condition_number`` of the scaled design matrix and ``monomial_roundoff_rad``, the rounding error bound of
  evaluating the contract coefficients over the range;
* pooled: ``per_repetition_spread_rad`` (RMS over each repetition's theta samples between its own fit and the
  pooled one) and ``leave_one_out_rms_rad`` (RMS error on each repetition of the pooled fit without it).

A generator that is a combination of joints, ``theta = sum_j w_j q_j`` (a segment angle such as the thigh's,
``ankle + knee``; ``GeneratorChoice.weights``), is a constraint on the joint functions: ``sum_j w_j Phi_j(theta)
= theta`` (seed eq. 4.31 with ``theta`` not one of the ``q_j``). The joints' least-squares fits ``Phi^_j`` do not
satisfy it exactly (theta is the monotone version of the measured one), so the joint functions are the
least-squares fits under that constraint: with one design matrix ``A`` for every joint, minimising
``sum_j |A x_j - b_j|^2`` subject to ``sum_j w_j x_j = e`` (``e``: theta's own coefficients) gives, by a
Lagrange multiplier, ``x_j = x^_j - w_j (sum_k w_k x^_k - e) / sum_k w_k^2`` - each joint corrected in proportion
to its weight (exact when the joints share their valid samples, the constrained optimum to first order
otherwise). The segment functions stay fits of their own data; the generator's own coordinate is theta.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from imupipe.errors import MotionGeneratorError
from imupipe.jsonsafe import json_ready
from imupipe.motion.generator import GeneratorChoice
from imupipe.vhc.basis import (
    SyncFunction,
    legendre_design,
    monomial_roundoff_bound,
    particular_and_null_space,
)
from imupipe.vhc.degree import lstsq_function, select_degree


@dataclass(frozen=True)
class VhcParams:
    """Settings of :func:`fit_vhc`.

    Attributes:
        degree: Polynomial degree d of every phi_j (seed: 3); the pooled fits (the controller's constraint)
            always use it, and so does every per-phase fit when ``max_degree`` is None.
        constrain_rest_poses: Force phi_j through the rest poses before and after each phase.
        rest_window_s: Length [s] of the rest windows whose medians give those poses (typ. 0.3).
        max_degree: Highest degree a per-phase fit may take (typ. 7): per phase and coordinate, the lowest
            degree from ``degree`` up that this one does not improve beyond the coordinate's fusion
            uncertainty (RMS of ``q_std`` over the phase; a chi-square test, :func:`select_degree`), else
            this one.
            None, or not above ``degree``: ``degree`` everywhere (the seed's rule). Without ``q_std`` given to
            :func:`fit_vhc`, ignored.
    """

    degree: int = 3
    constrain_rest_poses: bool = False
    rest_window_s: float = 0.3
    max_degree: int | None = 7


@dataclass(frozen=True)
class ConstraintFit:
    """The synchronisation functions of one phase or of one pooled kind, with diagnostics (angles [rad])."""

    kind: str
    theta_range: tuple[float, float]
    functions: dict[str, SyncFunction]
    rms_residual_rad: dict[str, float]
    condition_number: float
    diagnostics: dict[str, Any] = field(default_factory=dict)

    def coefficients(self) -> dict[str, list[float]]:
        """Contract coefficients: powers of the unscaled theta [rad], low to high, per coordinate."""
        return {k: [float(c) for c in f.monomial_coefficients()] for k, f in self.functions.items()}

    def evaluate(self, theta_rad: np.ndarray) -> dict[str, np.ndarray]:
        """Phi_j(theta) of every coordinate at ``theta_rad`` [rad]."""
        return {k: f(theta_rad) for k, f in self.functions.items()}

    def monomial_roundoff_rad(self) -> float:
        """Largest rounding error [rad] of evaluating the contract coefficients over the theta range."""
        return max(
            monomial_roundoff_bound(f.monomial_coefficients(), *self.theta_range)
            for f in self.functions.values()
        )

    def shape(self) -> dict[str, dict[str, float]]:
        """Per coordinate over the theta range: min and max of phi [rad], max |phi'| and max |phi''|.

        A constraint leaving the physical range (|phi| > pi) or with a huge curvature is what made the seed's
        reduced dynamics stiff (§6.1).
        """
        th = np.linspace(*self.theta_range, 101)
        out = {}
        for k, f in self.functions.items():
            v = f(th)
            out[k] = {
                "min_rad": float(v.min()),
                "max_rad": float(v.max()),
                "max_abs_d1": float(np.max(np.abs(f.d1(th)))),
                "max_abs_d2": float(np.max(np.abs(f.d2(th)))),
            }
        return out

    def to_json(self) -> dict[str, Any]:
        """The fit as in ``vhc.json`` (coefficients low to high in the unscaled theta [rad], residuals [rad])."""
        return json_ready(
            {
                "kind": self.kind,
                "theta_range": list(self.theta_range),
                "coefficients": self.coefficients(),
                "rms_residual_rad": self.rms_residual_rad,
                "condition_number": self.condition_number,
                "shape": self.shape(),
                "monomial_roundoff_rad": self.monomial_roundoff_rad(),
                **self.diagnostics,
            }
        )


@dataclass(frozen=True)
class VhcResult:
    """Fitted constraints: ``phases`` one per transition (time order), ``pooled`` one per kind."""

    generator: str
    degree: int
    phases: tuple[ConstraintFit, ...]
    pooled: tuple[ConstraintFit, ...]
    weights: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The contract's ``vhc.json`` (``generator_weights``: theta = sum_j w_j q_j over the joints)."""
        return {
            "generator": self.generator,
            "generator_weights": dict(self.weights),
            "degree": self.degree,
            "phases": [p.to_json() for p in self.phases],
            "pooled": [p.to_json() for p in self.pooled],
        }


def fit_constraints(
    kind: str,
    theta_rad: np.ndarray,
    q: Mapping[str, np.ndarray],
    generator: str,
    degree: int,
    *,
    theta_range: tuple[float, float] | None = None,
    rest: Sequence[tuple[float, Mapping[str, float]]] = (),
    weights: Mapping[str, float] | None = None,
    noise_rad: Mapping[str, float] | None = None,
    max_degree: int | None = None,
) -> ConstraintFit:
    """Fit phi_j for every coordinate on samples (theta_i, q_j,i); NaN samples are skipped per coordinate.

    Args:
        kind: Phase kind (label only).
        theta_rad: Monotone generator samples (M,) [rad].
        q: Coordinates (M,) [rad] by name.
        generator: Name of the generator's own coordinate (phi = theta exactly).
        degree: Polynomial degree d.
        theta_range: Scaling range [lo, hi] [rad]; default the samples' (and rest poses') extent.
        rest: Equality constraints, each (theta_rest, {name: q_rest}) [rad].
        weights: ``{joint: w_j}`` of a generator that is a combination of coordinates, ``theta = sum_j w_j
            q_j``: their functions then satisfy ``sum_j w_j phi_j = theta`` exactly (module doc). None, or the
            generator's own ``{generator: 1}``: no constraint beyond ``phi_generator = theta``.
        noise_rad: ``{name: sigma_j}`` [rad], each coordinate's measurement uncertainty over these samples;
            with ``max_degree``, the degree of each coordinate is chosen by :func:`select_degree` (a
            coordinate without a finite sigma keeps ``degree``). ``diagnostics["degrees"]`` lists them.
        max_degree: Highest degree :func:`select_degree` may choose; None: ``degree`` for every coordinate.
    """
    th = np.asarray(theta_rad, dtype=float)
    ok_t = np.isfinite(th)
    if ok_t.sum() < degree + 1:
        raise MotionGeneratorError(
            f"{kind}: {int(ok_t.sum())} finite generator samples cannot fit degree {degree}"
        )
    ends = [th[ok_t].min(), th[ok_t].max(), *(r[0] for r in rest)]
    lo, hi = theta_range or (float(min(ends)), float(max(ends)))
    if not hi > lo:
        raise MotionGeneratorError(
            f"{kind}: the generator does not move (theta range [{lo:.3g}, {hi:.3g}] rad)"
        )
    held = _held_weights(generator, weights, q)
    if held:  # the rest poses obey sum_j w_j q_j = theta too, else the two constraints contradict each other
        rest = [(t_r, _consistent_pose(pose, t_r, held)) for t_r, pose in rest]
    funcs: dict[str, SyncFunction] = {}
    rms: dict[str, float] = {}
    for name, values in q.items():
        y = np.asarray(values, dtype=float)
        ok = ok_t & np.isfinite(y)
        if name == generator:
            funcs[name] = SyncFunction.identity(lo, hi, degree)
        elif ok.sum() >= degree + 1:
            pts = [(t_r, pose[name]) for t_r, pose in rest if np.isfinite(pose.get(name, np.nan))]
            sigma = (noise_rad or {}).get(name, np.nan)
            if max_degree is not None and max_degree > degree and np.isfinite(sigma):
                funcs[name] = select_degree(
                    th[ok], y[ok], lo, hi, min_degree=degree, max_degree=max_degree, noise_rad=sigma, rest=pts
                )
            else:
                funcs[name] = lstsq_function(th[ok], y[ok], lo, hi, degree, pts)
        else:
            continue
    _hold_combination(funcs, held, lo, hi, degree)
    for name, values in q.items():
        if name in funcs:
            y = np.asarray(values, dtype=float)
            ok = ok_t & np.isfinite(y)
            rms[name] = float(np.sqrt(np.mean((y[ok] - funcs[name](th[ok])) ** 2)))
    top = max(f.degree for f in funcs.values()) if funcs else degree
    cond = float(np.linalg.cond(legendre_design(th[ok_t], lo, hi, top)))
    diag: dict[str, Any] = {}
    if max_degree is not None:
        diag["degrees"] = {k: f.degree for k, f in funcs.items() if k != generator}
    return ConstraintFit(kind, (lo, hi), funcs, rms, cond, diag)


def _held_weights(
    generator: str, weights: Mapping[str, float] | None, q: Mapping[str, np.ndarray]
) -> dict[str, float]:
    """The weights ``sum_j w_j phi_j = theta`` is held with; empty for a joint generator (``phi = theta``
    already) or when a weighted coordinate is missing (nothing to hold)."""
    w = {k: float(v) for k, v in (weights or {}).items() if v != 0.0}
    if not w or set(w) == {generator} or not set(w) <= set(q):
        return {}
    return w


def _consistent_pose(pose: Mapping[str, float], theta_rad: float, w: Mapping[str, float]) -> dict[str, float]:
    """A rest pose with its weighted coordinates moved in proportion to their weights onto ``sum_j w_j q_j =
    theta`` (the medians of a sum and the sum of medians differ by the noise)."""
    values = [pose.get(k, np.nan) for k in w]
    if not np.all(np.isfinite(values)):
        return dict(pose)
    gap = sum(v * pose[k] for k, v in w.items()) - theta_rad
    norm = sum(v * v for v in w.values())
    return {k: (x - w[k] * gap / norm if k in w else x) for k, x in pose.items()}


def _hold_combination(
    funcs: dict[str, SyncFunction], w: Mapping[str, float], lo: float, hi: float, degree: int
) -> None:
    """Correct the joint functions in place so that ``sum_j w_j phi_j = theta`` exactly (module doc)."""
    if not w or not set(w) <= set(funcs):
        return
    # per-coordinate degrees (select_degree): the correction lifts every weighted joint to the highest
    top = max(degree, *(funcs[k].degree for k in w))

    def padded(c: np.ndarray) -> np.ndarray:
        return np.pad(c, (0, top + 1 - c.size))

    target = SyncFunction.identity(lo, hi, top).legendre_coef
    gap = sum(v * padded(funcs[k].legendre_coef) for k, v in w.items()) - target
    norm = sum(v * v for v in w.values())
    for k, v in w.items():
        funcs[k] = SyncFunction(lo, hi, padded(funcs[k].legendre_coef) - v * gap / norm)


def velocity_residual(
    fit: ConstraintFit, theta_rad: np.ndarray, theta_dot_rad_s: np.ndarray, qd: Mapping[str, np.ndarray]
) -> dict[str, float]:
    """RMS [rad/s] of qd_j - phi_j'(theta) theta_dot per coordinate (NaN samples skipped)."""
    out = {}
    for name, f in fit.functions.items():
        if name not in qd:
            continue
        r = np.asarray(qd[name], dtype=float) - f.d1(theta_rad) * theta_dot_rad_s
        r = r[np.isfinite(r)]
        out[name] = float(np.sqrt(np.mean(r**2))) if r.size else float("nan")
    return out


def _rms_between(a: ConstraintFit, b: ConstraintFit, theta_rad: np.ndarray) -> dict[str, float]:
    th = theta_rad[np.isfinite(theta_rad)]
    return {
        k: float(np.sqrt(np.mean((a.functions[k](th) - b.functions[k](th)) ** 2)))
        for k in a.functions
        if k in b.functions
    }


def generator_series(
    values: Mapping[str, np.ndarray], generator: str, weights: Mapping[str, float]
) -> np.ndarray | None:
    """The generator's measured series (or its rate, from rates): its own coordinate when ``values`` has it,
    else ``sum_j w_j values_j``; None when neither is available."""
    if generator in values:
        return np.asarray(values[generator], dtype=float)
    if weights and all(k in values for k in weights):
        return sum(float(w) * np.asarray(values[k], dtype=float) for k, w in weights.items())  # type: ignore[return-value]
    return None


def _rest_pose(
    q: Mapping[str, np.ndarray], theta: np.ndarray, window: slice
) -> tuple[float, dict[str, float]] | None:
    """(theta_rest, {name: q_rest}) from the medians over the samples in ``window``; None without data."""
    th = theta[window]
    sel = np.isfinite(th)
    if sel.sum() < 2:
        return None
    return float(np.median(th[sel])), {k: float(np.nanmedian(v[window][sel])) for k, v in q.items()}


def fit_vhc(
    time_s: np.ndarray,
    q: Mapping[str, np.ndarray],
    qd: Mapping[str, np.ndarray],
    choice: GeneratorChoice,
    *,
    params: VhcParams | None = None,
    q_std: Mapping[str, np.ndarray] | None = None,
) -> VhcResult:
    """Fit q_j = phi_j(theta) per phase and pooled per kind (seed 004 eq. 5.1, default degree 3).

    Args:
        time_s: Sample times (N,) [s].
        q: Angles (N,) [rad] by coordinate name (every one is fitted).
        qd: Their velocities (N,) [rad/s] (for the consistency check; may be empty).
        choice: The motion generator and its monotone theta per phase (:func:`choose_generator`).
        params: :class:`VhcParams`.
        q_std: The angles' 1-sigma uncertainty (N,) [rad] by name (``AnglesResult.q_std``): with
            ``params.max_degree``, each per-phase fit's degree is chosen against it (:func:`select_degree`);
            None: ``params.degree`` everywhere. The pooled fits always use ``params.degree``.
    """
    p = params or VhcParams()
    t = np.asarray(time_s, dtype=float)
    qa = {k: np.asarray(v, dtype=float) for k, v in q.items()}
    g, weights = choice.name, dict(choice.weights)
    theta_measured = generator_series(qa, g, weights)
    theta_rate = generator_series(qd, g, weights)
    fits, samples = [], []
    for ph in choice.phases:
        sl = slice(ph.start_index, ph.end_index + 1)
        th = ph.theta.theta_rad
        rest = []
        if p.constrain_rest_poses and theta_measured is not None:
            t0, t1 = t[ph.start_index], t[ph.end_index]
            # t is increasing: the windows t0 - w <= t < t0 and t1 < t <= t1 + w are index ranges
            windows = (
                slice(*np.searchsorted(t, [t0 - p.rest_window_s, t0], side="left")),
                slice(*np.searchsorted(t, [t1, t1 + p.rest_window_s], side="right")),
            )
            rest = [r for r in (_rest_pose(qa, theta_measured, w) for w in windows) if r is not None]
        qs = {k: v[sl] for k, v in qa.items()}
        noise = _phase_noise(q_std, sl) if q_std is not None and p.max_degree is not None else None
        fit = fit_constraints(
            ph.kind, th, qs, g, p.degree, rest=rest, weights=weights, noise_rad=noise,
            max_degree=p.max_degree if noise is not None else None,
        )  # fmt: skip
        diag: dict[str, Any] = {
            "start_s": float(t[ph.start_index]),
            "end_s": float(t[ph.end_index]),
            "rest_constraints": len(rest),
            **fit.diagnostics,
        }
        if theta_rate is not None:
            qds = {k: np.asarray(v, dtype=float)[sl] for k, v in qd.items()}
            diag["velocity_rms_rad_s"] = velocity_residual(fit, th, theta_rate[sl], qds)
        fits.append(
            ConstraintFit(
                fit.kind, fit.theta_range, fit.functions, fit.rms_residual_rad, fit.condition_number, diag
            )
        )
        samples.append((ph.kind, th, qs, rest))
    pooled = tuple(
        _pooled(kind, fits, samples, g, p.degree, weights) for kind in dict.fromkeys(f.kind for f in fits)
    )
    return VhcResult(g, p.degree, tuple(fits), pooled, weights)


def _phase_noise(q_std: Mapping[str, np.ndarray], window: slice) -> dict[str, float]:
    """Per coordinate, the RMS [rad] of its finite ``q_std`` over ``window`` (NaN when none is finite)."""
    out = {}
    for k, v in q_std.items():
        s = np.asarray(v, dtype=float)[window]
        s = s[np.isfinite(s)]
        out[k] = float(np.sqrt(np.mean(s**2))) if s.size else float("nan")
    return out


def _pooled(
    kind: str,
    fits: list[ConstraintFit],
    samples: list[tuple[str, np.ndarray, dict, list]],
    generator: str,
    degree: int,
    weights: Mapping[str, float] | None = None,
) -> ConstraintFit:
    """Pooled fit of one kind with per-repetition spread and leave-one-repetition-out error."""
    idx = [i for i, s in enumerate(samples) if s[0] == kind]

    def stack(ids: list[int]) -> tuple[np.ndarray, dict[str, np.ndarray], list]:
        th = np.concatenate([samples[i][1] for i in ids])
        qs = {k: np.concatenate([samples[i][2][k] for i in ids]) for k in samples[ids[0]][2]}
        return th, qs, [r for i in ids for r in samples[i][3]]

    lo = min(fits[i].theta_range[0] for i in idx)
    hi = max(fits[i].theta_range[1] for i in idx)
    th, qs, rest = stack(idx)
    pool = fit_constraints(kind, th, qs, generator, degree, theta_range=(lo, hi), rest=rest, weights=weights)
    spread_sq: dict[str, list[float]] = {}
    for i in idx:
        for k, v in _rms_between(fits[i], pool, samples[i][1]).items():
            spread_sq.setdefault(k, []).append(v**2)
    loo_sq = _leave_one_out_sq(samples, idx, generator, degree, (lo, hi), weights) if len(idx) >= 2 else {}
    diag = {
        "n_repetitions": len(idx),
        "per_repetition_spread_rad": {k: float(np.sqrt(np.mean(v))) for k, v in spread_sq.items()},
        "leave_one_out_rms_rad": {k: float(np.sqrt(np.mean(v))) for k, v in loo_sq.items()}
        if len(idx) >= 2
        else None,
    }
    return ConstraintFit(kind, (lo, hi), pool.functions, pool.rms_residual_rad, pool.condition_number, diag)


def _leave_one_out_sq(
    samples: list[tuple[str, np.ndarray, dict, list]],
    idx: list[int],
    generator: str,
    degree: int,
    theta_range: tuple[float, float],
    weights: Mapping[str, float] | None = None,
) -> dict[str, list[float]]:
    """Per coordinate, the mean squared error on each repetition of ``idx`` of the pooled fit without it.

    The fit without repetition i is the least-squares solution of the normal equations of the others,
    ``(G - G_i) c = h - h_i`` with ``G_j = A_j^T A_j``, ``h_j = A_j^T q_j`` of each repetition's Legendre design
    ``A_j`` (scaled basis on the pooled range: condition numbers of a few, so the normal equations lose nothing
    that matters), under the other repetitions' rest-pose constraints when there are any (null-space method, as
    :func:`~imupipe.vhc.basis.constrained_lstsq`), and with ``sum_j w_j phi_j = theta`` held as
    :func:`fit_constraints` holds it for a combination generator. Each repetition's samples are read once:
    linear in the number of repetitions, where refitting the stacked samples of the others every time was
    quadratic.
    """
    lo, hi = theta_range
    names = list(samples[idx[0]][2])
    held = _held_weights(generator, weights, samples[idx[0]][2])
    ident = SyncFunction.identity(lo, hi, degree)
    normal: dict[str, tuple[list[np.ndarray], list[np.ndarray], list[int]]] = {}
    for name in names:
        if name == generator:
            continue
        grams, rhs, counts = [], [], []
        for i in idx:
            th, y = samples[i][1], np.asarray(samples[i][2][name], dtype=float)
            ok = np.isfinite(th) & np.isfinite(y)
            a = legendre_design(th[ok], lo, hi, degree)
            grams.append(a.T @ a)
            rhs.append(a.T @ y[ok])
            counts.append(int(ok.sum()))
        normal[name] = (grams, rhs, counts)
    totals = {k: (sum(g), sum(h), sum(n)) for k, (g, h, n) in normal.items()}
    out: dict[str, list[float]] = {}
    for pos, i in enumerate(idx):
        rests = [
            (t_r, _consistent_pose(pose, t_r, held) if held else pose)
            for j in idx
            if j != i
            for t_r, pose in samples[j][3]
        ]
        funcs: dict[str, SyncFunction] = {}
        for name in names:
            if name == generator:
                funcs[name] = ident
                continue
            grams, rhs, counts = normal[name]
            g_all, h_all, n_all = totals[name]
            if n_all - counts[pos] < degree + 1:
                continue  # the others cannot fit this coordinate (fit_constraints leaves it out)
            pts = [(t_r, pose[name]) for t_r, pose in rests if np.isfinite(pose.get(name, np.nan))]
            coef = _normal_lstsq(
                g_all - grams[pos],
                h_all - rhs[pos],
                legendre_design(np.array([t for t, _ in pts]), lo, hi, degree) if pts else None,
                np.array([v for _, v in pts]) if pts else None,
            )
            funcs[name] = SyncFunction(lo, hi, coef)
        _hold_combination(funcs, held, lo, hi, degree)
        for name, f in funcs.items():
            r = samples[i][2][name] - f(samples[i][1])
            out.setdefault(name, []).append(float(np.nanmean(r**2)))
    return out


def _normal_lstsq(g: np.ndarray, h: np.ndarray, c: np.ndarray | None, d: np.ndarray | None) -> np.ndarray:
    """argmin of ``x^T g x - 2 h^T x`` (the least squares with normal equations ``g x = h``) subject to
    ``c x = d``: :func:`~imupipe.vhc.basis.constrained_lstsq` from the normal equations."""
    if c is None or c.size == 0:
        return np.linalg.lstsq(g, h, rcond=None)[0]
    assert d is not None
    xp, null = particular_and_null_space(c, d)
    if null.shape[1] == 0:
        return xp
    z = np.linalg.lstsq(null.T @ g @ null, null.T @ (h - g @ xp), rcond=None)[0]
    return xp + null @ z
