"""Config sections of the balance and interaction layer (seed 003): foot/seat geometry, the admittance loop
whose passivity is checked, the wearer model, the assist-as-needed admittance and the transparency sweep.

Field names and units mirror :class:`imupipe.balance.zmp.SupportGeometry`,
:class:`imupipe.balance.admittance.AdmittanceParams`, :class:`imupipe.balance.transparency.WearerModel` and
:class:`imupipe.balance.assist.AssistParams` (``[transparency]`` is read field by field).
"""

from __future__ import annotations

from pydantic import Field, field_validator, model_validator

from imupipe.balance.admittance import AdmittanceParams
from imupipe.balance.assist import AssistParams
from imupipe.balance.transparency import AssistedSimParams, WearerModel, beta_sweep
from imupipe.balance.zmp import SupportGeometry
from imupipe.config._base import _Section, signature_default


class BalanceConfig(_Section):
    """Support polygon in the sagittal plane relative to the ankle, and the falling-risk threshold (defaults:
    :class:`imupipe.balance.zmp.SupportGeometry`'s)."""

    heel_m: float = Field(
        default=SupportGeometry.heel_m, gt=0, description="[m] Ankle to heel, backwards.", examples=[0.06]
    )
    toe_m: float = Field(
        default=SupportGeometry.toe_m, gt=0, description="[m] Ankle to toe tip, forwards.", examples=[0.2]
    )
    seat_front_m: float = Field(
        default=SupportGeometry.seat_front_m,
        description="[m] x of the seat's front edge (negative: behind the ankle).",
        examples=[-0.25],
    )
    seat_depth_m: float = Field(
        default=SupportGeometry.seat_depth_m,
        gt=0,
        description="[m] Depth of the seat contact.",
        examples=[0.35],
    )
    margin_threshold_m: float = Field(
        default=SupportGeometry.margin_threshold_m,
        description="[m] ZMP margins below this are reported as falling risk.",
        examples=[0.02],
    )
    seat_clearance_m: float = Field(
        default=SupportGeometry.seat_clearance_m,
        gt=0,
        description="[m] Rise of the hip joint centre above its seated-rest height at which "
        "the seat stops bearing load (seat-off; seat-on on the way down).",
        examples=[0.02],
    )
    zmp_physical_limit_m: float = Field(
        default=SupportGeometry.zmp_physical_limit_m,
        gt=0,
        description="[m] A ZMP farther than this outside the support is not a body's on its feet (about the CoM "
        "height: that far out needs a horizontal CoM acceleration of ~1 g): balance.json non_physical, with its "
        "cause, not counted as falling risk or in the minimum margin.",
        examples=[1.0],
    )
    min_vertical_force_fraction: float = Field(
        default=SupportGeometry.min_vertical_force_fraction,
        ge=0,
        lt=1,
        description="[-] Vertical ground force per body weight below which the ZMP is undefined (near flight): "
        "non-physical too; 0: only a ZMP beyond zmp_physical_limit_m is.",
        examples=[0.1],
    )


def _p(default: float, text: str, example: float, *, ge0: bool = True) -> object:
    if ge0:
        return Field(default=default, ge=0, description=text, examples=[example])
    return Field(default=default, description=text, examples=[example])


