"""Passivity of a 1-DoF admittance-controlled exoskeleton joint (seed 003 §3.4, after Keemink et al. 2018).

The plant, on the link side (seed 003 eq. 3.41)::

    (m_r s + b_r) v = F_s + F_c,                 F_s = F_ext - m_ps s v        (sensed interaction force)

The admittance controller (eq. 3.42-3.44 and the refinements of §3.4.6)::

    F~  = S_f(s) F_s + mu_c / (tau_c s + 1) * s v           force filter S_f = 1/(tau_f s + 1), post-sensor comp.
    v_d = Y_v(s) F~,      Y_v = 1 / (m_v s + b_v + k_v / s)   (target: mass, damper, spring or a combination)
    F_c = K(s) (v_d - v) + k_r^2 (mu_ff s + beta_ff) v_d + k_r G_f F~,   K(s) = K_p + K_I / s

with ``K_p = k_r^2 k_p``, ``K_I = k_r^2 k_I`` (motor-side PI gains reflected through the transmission ratio k_r).
The apparent admittance ``Y_a = v / F_ext`` (eq. 3.45) is passive iff it is positive real: stable and
``Re Y_a(jw) >= 0`` for every w (eq. 3.46-3.47). :func:`passivity_conditions` evaluates the closed-form
conditions of the seed for the chosen parameters; :func:`frequency_check` is the independent numerical test.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from imupipe.balance.rational import Rational
from imupipe.errors import ConfigError


@dataclass(frozen=True)
class AdmittanceParams:
    """Parameters of the 1-DoF admittance loop, SI units (translational names, rotational use is identical).

    Attributes:
        m_r: Lumped robot inertia incl. reflected motor inertia [kg or kg m^2], > 0.
        b_r: Lumped robot damping [N s/m], >= 0.
        m_ps: Post-sensor inertia (cuff) [kg], >= 0.
        k_r: Transmission ratio [-], > 0.
        k_p, k_i: Motor-side velocity PI gains [N s/m], [N/m]; reflected K_p = k_r^2 k_p, K_I = k_r^2 k_i.
        m_v, b_v, k_v: Target (virtual) inertia, damping, stiffness; 0 means the element is absent.
        mu_ff, beta_ff: Feed-forward inertia and damping compensation C_ff = mu_ff s + beta_ff (motor side).
        g_f: Feed-forward force gain G_f [-].
        tau_f: Time constant of a first-order low-pass on the sensed force [s]; 0 = no filter.
        mu_c, tau_c: Post-sensor inertia compensation mu_c / (tau_c s + 1) on measured acceleration [kg], [s].
    """

    m_r: float = 2.0
    b_r: float = 5.0
    m_ps: float = 0.2
    k_r: float = 10.0
    k_p: float = 2.0
    k_i: float = 0.0
    m_v: float = 3.0
    b_v: float = 0.0
    k_v: float = 0.0
    mu_ff: float = 0.0
    beta_ff: float = 0.0
    g_f: float = 0.0
    tau_f: float = 0.0
    mu_c: float = 0.0
    tau_c: float = 0.01

    def __post_init__(self) -> None:
        if self.m_r <= 0 or self.k_r <= 0:
            raise ConfigError("admittance: m_r and k_r must be > 0")
        if min(self.b_r, self.m_ps, self.k_p, self.k_i, self.m_v, self.b_v, self.k_v, self.tau_f) < 0:
            raise ConfigError("admittance: b_r, m_ps, k_p, k_i, m_v, b_v, k_v, tau_f must be >= 0")
        if self.m_v == 0 and self.b_v == 0 and self.k_v == 0:
            raise ConfigError("admittance: the target needs at least one of m_v, b_v, k_v > 0")

    @property
    def K_p(self) -> float:  # noqa: N802 - the seed's symbol
        """Motor-side velocity P gain reflected to the joint, ``k_r^2 k_p`` [N m s/rad] (seed 003's K_p)."""
        return self.k_r**2 * self.k_p

    @property
    def K_I(self) -> float:  # noqa: N802
        """Motor-side velocity I gain reflected to the joint, ``k_r^2 k_i`` [N m/rad] (seed 003's K_I)."""
        return self.k_r**2 * self.k_i


def apparent_admittance(p: AdmittanceParams) -> Rational:
    """Y_a(s) = v / F_ext of the loop in the module docstring (seed 003 eq. 3.45 in the baseline case)."""
    s = Rational.poly(0.0, 1.0)
    one = Rational.const(1.0)
    target_impedance = Rational.poly(p.k_v, p.b_v, p.m_v) / s  # m_v s + b_v + k_v / s
    y_v = one / target_impedance
    k_fb = Rational.poly(p.K_I, p.K_p) / s
    s_f = one / Rational.poly(1.0, p.tau_f)
    comp = Rational.const(p.mu_c) / Rational.poly(1.0, p.tau_c) * s
    c_ff = Rational.poly(p.k_r**2 * p.beta_ff, p.k_r**2 * p.mu_ff)
    # F_c = Gv (S_f F_s + comp v) - K v, with Gv the gain from the filtered force to the control force.
    g_v = k_fb * y_v + c_ff * y_v + Rational.const(p.k_r * p.g_f)
    # (m_r s + b_r) v = (1 + Gv S_f) F_s + (Gv comp - K) v,  F_s = F_ext - m_ps s v
    gain_fs = one + g_v * s_f
    plant = Rational.poly(p.b_r, p.m_r)
    lhs = plant + k_fb - g_v * comp + gain_fs * Rational.poly(0.0, p.m_ps)
    return gain_fs / lhs


@dataclass(frozen=True)
class FrequencyCheck:
    """Result of the numerical positive-real test of Y_a."""

    stable: bool
    min_real_part: float
    omega_at_min_rad_s: float
    passive: bool


def frequency_check(
    p: AdmittanceParams, *, omega_rad_s: np.ndarray | None = None, rtol: float = 1e-9
) -> FrequencyCheck:
    """Positive-real test of Y_a (eq. 3.46-3.47): stable poles and Re Y_a(jw) >= 0 on a dense log grid.

    ``Re Y_a(jw)`` has the sign of ``Re N(jw) Re D(jw) + Im N(jw) Im D(jw)`` (eq. 3.47); that polynomial is
    evaluated (normalised by |N||D|) so that numerical noise cannot hide a small negative lobe.
    """
    y = apparent_admittance(p)
    w = np.logspace(-4, 6, 20001) if omega_rad_s is None else np.asarray(omega_rad_s, dtype=float)
    poles = y.poles()
    scale = max(1.0, float(np.max(np.abs(poles)))) if poles.size else 1.0
    stable = bool(np.all(poles.real <= 1e-9 * scale)) and int(np.sum(np.abs(poles) <= 1e-9 * scale)) <= 1
    n = np.polynomial.polynomial.polyval(1j * w, y.num)
    d = np.polynomial.polynomial.polyval(1j * w, y.den)
    re = (n * np.conj(d)).real / (np.abs(n) * np.abs(d))
    k = int(np.argmin(re))
    return FrequencyCheck(stable, float(re[k]), float(w[k]), bool(stable and re[k] >= -rtol))


@dataclass(frozen=True)
class Condition:
    """One closed-form passivity condition: satisfied when ``margin >= 0``."""

    equation: str
    expression: str
    margin: float
    applies: bool

    @property
    def satisfied(self) -> bool:
        """True when the condition does not apply or holds with a non-negative margin."""
        return (not self.applies) or self.margin >= 0.0


def passivity_conditions(p: AdmittanceParams) -> dict[str, Condition]:
    """The seed's closed-form passivity / coupled-stability conditions for ``p`` (seed 003 eq. 3.48-3.66).

    Each condition is stated for the configuration the seed derives it in; ``applies`` says whether ``p`` is in
    that configuration (e.g. eq. 3.61 only with a force filter and K_I = 0). Margins are in the unit of the
    inequality's left-hand side.
    """
    kp, ki, br, mr, mv, bv = p.K_p, p.K_I, p.b_r, p.m_r, p.m_v, p.b_v
    kr2 = p.k_r**2
    has_ff = p.mu_ff != 0 or p.beta_ff != 0 or p.g_f != 0
    plain = p.tau_f == 0 and p.mu_c == 0 and not has_ff
    mass = mv > 0 and p.k_v == 0
    out: dict[str, Condition] = {}
    out["3.48_inertia"] = Condition(
        "3.48", "m_v - K_p m_r / (K_p + b_r)", mv - kp * mr / (kp + br), mass and bv == 0 and plain
    )
    out["3.49_inertia_integral"] = Condition("3.49", "-b_r K_I", -br * ki, mass and bv == 0 and plain)
    out["3.51_damping"] = Condition("3.51", "b_v", bv, mv == 0 and p.k_v == 0 and plain)
    out["3.52_damping_integral"] = Condition(
        "3.52",
        "(K_p + b_r)(K_p + b_v) - m_r K_I",
        (kp + br) * (kp + bv) - mr * ki,
        mv == 0 and p.k_v == 0 and plain,
    )
    out["3.54_stiffness"] = Condition("3.54", "k_v", p.k_v, mv == 0 and bv == 0 and p.k_v > 0 and plain)
    ff_ok = mass and bv == 0 and p.tau_f == 0 and p.mu_c == 0 and has_ff
    out["3.56_feedforward_inertia"] = Condition(
        "3.56",
        "m_v - ((K_p + beta_ff k_r^2) m_r - (K_p + b_r) mu_ff k_r^2) / ((G_f k_r + 1)(K_p + b_r))",
        mv - ((kp + p.beta_ff * kr2) * mr - (kp + br) * p.mu_ff * kr2) / ((p.g_f * p.k_r + 1) * (kp + br)),
        ff_ok,
    )
    out["3.57_feedforward_integral"] = Condition(
        "3.57", "(beta_ff k_r^2 - b_r) K_I", (p.beta_ff * kr2 - br) * ki, ff_ok
    )
    out["3.61_force_filter"] = Condition(
        "3.61",
        "m_v - m_r K_p / (K_p + b_r) - K_p tau_f",
        mv - mr * kp / (kp + br) - kp * p.tau_f,
        mass and bv == 0 and p.tau_f > 0 and ki == 0 and p.mu_c == 0 and not has_ff,
    )
    out["3.64_post_sensor_compensation"] = Condition(
        "3.64",
        "m_v - K_p (m_r + mu_c) / (K_p + b_r)",
        mv - kp * (mr + p.mu_c) / (kp + br),
        mass and bv == 0 and p.mu_c != 0 and p.tau_f == 0 and not has_ff,
    )
    md = mass and bv > 0 and plain
    out["3.48_mass_damper_inertia"] = Condition(
        "3.48", "m_v - K_p m_r / (K_p + b_r)", mv - kp * mr / (kp + br), md
    )
    out["3.65_mass_damper_integral"] = Condition(
        "3.65",
        "b_v (K_p + b_v)(K_p + b_r) / (b_r m_v + b_v m_r) - K_I",
        bv * (kp + bv) * (kp + br) / (br * mv + bv * mr) - ki if md else 0.0,
        md,
    )
    out["3.66_mass_damper"] = Condition("3.66", "b_v K_I^2", bv * ki**2, md)
    return out


def admittance_report(p: AdmittanceParams) -> dict[str, object]:
    """The contract's ``admittance.json``: ``parameters``, ``conditions`` (each with its value), ``passive``."""
    conds = passivity_conditions(p)
    check = frequency_check(p)
    applicable = [c for c in conds.values() if c.applies]
    return {
        "parameters": asdict(p),
        "conditions": {
            name: {
                "equation": c.equation,
                "expression": c.expression,
                "value": c.margin,
                "applies": c.applies,
                "satisfied": c.satisfied,
            }
            for name, c in conds.items()
        },
        "passive": bool(all(c.satisfied for c in applicable)) if applicable else check.passive,
        "frequency_check": {
            "stable": check.stable,
            "min_normalised_real_part": check.min_real_part,
            "omega_at_min_rad_s": check.omega_at_min_rad_s,
            "passive": check.passive,
        },
    }
