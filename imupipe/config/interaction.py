"""Config sections of the balance and interaction layer (seed 003): foot/seat geometry and the admittance loop.

Field names, units and defaults mirror :class:`imupipe.balance.zmp.SupportGeometry` and
:class:`imupipe.balance.admittance.AdmittanceParams`.
"""

from __future__ import annotations

from pydantic import Field

from imupipe.config._base import _Section


class BalanceConfig(_Section):
    """Support polygon in the sagittal plane relative to the ankle, and the falling-risk threshold."""

    heel_m: float = Field(default=0.06, gt=0, description="[m] Ankle to heel, backwards.", examples=[0.06])
    toe_m: float = Field(default=0.20, gt=0, description="[m] Ankle to toe tip, forwards.", examples=[0.2])
    seat_front_m: float = Field(
        default=-0.25, description="[m] x of the seat's front edge (negative: behind the ankle).", examples=[-0.25]
    )
    seat_depth_m: float = Field(default=0.35, gt=0, description="[m] Depth of the seat contact.", examples=[0.35])
    margin_threshold_m: float = Field(
        default=0.02, description="[m] ZMP margins below this are reported as falling risk.", examples=[0.02]
    )


def _p(default: float, text: str, example: float, *, ge0: bool = True) -> object:
    if ge0:
        return Field(default=default, ge=0, description=text, examples=[example])
    return Field(default=default, description=text, examples=[example])


class AdmittanceConfig(_Section):
    """1-DoF admittance loop of the exoskeleton joint whose passivity is checked (seed 003 eq. 3.41-3.66)."""

    m_r: float = Field(default=2.0, gt=0, description="[kg m^2] Lumped robot inertia (motor reflected).",
                       examples=[2.0])
    b_r: float = _p(5.0, "[N m s/rad] Lumped robot damping; 0: none.", 5.0)  # type: ignore[assignment]
    m_ps: float = _p(0.2, "[kg m^2] Post-sensor (cuff) inertia; 0: none.", 0.2)  # type: ignore[assignment]
    k_r: float = Field(default=10.0, gt=0, description="[-] Transmission ratio.", examples=[10.0])
    k_p: float = _p(2.0, "[N m s/rad] Motor-side velocity P gain; 0: no feedback.", 2.0)  # type: ignore[assignment]
    k_i: float = _p(0.0, "[N m/rad] Motor-side velocity I gain; 0: none (passive pure inertia needs 0).",
                    0.0)  # type: ignore[assignment]
    m_v: float = _p(3.0, "[kg m^2] Target inertia; 0: no inertia element.", 3.0)  # type: ignore[assignment]
    b_v: float = _p(0.0, "[N m s/rad] Target damping; 0: no damper.", 0.0)  # type: ignore[assignment]
    k_v: float = _p(0.0, "[N m/rad] Target stiffness; 0: no spring.", 0.0)  # type: ignore[assignment]
    mu_ff: float = _p(0.0, "[kg m^2] Feed-forward inertia compensation; 0: none.", 0.0,
                      ge0=False)  # type: ignore[assignment]
    beta_ff: float = _p(0.0, "[N m s/rad] Feed-forward damping compensation; 0: none.", 0.0,
                        ge0=False)  # type: ignore[assignment]
    g_f: float = _p(0.0, "[-] Feed-forward force gain; 0: none.", 0.0, ge0=False)  # type: ignore[assignment]
    tau_f: float = _p(0.0, "[s] Force low-pass time constant; 0: no filter.", 0.0)  # type: ignore[assignment]
    mu_c: float = _p(0.0, "[kg m^2] Post-sensor inertia compensation; 0: none.", 0.0,
                     ge0=False)  # type: ignore[assignment]
    tau_c: float = Field(default=0.01, gt=0, description="[s] Time constant of the compensation filter.",
                         examples=[0.01])