class AdmittanceConfig(_Section):
    """1-DoF admittance loop of the exoskeleton joint whose passivity is checked (seed 003 eq. 3.41-3.66; defaults:
    :class:`imupipe.balance.admittance.AdmittanceParams`'s)."""

    m_r: float = Field(
        default=AdmittanceParams.m_r,
        gt=0,
        description="[kg m^2] Lumped robot inertia (motor reflected).",
        examples=[2.0],
    )
    b_r: float = _p(AdmittanceParams.b_r, "[N m s/rad] Lumped robot damping; 0: none.", 5.0)  # type: ignore[assignment]
    m_ps: float = _p(AdmittanceParams.m_ps, "[kg m^2] Post-sensor (cuff) inertia; 0: none.", 0.2)  # type: ignore[assignment]
    k_r: float = Field(
        default=AdmittanceParams.k_r, gt=0, description="[-] Transmission ratio.", examples=[10.0]
    )
    k_p: float = _p(AdmittanceParams.k_p, "[N m s/rad] Motor-side velocity P gain; 0: no feedback.", 2.0)  # type: ignore[assignment]
    k_i: float = _p(
        AdmittanceParams.k_i,
        "[N m/rad] Motor-side velocity I gain; 0: none (passive pure inertia needs 0).",
        0.0,
    )  # type: ignore[assignment]
    m_v: float = _p(AdmittanceParams.m_v, "[kg m^2] Target inertia; 0: no inertia element.", 3.0)  # type: ignore[assignment]
    b_v: float = _p(AdmittanceParams.b_v, "[N m s/rad] Target damping; 0: no damper.", 0.0)  # type: ignore[assignment]
    k_v: float = _p(AdmittanceParams.k_v, "[N m/rad] Target stiffness; 0: no spring.", 0.0)  # type: ignore[assignment]
    mu_ff: float = _p(
        AdmittanceParams.mu_ff, "[kg m^2] Feed-forward inertia compensation; 0: none.", 0.0, ge0=False
    )  # type: ignore[assignment]
    beta_ff: float = _p(
        AdmittanceParams.beta_ff, "[N m s/rad] Feed-forward damping compensation; 0: none.", 0.0, ge0=False
    )  # type: ignore[assignment]
    g_f: float = _p(AdmittanceParams.g_f, "[-] Feed-forward force gain; 0: none.", 0.0, ge0=False)  # type: ignore[assignment]
    tau_f: float = _p(AdmittanceParams.tau_f, "[s] Force low-pass time constant; 0: no filter.", 0.0)  # type: ignore[assignment]
    mu_c: float = _p(
        AdmittanceParams.mu_c, "[kg m^2] Post-sensor inertia compensation; 0: none.", 0.0, ge0=False
    )  # type: ignore[assignment]
    tau_c: float = Field(
        default=AdmittanceParams.tau_c,
        gt=0,
        description="[s] Time constant of the compensation filter.",
        examples=[0.01],
    )


class WearerConfig(_Section):
    """The wearer as a torque source in the assisted simulations (:class:`imupipe.balance.transparency.WearerModel`)."""

    share: float = Field(
        default=0.4,
        ge=0,
        description="[-] Share of the inverse-dynamics torque the wearer supplies; 0: paralysed, 1: healthy.",
        examples=[0.4],
    )
    delay_s: float = Field(
        default=WearerModel.delay_s,
        ge=0,
        description="[s] Neuromuscular delay of the wearer's torque; 0: none.",
        examples=[0.1],
    )
    noise_nm: float = Field(
        default=WearerModel.noise_nm,
        ge=0,
        description="[N m] Std of white noise on the wearer's torque; 0: none.",
        examples=[1.0],
    )
    seed: int = Field(
        default=WearerModel.seed,
        ge=0,
        description="[-] Seed of the torque noise (0 is a seed like any other).",
        examples=[0],
    )


