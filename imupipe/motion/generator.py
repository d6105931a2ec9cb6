"""Choice of the motion generator theta among the coordinates, per phase (seed 004 §5.3.1, §6.1).

For each transition phase and each candidate coordinate the score reports: the direction and net range
[rad], the signal-to-noise ratio (range / angle uncertainty), the fraction of sample steps against the
direction, every reversal span (time, size) classified noise or motion (:mod:`imupipe.motion.monotone`) and the
largest reversal [rad]. A candidate is *monotonic enough* in a phase when every reversal is noise and its SNR
reaches ``min_snr``. One generator serves the whole trial (``vhc.json`` names one). ``"auto"`` takes, among
the candidates monotonic enough in every phase, the one that best explains the others: the smallest RMS
residual of a degree-``degree`` polynomial fit q_j ~ phi_j(theta) of every other coordinate (the very
constraints of seed eq. 5.1; a generator in which the others are low-order polynomials gives smooth,
non-stiff reduced dynamics), ties broken by the SNR. When no coordinate is monotonic enough (real sit-downs that
overshoot reverse every joint and segment angle), ``"auto"`` takes the most monotone linear combination of the
joints (:mod:`imupipe.motion.combination`), named ``"combination"``, if it is monotonic enough itself. The chosen
theta is made monotone within its uncertainty by weighted isotonic regression, and the departure from the
measured theta is reported. ``GeneratorChoice.weights`` gives theta over the joints (``theta = w^T q``), which
the VHC fit and the controller keep.

A sit-down that overshoots (the thigh turns past its seated angle after the landing and settles back) reverses
every coordinate at its end. When no coordinate is monotonic enough over the whole phases, a coordinate whose
only motion reversal in a phase is the trailing one after the sit-down's seat-on is scored on the phase's
monotone core, cut at its turn (:mod:`imupipe.motion.trim`); among those the constraint residual ranks as above,
and only when none qualifies does ``"auto"`` take the combination. The arm's coordinates (:data:`ARM_COORDINATES`)
are candidates only when no coordinate of the legs and trunk qualifies, whole or on its cores: a shoulder that
rises monotonically while the person pushes on armrests is a strategy, not the rise. ``PhaseGenerator.start_index..end_index``
is then the core (what the VHC fit and the controller use) and ``PhaseGenerator.trimmed`` the part cut off.

A rise whose joints move while the chosen generator still rests on the seat (a quasi-static rise: the trunk leans
before the thighs turn) is used from the generator's onset, the seated lead reported the same way
(:mod:`imupipe.motion.lead`; ``GeneratorParams.low_floor_rad_s``, ``min_rest_s``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.polynomial import legendre as leg

from imupipe.conventions import JOINTS, joint_weights
from imupipe.errors import MotionGeneratorError
from imupipe.motion.combination import most_monotone_combination
from imupipe.motion.lead import LeadParams, leading_stall
from imupipe.motion.monotone import MonotoneTheta, PhaseLike, ReversalSpan, monotone_theta, reversal_spans
from imupipe.motion.params import PhaseParams
from imupipe.motion.trim import Trim, trailing_turn

#: The arm's coordinates (its segment angle and the shoulder): ``"auto"`` takes one of them as the generator only
#: when no other coordinate is monotonic enough, whole or on its phases' cores.
ARM_COORDINATES = ("shoulder", "arm")

#: Name of the generator that is the most monotone combination of the joints (``GeneratorChoice.weights``).
COMBINATION = "combination"


@dataclass(frozen=True)
class GeneratorParams:
    """Settings of :func:`choose_generator`.

    Attributes:
        reversal_k: A reversal smaller than reversal_k x (1-sigma of the angle difference) is noise (typ. 4).
        min_snr: Smallest range / uncertainty for a generator (typ. 10).
        default_std_rad: Angle uncertainty [rad] where ``q_std`` lacks a coordinate (typ. 0.005, ~0.3 deg).
        candidates: Coordinates considered by ``"auto"``; None = every coordinate given.
        degree: Polynomial degree of the constraint fit that ranks the monotonic candidates (seed: 3).
        low_floor_rad_s: Theta rests while it turns slower than this [rad/s] (typ. 0.05; the ``[motion]`` key of
            the phases' rest threshold, whose default it is): a rise whose joints move while theta rests, for
            ``min_rest_s`` or longer before seat-off, is used from theta's onset (:mod:`imupipe.motion.lead`).
        min_rest_s: The shortest such seated lead [s] (typ. 0.15; the phases' shortest rest, same key).
        velocity_window_s: Window of the rates' local quadratic fit in that test [s] (typ. 0.2; same key).
    """

    reversal_k: float = 4.0
    min_snr: float = 10.0
    default_std_rad: float = 0.005
    candidates: tuple[str, ...] | None = None
    degree: int = 3
    low_floor_rad_s: float = PhaseParams.low_floor_rad_s
    min_rest_s: float = PhaseParams.min_rest_s
    velocity_window_s: float = PhaseParams.velocity_window_s


@dataclass(frozen=True)
class CandidateScore:
    """Monotonicity of one coordinate over one phase (angles in [rad])."""

    name: str
    increasing: bool
    range_rad: float
    snr: float
    reversal_fraction: float
    largest_reversal_rad: float
    largest_reversal_noise_rad: float
    spans: tuple[ReversalSpan, ...]
    monotonic: bool

    def to_json(self) -> dict[str, Any]:
        """The score as in ``generator.json`` (ranges [rad], the reversals that are motion, not noise)."""
        motion = [s.to_json() for s in self.spans if not s.is_noise]
        return {
            "name": self.name,
            "increasing": self.increasing,
            "range_rad": self.range_rad,
            "snr": self.snr,
            "reversal_fraction": self.reversal_fraction,
            "largest_reversal_rad": self.largest_reversal_rad,
            "largest_reversal_noise_rad": self.largest_reversal_noise_rad,
            "monotonic": self.monotonic,
            "n_noise_reversals": len(self.spans) - len(motion),
            "motion_reversals": motion,
        }


@dataclass(frozen=True)
class PhaseGenerator:
    """The generator over one phase: samples ``start_index..end_index`` (inclusive; the phase's core when
    ``trimmed``), scores of every candidate (the chosen one's over the core when a tail was cut, over the whole
    phase otherwise), and the chosen theta made monotone (``theta.theta_rad`` has end - start + 1 samples, NaN
    where the measured theta was NaN). ``trimmed``: the part of the phase cut off, after the generator's turn
    (``part="tail"``, :mod:`imupipe.motion.trim`) or before its onset in a rise whose joints moved while it
    rested on the seat (``part="lead"``, :mod:`imupipe.motion.lead`); None when the phase is used whole."""

    kind: str
    start_index: int
    end_index: int
    scores: dict[str, CandidateScore]
    theta: MonotoneTheta
    trimmed: Trim | None = None


@dataclass(frozen=True)
class GeneratorChoice:
    """The trial's motion generator ``name`` and, per phase, its monotone theta and the candidates' scores.

    ``constraint_residual_rad``: for ``"auto"`` with several monotonic candidates, each one's RMS residual of
    the polynomial constraint fit of the other coordinates [rad] (the ranking criterion).
    ``weights``: theta as a combination of the joints, ``theta = sum_j w_j q_j`` (``{joint: w_j}`` [-]; a joint:
    itself, a segment: the joints below it, :func:`imupipe.conventions.joint_weights`); the VHC fit keeps
    ``sum_j w_j Phi_j(theta) = theta`` and the controller uses the same theta. Empty: unknown (a coordinate
    outside the contract's names).
    """

    name: str
    phases: tuple[PhaseGenerator, ...]
    constraint_residual_rad: dict[str, float] = field(default_factory=dict)
    weights: dict[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """``generator.json``: the generator, its weights, the candidates' scores and each phase's theta."""
        return {
            "generator": self.name,
            "generator_weights": dict(self.weights),
            "constraint_residual_rad": self.constraint_residual_rad,
            "phases": [
                {
                    "kind": p.kind,
                    "trimmed": p.trimmed.to_json() if p.trimmed is not None else None,
                    "max_departure_rad": p.theta.max_departure_rad,
                    "rms_departure_rad": p.theta.rms_departure_rad,
                    "max_departure_sigma": p.theta.max_departure_sigma,
                    "candidates": [s.to_json() for s in p.scores.values()],
                }
                for p in self.phases
            ],
        }

    def phase_trims(self) -> list[dict[str, Any] | None]:
        """Per phase in order, its trimmed part as JSON (:meth:`Trim.to_json`), None where nothing was cut."""
        return [p.trimmed.to_json() if p.trimmed is not None else None for p in self.phases]


def score_candidate(
    name: str, time_s: np.ndarray, q_rad: np.ndarray, std_rad: np.ndarray, params: GeneratorParams
) -> CandidateScore:
    """Monotonicity, range and SNR of one coordinate over one phase (NaN samples ignored)."""
    ok = np.isfinite(q_rad)
    t, x, sd = time_s[ok], q_rad[ok], np.where(np.isfinite(std_rad[ok]), std_rad[ok], params.default_std_rad)
    if x.size < 3:
        return CandidateScore(name, True, 0.0, 0.0, 1.0, float("inf"), float("nan"), (), False)
    edge = max(1, x.size // 20)
    net = float(np.median(x[-edge:]) - np.median(x[:edge]))
    increasing = net >= 0.0
    steps = np.diff(x) * (1.0 if increasing else -1.0)
    spans = tuple(reversal_spans(t, x, sd, increasing, params.reversal_k))
    big = max(spans, key=lambda s: s.size_rad / s.noise_rad, default=None)
    snr = abs(net) / float(np.median(sd))
    monotonic = all(s.is_noise for s in spans) and snr >= params.min_snr
    return CandidateScore(
        name,
        increasing,
        abs(net),
        float(snr),
        float(np.mean(steps < 0)),
        big.size_rad if big else 0.0,
        big.noise_rad if big else 0.0,
        spans,
        monotonic,
    )


def choose_generator(
    time_s: np.ndarray,
    q: Mapping[str, np.ndarray],
    q_std: Mapping[str, np.ndarray],
    phases: Sequence[PhaseLike],
    *,
    generator: str = "auto",
    params: GeneratorParams | None = None,
) -> GeneratorChoice:
    """Choose the motion generator theta and make it monotone in every phase.

    Args:
        time_s: Sample times (N,) [s].
        q: Angles (N,) [rad] by coordinate name.
        q_std: Their 1-sigma uncertainty (N,) [rad]; missing names use ``params.default_std_rad``.
        phases: The transitions to use (anything with ``kind``, ``start_index``, ``end_index``), e.g.
            ``PhasesResult.transitions``.
        generator: A coordinate name, ``"combination"`` (the most monotone linear combination of the joints,
            :mod:`imupipe.motion.combination`), or ``"auto"``: the best monotonic coordinate, or the combination
            when no single coordinate is monotonic enough.
        params: :class:`GeneratorParams`.

    Raises:
        MotionGeneratorError: No phase given, an unknown name, or no coordinate (nor, for ``"auto"``, the
            combination) monotonic enough (the message names each candidate's largest reversal against its noise
            level).
    """
    p = params or GeneratorParams()
    t = np.asarray(time_s, dtype=float)
    if not phases:
        raise MotionGeneratorError("no transition phase to choose a motion generator on; check phases.json")
    if generator == COMBINATION:
        return _combination_choice(t, q, q_std, phases, p, None)
    names = list(p.candidates or q) if generator == "auto" else [generator]
    missing = [n for n in names if n not in q]
    if missing:
        raise MotionGeneratorError(
            f"motion generator candidate(s) {missing} not among the coordinates {sorted(q)}"
            f" (or {COMBINATION!r}: the most monotone combination of the joints)"
        )
    qa_all = {n: np.asarray(v, dtype=float) for n, v in q.items()}
    qa = {n: qa_all[n] for n in names}
    sd = {
        n: np.asarray(q_std[n], dtype=float) if n in q_std else np.full(t.size, p.default_std_rad)
        for n in names
    }
    scores = []
    for ph in phases:
        sl = slice(ph.start_index, ph.end_index + 1)
        scores.append({n: score_candidate(n, t[sl], qa[n][sl], sd[n][sl], p) for n in names})
    # The body's coordinates first, the arm's only when none of them serves: the arm moves as the person chooses
    # (pushing on armrests, swinging forward), the legs and the trunk carry the rise whatever the strategy.
    body = [n for n in names if n not in ARM_COORDINATES]
    pools = [body, names] if generator == "auto" and 0 < len(body) < len(names) else [names]
    for pool in pools:
        per_phase = [{n: sc[n] for n in pool} for sc in scores]
        good = [n for n in pool if all(sc[n].monotonic for sc in per_phase)]
        trims: list[dict[str, Trim]] = [{} for _ in phases]
        if not good:  # the phases' monotone cores: sit-downs that overshoot, cut at the generator's turn
            per_phase, trims = _cores(pool, t, qa, sd, phases, per_phase, p)
            good = [n for n in pool if all(sc[n].monotonic for sc in per_phase)]
        if good:
            break
    # every candidate's score is reported (generator.json), the pool's as it was judged (cores where cut)
    per_phase = [{**every, **judged} for every, judged in zip(scores, per_phase, strict=True)]
    if not good:
        single = _no_generator_message(names, phases, per_phase, p)
        if generator == "auto":
            return _combination_choice(t, q, q_std, phases, p, single)
        raise MotionGeneratorError(single)
    ends = {n: [tr[n].start_index if n in tr else ph.end_index for ph, tr in zip(phases, trims, strict=True)]
            for n in good}  # fmt: skip
    if len(good) > 1:
        resid = {n: _constraint_residual(n, t, qa_all, sd[n], phases, ends[n], per_phase, p) for n in good}
        name = min(good, key=lambda n: (resid[n], -min(sc[n].snr for sc in per_phase)))
    else:
        name, resid = good[0], {}
    out = [
        _phase_generator(name, t, qa_all, q_std, ph, sc, end, tr.get(name), p)
        for ph, sc, tr, end in zip(phases, per_phase, trims, ends[name], strict=True)
    ]
    return GeneratorChoice(
        name, tuple(out), {n: float(r) for n, r in resid.items()}, coordinate_weights(name)
    )


def _cores(
    names: list[str],
    t: np.ndarray,
    qa: dict[str, np.ndarray],
    sd: dict[str, np.ndarray],
    phases: Sequence[PhaseLike],
    per_phase: list[dict[str, CandidateScore]],
    p: GeneratorParams,
) -> tuple[list[dict[str, CandidateScore]], list[dict[str, Trim]]]:
    """Per phase, each candidate's score over its monotone core where its trailing reversal after the landing
    may be trimmed (:func:`imupipe.motion.trim.trailing_turn`) and the core is monotonic enough, else its score
    over the whole phase; and the trims made, per phase ``{name: Trim}``."""
    scores: list[dict[str, CandidateScore]] = []
    trims: list[dict[str, Trim]] = []
    for ph, sc in zip(phases, per_phase, strict=True):
        here, cut = dict(sc), {}
        for n in names:
            if sc[n].monotonic:
                continue
            trim = trailing_turn(n, t, qa[n], sc[n].spans, ph)
            if trim is None:
                continue
            sl = slice(ph.start_index, trim.start_index + 1)
            core = score_candidate(n, t[sl], qa[n][sl], sd[n][sl], p)
            if core.monotonic and core.increasing == sc[n].increasing:
                here[n], cut[n] = core, trim
        scores.append(here)
        trims.append(cut)
    return scores, trims


def _combination_choice(
    t: np.ndarray,
    q: Mapping[str, np.ndarray],
    q_std: Mapping[str, np.ndarray],
    phases: Sequence[PhaseLike],
    p: GeneratorParams,
    single: str | None,
) -> GeneratorChoice:
    """The most monotone combination of the joints (:mod:`imupipe.motion.combination`) as the generator
    ``"combination"``, scored and made monotone like any candidate.

    Raises:
        MotionGeneratorError: No combination, or it reverses beyond its noise in some phase (the message adds
            its largest reversal to ``single``, the single coordinates' verdict).
    """
    joints = [j for j in JOINTS if j in q]
    comb = most_monotone_combination(t, q, phases, joints)
    if comb is None:
        why = f"no combination of the joints {joints} makes progress over the phases"
        raise MotionGeneratorError("; ".join(x for x in (single, why) if x))
    theta = comb.series(q)
    sd = comb.std(q_std, p.default_std_rad, t.size)
    per_phase = []
    for ph in phases:
        sl = slice(ph.start_index, ph.end_index + 1)
        per_phase.append({COMBINATION: score_candidate(COMBINATION, t[sl], theta[sl], sd[sl], p)})
    if not all(sc[COMBINATION].monotonic for sc in per_phase):
        text = _no_generator_message([COMBINATION], phases, per_phase, p)
        formula = combination_formula(comb.weights)
        raise MotionGeneratorError(
            (f"{single}; " if single else "")
            + text.replace("no coordinate is monotonic enough to be the motion generator: ", "")
            + f" (the most monotone combination of the joints, {formula})"
        )
    with_theta = {**{n: np.asarray(v, dtype=float) for n, v in q.items()}, COMBINATION: theta}
    std = {**q_std, COMBINATION: sd}
    out = [
        _phase_generator(COMBINATION, t, with_theta, std, ph, sc, ph.end_index, None, p)
        for ph, sc in zip(phases, per_phase, strict=True)
    ]
    return GeneratorChoice(COMBINATION, tuple(out), {}, dict(comb.weights))


def _phase_generator(
    name: str,
    t: np.ndarray,
    q: Mapping[str, np.ndarray],
    q_std: Mapping[str, np.ndarray],
    ph: PhaseLike,
    scores: dict[str, CandidateScore],
    end: int,
    tail: Trim | None,
    p: GeneratorParams,
) -> PhaseGenerator:
    """The generator ``name`` (``q[name]``) over phase ``ph`` up to sample ``end`` (its core's, after a tail
    ``tail``), from the rise's onset when it has a seated lead (:func:`imupipe.motion.lead.leading_stall`),
    made monotone."""
    increasing = scores[name].increasing
    lead = None
    if tail is None:
        limits = LeadParams(
            p.low_floor_rad_s, p.min_rest_s, p.reversal_k, p.default_std_rad, p.velocity_window_s
        )
        lead = leading_stall(name, t, q, q_std, ph, increasing=increasing, params=limits)
    start = lead.end_index if lead is not None else ph.start_index
    sd = np.asarray(q_std[name], dtype=float) if name in q_std else np.full(t.size, p.default_std_rad)
    sl = slice(start, end + 1)
    mono = _monotone_with_nan(np.asarray(q[name], dtype=float)[sl], sd[sl], increasing, p)
    return PhaseGenerator(ph.kind, start, end, scores, mono, tail if tail is not None else lead)


def combination_formula(weights: Mapping[str, float]) -> str:
    """``theta = w^T q`` in words, e.g. ``"ankle + knee + 0.5 hip"`` or ``"knee - 0.26 ankle"``."""
    out = ""
    for j, w in weights.items():
        mag = "" if abs(w) == 1.0 else f"{abs(w):.3g} "
        sign = ("-" if w < 0 else "") if not out else (" - " if w < 0 else " + ")
        out += f"{sign}{mag}{j}"
    return out or "0"


def coordinate_weights(name: str) -> dict[str, float]:
    """``{joint: w_j}`` of a coordinate (:func:`imupipe.conventions.joint_weights`); ``{}`` outside the contract."""
    try:
        return joint_weights(name)
    except KeyError:
        return {}


def _constraint_residual(
    name: str,
    t: np.ndarray,
    q: dict[str, np.ndarray],
    sd: np.ndarray,
    phases: Sequence[PhaseLike],
    ends: list[int],
    per_phase: list[dict[str, CandidateScore]],
    p: GeneratorParams,
) -> float:
    """RMS [rad] over phases (each up to its sample ``ends[i]``: the phase's end, or its core's) and other
    coordinates of q_j - phi_j(theta), phi_j of degree ``p.degree``."""
    sq: list[float] = []
    for ph, end, sc in zip(phases, ends, per_phase, strict=True):
        sl = slice(ph.start_index, end + 1)
        th = _monotone_with_nan(q[name][sl], sd[sl], sc[name].increasing, p).theta_rad
        for other, values in q.items():
            y = values[sl]
            ok = np.isfinite(th) & np.isfinite(y)
            if other == name or ok.sum() <= p.degree + 1 or np.ptp(th[ok]) <= 0:
                continue
            x = 2.0 * (th[ok] - th[ok].min()) / np.ptp(th[ok]) - 1.0
            fit = leg.legval(x, leg.legfit(x, y[ok], p.degree))
            sq.append(float(np.mean((y[ok] - fit) ** 2)))
    return float(np.sqrt(np.mean(sq))) if sq else 0.0


def _monotone_with_nan(x: np.ndarray, sd: np.ndarray, increasing: bool, p: GeneratorParams) -> MonotoneTheta:
    ok = np.isfinite(x)
    sd = np.where(np.isfinite(sd), sd, p.default_std_rad)
    m = monotone_theta(x[ok], sd[ok], increasing)
    full = np.full(x.shape, np.nan)
    full[ok] = m.theta_rad
    return MonotoneTheta(full, increasing, m.max_departure_rad, m.rms_departure_rad, m.max_departure_sigma)


def _no_generator_message(
    names: list[str],
    phases: Sequence[PhaseLike],
    per_phase: list[dict[str, CandidateScore]],
    p: GeneratorParams,
) -> str:
    worst = []
    for n in names:
        i = int(
            np.argmax(
                [
                    sc[n].largest_reversal_rad / max(sc[n].largest_reversal_noise_rad, 1e-12)
                    for sc in per_phase
                ]
            )
        )
        s = per_phase[i][n]
        worst.append(
            f"{n} reverses {s.largest_reversal_rad:.3g} rad vs noise {s.largest_reversal_noise_rad:.2g} rad "
            f"(k={p.reversal_k:g}) in {phases[i].kind} #{i}, SNR {s.snr:.3g}"
        )
    return "no coordinate is monotonic enough to be the motion generator: " + "; ".join(worst)