class AssistConfig(_Section):
    """Variable admittance of the assist-as-needed loop, eq. 4.34-4.39 (:class:`imupipe.balance.assist.AssistParams`)."""

    inertia_kg_m2: float = _p(5.0, "[kg m^2] Virtual inertia M_d; 0: the first-order model of eq. 4.35.", 5.0)  # type: ignore[assignment]
    damping_pos_nms: float = _p(
        100.0, "[N m s/rad] B_p0, damping when the wearer pushes along the plan; 0: none.", 100.0
    )  # type: ignore[assignment]
    damping_neg_nms: float = _p(
        100.0, "[N m s/rad] B_n0, damping when the wearer pushes against it; 0: none.", 100.0
    )  # type: ignore[assignment]
    stiffness_pos_nm: float = _p(
        500.0, "[N m/rad] K_p0, stiffness when pushing along the plan; 0: none.", 500.0
    )  # type: ignore[assignment]
    stiffness_neg_nm: float = _p(500.0, "[N m/rad] K_n0, stiffness when pushing against it; 0: none.", 500.0)  # type: ignore[assignment]
    alpha_pos: float = _p(
        AssistParams.alpha_pos,
        "[N m s/rad] alpha_p, damping added per unit torque share; 0: constant.",
        10.0,
        ge0=False,
    )  # type: ignore[assignment]
    alpha_neg: float = _p(
        AssistParams.alpha_neg,
        "[N m s/rad] alpha_n, damping removed per unit torque share; 0: constant.",
        10.0,
        ge0=False,
    )  # type: ignore[assignment]
    beta_pos: float = _p(
        AssistParams.beta_pos,
        "[N m/rad] beta_p, stiffness added per unit torque share; 0: constant.",
        100.0,
        ge0=False,
    )  # type: ignore[assignment]
    beta_neg: float = _p(
        AssistParams.beta_neg,
        "[N m/rad] beta_n, stiffness removed per unit torque share; 0: constant.",
        100.0,
        ge0=False,
    )  # type: ignore[assignment]
    min_damping_nms: float = Field(
        default=AssistParams.min_damping_nms,
        gt=0,
        description="[N m s/rad] Floor of the variable damping.",
        examples=[1.0],
    )
    min_stiffness_nm: float = _p(
        AssistParams.min_stiffness_nm, "[N m/rad] Floor of the variable stiffness; 0: may vanish.", 1.0
    )  # type: ignore[assignment]
    max_share: float = Field(
        default=2.0,
        gt=0,
        description="[-] Cap of the torque share |T~_h / T_id| of eq. 4.37 "
        "(it diverges where the required torque crosses zero); inf: no cap.",
        examples=[2.0],
    )


class TransparencyConfig(_Section):
    """The assisted sit-to-stand simulations: beta sweep (eq. 4.66-4.67) and the admittance loop (beta = 1)."""

    enabled: bool = Field(
        default=True,
        description="[-] Simulate the beta sweep and the admittance loop "
        "(transparency.json, admittance.json 'loop').",
        examples=[True],
    )
    betas: list[float] = Field(
        default=list(signature_default(beta_sweep, "betas")),
        min_length=1,
        max_length=21,
        description="[-] Transparency values of the sweep, each in [0, 1] (0: tutoring, 1: transparent).",
        examples=[[0.0, 0.5, 1.0]],
    )
    bandwidth_rad_s: float = Field(
        default=20.0,
        gt=0,
        description="[rad/s] Inner-loop bandwidth (gains M(q) w^2, M(q) 2 zeta w).",
        examples=[20.0],
    )
    damping_ratio: float = Field(
        default=AssistedSimParams.damping_ratio,
        gt=0,
        description="[-] Inner-loop damping ratio zeta.",
        examples=[1.0],
    )
    nominal_share: float = Field(
        default=AssistedSimParams.nominal_share,
        ge=0,
        le=1,
        description="[-] Share of the inverse-dynamics torque the "
        "exoskeleton expects from the wearer; 0: it supplies it all.",
        examples=[0.3],
    )
    dt_s: float = Field(
        default=0.004,
        gt=0,
        le=0.05,
        description="[s] Integration step of the assisted simulations.",
        examples=[0.004],
    )

    @field_validator("betas")
    @classmethod
    def _betas_in_unit_interval(cls, v: list[float]) -> list[float]:
        bad = [b for b in v if not 0.0 <= b <= 1.0]
        if bad:
            raise ValueError(f"every beta must be in [0, 1], got {bad}")
        if len(set(v)) != len(v):
            raise ValueError("betas must be distinct")
        return v

    @model_validator(mode="after")
    def _step_resolves_the_bandwidth(self) -> TransparencyConfig:
        if self.bandwidth_rad_s * self.dt_s > 0.5:
            raise ValueError(
                f"dt_s = {self.dt_s} s is too coarse for bandwidth_rad_s = {self.bandwidth_rad_s} "
                "(needs bandwidth_rad_s * dt_s <= 0.5)"
            )
        return self
