"""The one config schema: a frozen, validated pydantic v2 model per stage, unknown keys rejected.

Every field carries a description that states its unit in brackets (``[Hz]``, ``[rad]``, ``[-]`` for
dimensionless numbers and names), what ``None``/zero means where it is allowed, and a typical value in
``examples``. ``tests/pipeline/test_config_documented.py`` enforces this, and that every field is read somewhere in
the package. Relative paths are resolved against the folder of the config file that names them.
"""

from __future__ import annotations

import math
from typing import Any, Literal

from pydantic import Field, model_validator

from imupipe.config._base import _Section, signature_default
from imupipe.config.interaction import (
    AdmittanceConfig,
    AssistConfig,
    BalanceConfig,
    TransparencyConfig,
    WearerConfig,
)
from imupipe.config.quality import QualityConfig
from imupipe.config.sensing import AnglesConfig, FusionConfig, InputConfig
from imupipe.control.constraint_choice import DEFAULT_MIN_RATE_FLOOR_RAD_S
from imupipe.control.feasible import DEFAULT_MAX_INTERVALS, DEFAULT_N_INTERVALS
from imupipe.control.feasible_rom import DEFAULT_ROM_DEG
from imupipe.control.synthesis import build_controller_problem
from imupipe.motion.generator import GeneratorParams, choose_generator
from imupipe.motion.params import PhaseParams
from imupipe.simulation.closed_loop import SimulationOptions
from imupipe.simulation.perturbed import simulate_perturbed
from imupipe.vhc.fit import VhcParams

__all__ = [
    "AdmittanceConfig",
    "AnglesConfig",
    "BalanceConfig",
    "Config",
    "ControlConfig",
    "FusionConfig",
    "HumanConfig",
    "InputConfig",
    "ModelConfig",
    "MotionConfig",
    "QualityConfig",
    "ReportConfig",
    "SimulationConfig",
    "VhcConfig",
    "VizConfig",
]


_PHASE = PhaseParams()
_GEN = GeneratorParams()
_VHC = VhcParams()
_SIM = SimulationOptions()


def _motion(name: str, text: str, example: Any, **bounds: Any) -> Any:
    """A ``[motion]`` field whose default is the library's (``PhaseParams`` or ``GeneratorParams``), never a copy."""
    default = getattr(_PHASE, name) if hasattr(_PHASE, name) else getattr(_GEN, name)
    return Field(default=default, description=text, examples=[example], **bounds)


class MotionConfig(_Section):
    """Phases (stand-to-sit, sit-to-stand), the body's events of each repetition, the clinical figures and the
    motion generator theta (``imupipe.motion``). Defaults are those of ``imupipe.motion.params.PhaseParams`` and
    ``imupipe.motion.generator.GeneratorParams``."""

    generator: str = Field(
        default=signature_default(choose_generator, "generator"),
        description="[-] Coordinate used as motion generator theta (e.g. `thigh`, `knee`); `auto`: the candidate "
        "whose constraint fit of the others is best among the monotonic ones.",
        examples=["auto"],
    )
    low_floor_rad_s: float = _motion(
        "low_floor_rad_s",
        "[rad/s] Lower bound of the rest/motion hysteresis low threshold; the motion generator rests below it "
        "(a rise's seated lead, `imupipe.motion.lead`).",
        0.05,
        gt=0,
    )
    high_floor_rad_s: float = _motion(
        "high_floor_rad_s", "[rad/s] Lower bound of the motion-core threshold.", 0.3, gt=0
    )
    min_rest_s: float = _motion(
        "min_rest_s",
        "[s] Shortest rest; shorter pauses belong to the motion around them. Also the shortest seated lead of a "
        "rise (the joints moving while the motion generator rests, before seat-off) cut from the generator's "
        "phase.",
        0.15,
        gt=0,
    )
    min_transition_s: float = _motion(
        "min_transition_s",
        "[s] A stand-up that sits down again within this time (the legs past the standing threshold for less) is "
        "a glitch of the angles, not a rise and a sit-down; even a fast rise and sit-down keep the legs there "
        ">= 0.45 s.",
        0.3,
        gt=0,
    )
    standing_below: float = _motion(
        "standing_below",
        "[-] Seatedness (0 = the record's standing level, 1 = its seated level, from the thigh, else the knee, "
        "else the shank) below which the body has stood up.",
        0.35,
        gt=0,
        lt=1,
    )
    seated_above: float = _motion(
        "seated_above",
        "[-] Seatedness above which the body has sat down (with `standing_below`, the hysteresis of the posture).",
        0.65,
        gt=0,
        lt=1,
    )
    slow_rad_s: float = _motion(
        "slow_rad_s",
        "[rad/s] The legs turn slower than this while the body rests on the seat; such samples set the posture "
        "levels.",
        0.3,
        gt=0,
    )
    seat_dwell_s: float = _motion(
        "seat_dwell_s",
        "[s] A seated excursion counts as a sit only if the legs stay that slow this long (the seat stops the "
        "thigh; a leg swing or a step turns round without stopping).",
        0.1,
        gt=0,
    )
    seat_clearance_m: float = _motion(
        "seat_clearance_m",
        "[m] Seat-off (seat-on) when the hip joint centre rises above (comes back within) this height above its "
        "seated rest (the hip height from the shank and thigh angles and `model.human.height_m`).",
        0.02,
        gt=0,
    )
    test_window_s: float = _motion(
        "test_window_s",
        "[s] Window of the 30-s chair-stand count from the first movement.",
        30.0,
        gt=0,
    )
    reversal_k: float = _motion(
        "reversal_k",
        "[-] A reversal of theta smaller than this many sigma of the angle difference is noise.",
        4.0,
        gt=0,
    )
    min_snr: float = _motion("min_snr", "[-] Smallest range / uncertainty of a motion generator.", 10.0, gt=0)

    @model_validator(mode="after")
    def _hysteresis(self) -> MotionConfig:
        if not self.standing_below < self.seated_above:
            raise ValueError(
                f"standing_below ({self.standing_below}) must be below seated_above ({self.seated_above})"
            )
        return self


class VhcConfig(_Section):
    """Virtual holonomic constraints q_j = Phi_j(theta), polynomial per phase and pooled (``imupipe.vhc``).
    Defaults are those of :class:`imupipe.vhc.fit.VhcParams`."""

    degree: int = Field(
        default=_VHC.degree,
        ge=1,
        le=9,
        description="[-] Polynomial degree of the pooled constraints (the controller's) and the lowest degree "
        "of each per-phase fit.",
        examples=[3],
    )
    max_degree: int | None = Field(
        default=_VHC.max_degree,
        ge=1,
        le=9,
        description="[-] Highest degree of a per-phase fit: per phase and coordinate, the lowest degree from "
        "`degree` up that this one does not improve beyond the angle's fusion uncertainty (RMS of q_std over "
        "the phase; a chi-square test at 99 %), else this one; "
        "None, or not above `degree`: `degree` everywhere.",
        examples=[7],
    )
    constrain_rest_poses: bool = Field(
        default=_VHC.constrain_rest_poses,
        description="[-] Force each fit through the rest poses before and after the phase.",
        examples=[False],
    )
    rest_window_s: float = Field(
        default=_VHC.rest_window_s,
        gt=0,
        description="[s] Length of the rest windows whose medians give those poses.",
        examples=[0.3],
    )


class HumanConfig(_Section):
    """Anthropometry of the built-in human4 model."""

    height_m: float = Field(default=1.75, gt=0, description="[m] Body height.", examples=[1.75])
    mass_kg: float = Field(default=75.0, gt=0, description="[kg] Body mass.", examples=[75.0])
    preset: Literal["seed004"] | None = Field(
        default=None,
        description="[-] Segment table: None: de Leva (1996) scaled to height and mass; `seed004`: seed 004 "
        "Table 5.3 scaled.",
        examples=["seed004"],
    )


class ModelConfig(_Section):
    """The planar model the controller is synthesised for."""

    builtin: Literal["human4"] = Field(
        default="human4",
        description="[-] Built-in model, used when `urdf` is not set.",
        examples=["human4"],
    )
    urdf: str | None = Field(
        default=None,
        description="[-] Planar serial-chain URDF, relative to the config file (takes precedence over `builtin`); "
        "None: use `builtin`.",
        examples=["model.urdf"],
    )
    passive_joint: str = Field(
        default="ankle",
        description="[-] The one unactuated joint (underactuation degree one).",
        examples=["ankle"],
    )
    human: HumanConfig = Field(
        default=HumanConfig(),
        description="[-] Anthropometry of `human4`.",
        examples=[{"height_m": 1.75}],
    )


class ControlConfig(_Section):
    """Reduced dynamics, orbit, transverse linearisation and the (periodic or finite-horizon) Riccati LQR.

    ``n_grid``, ``riccati_tol`` and ``torque_limit_nm`` default to those of
    :func:`imupipe.control.synthesis.build_controller_problem`; the orbit's start and the ``feasible_*`` settings
    (:class:`~imupipe.control.constraint_choice.OrbitStart`, :class:`~imupipe.control.constraint_choice.FeasibleSettings`)
    have their one default here.
    """

    enabled: bool = Field(
        default=True,
        description="[-] Run the control and simulation stages (false: stop the science at the model).",
        examples=[True],
    )
    phase: Literal["stand_to_sit", "sit_to_stand"] = Field(
        default="sit_to_stand",
        description="[-] Which pooled VHC (one per kind of transition) the controller is synthesised for.",
        examples=["sit_to_stand"],
    )
    theta0_rad: float | None = Field(
        default=None,
        description="[rad] Initial theta of the reduced dynamics; None: the start of the pooled phase's theta "
        "range.",
        examples=[-1.2],
    )
    thetadot0_rad_s: float = Field(
        default=0.0, description="[rad/s] Initial theta rate; 0: start at rest.", examples=[0.5]
    )
    stop_at_rest: bool = Field(
        default=False,
        description="[-] End the motion where theta_dot returns to 0 (a rest-to-rest motion).",
        examples=[True],
    )
    Q: list[float] = Field(
        default_factory=list,
        description="[-] Diagonal weight on x_perp = [I, y..., ydot...] (2n-1 entries); empty: identity.",
        examples=[[1.0, 1.0, 1.0]],
    )
    R: list[float] = Field(
        default_factory=list,
        description="[-] Diagonal weight on v (n-1 entries); empty: identity.",
        examples=[[1.0]],
    )
    n_grid: int = Field(
        default=signature_default(build_controller_problem, "table_points"),
        ge=16,
        description="[samples] Points of the orbit and K(t) tables over one period or horizon.",
        examples=[401],
    )
    torque_limit_nm: float | None = Field(
        default=signature_default(build_controller_problem, "torque_limit_nm"),
        gt=0,
        description="[N m] Torque saturation per actuated joint; None: unlimited.",
        examples=[150.0],
    )
    shoulder_if_unmeasured_rad: float = Field(
        default=0.0,
        description="[rad] Shoulder angle (arm relative to the trunk, contract sign) the model holds when no arm "
        "sensor measured it; 0: arms along the trunk. Reported in control.json held_joints.",
        examples=[0.0],
    )
    recorded_max_phases: int | None = Field(
        default=10,
        ge=1,
        description="[phases] At most this many recorded phases of `phase` are checked against the reduced "
        "dynamics and inverse dynamics (control.json `recorded`), spread evenly over the recording (first and "
        "last included), so that the stage's cost does not grow with the repetitions of an hour-long "
        "recording; None: every phase. control.json `recorded_phases` says how many of how many.",
        examples=[10],
    )
    riccati_tol: float = Field(
        default=signature_default(build_controller_problem, "tol"),
        gt=0,
        lt=1,
        description="[-] Relative accuracy of the Riccati solution P(t).",
        examples=[1e-8],
    )
    constraint: Literal["auto", "fitted", "feasible"] = Field(
        default="auto",
        description="[-] The VHC the controller follows. 'fitted': the person's path from the vhc stage (with the"
        " orbit from theta0_rad, thetadot0_rad_s, stop_at_rest). 'feasible': the nearest path along which a motion"
        " with the passive joint runs over the whole fitted range in the recorded direction (imupipe.control.feasible),"
        " from the recorded generator rate at the start (0, i.e. from rest, when below feasible_min_rate_rad_s); a"
        " finite motion, so the finite-horizon Riccati LQR. 'auto': 'fitted' when alpha keeps its sign along the"
        " fitted path with the passive joint, 'feasible' otherwise (control.json constraint_reason says which).",
        examples=["auto"],
    )
    feasible_degree: int | None = Field(
        default=None,
        ge=1,
        description="[-] Polynomial degree of the feasible VHC; None: the fitted degree + 2.",
        examples=[5],
    )
    feasible_end_at_rest: bool = Field(
        default=False,
        description="[-] The feasible motion ends at rest at the end of the range (else its end rate is free).",
        examples=[False],
    )
    feasible_min_rate_rad_s: float | None = Field(
        default=None,
        gt=0,
        description="[rad/s] Smallest |theta rate| inside the range of the feasible motion (it is monotonic); None:"
        " feasible_min_rate_fraction x the recorded mean |theta rate| over the phases of control.phase (a fixed"
        " 0.05 rad/s let the nearest path crawl through its middle at that rate, twice the person's duration, where"
        " the smallest energy deficit stops the motion).",
        examples=[0.05],
    )
    feasible_min_rate_fraction: float = Field(
        default=0.25,
        gt=0,
        lt=1,
        description="[-] With feasible_min_rate_rad_s = None: its value as a fraction of the recorded mean |theta"
        " rate| (range / duration) of the phases of control.phase.",
        examples=[0.25],
    )
    feasible_min_rate_floor_rad_s: float = Field(
        default=DEFAULT_MIN_RATE_FLOOR_RAD_S,
        ge=0,
        description="[rad/s] With feasible_min_rate_rad_s = None: the smallest |theta rate| inside the range is at"
        " least this (capped at half the recorded mean rate) when feasible_min_rate_fraction x the mean is lower; 0: no"
        " floor. The controller's authority over the timing scales with the rate (eq. 4.64), a start offset's push"
        " does not: slow rises crawling at 0.11-0.18 rad/s left the orbit from +0.02 rad, at 0.2-0.25 they"
        " converge (imupipe.control.constraint_choice.DEFAULT_MIN_RATE_FLOOR_RAD_S, benchmarks/CLOSED_LOOP_START.md).",
        examples=[0.25],
    )
    feasible_max_rate_rad_s: float | None = Field(
        default=None,
        gt=0,
        description="[rad/s] Largest |theta rate| of the feasible motion; None: the recorded peak |rate| of the"
        " generator over the phases of control.phase (without a bound the nearest path ends fast, ~6 rad/s).",
        examples=[2.5],
    )
    feasible_alpha_margin: float = Field(
        default=0.05,
        gt=0,
        lt=1,
        description="[-] Smallest |alpha| along the feasible VHC, relative to the median |M(Phi)_p| |Phi'| of the"
        " fitted path (keeps the reduced dynamics away from alpha = 0).",
        examples=[0.05],
    )
    feasible_rom_deg: dict[str, tuple[float, float]] = Field(
        default_factory=lambda: dict(DEFAULT_ROM_DEG),
        description="[deg] Range of motion {joint = [lowest, highest]} of the feasible VHC, in the model's joint"
        " signs (ankle + dorsiflexion, knee + hyperextension, hip + flexion, shoulder + extension), enforced along"
        " the whole path and checked after the solve (a path outside is refused with the joint, its angle and the"
        " limit). Default: typical adult values (AAOS; Soucie et al. 2011; imupipe.control.feasible_rom) "
        + ", ".join(f"{j} [{lo:g}, {hi:g}]" for j, (lo, hi) in DEFAULT_ROM_DEG.items())
        + ". A table given replaces the default whole (list every joint to limit);"
        " a joint the model lacks is not limited; {}: no limits (the programme may then fold the trunk onto the"
        " thighs, hip ~170-200 deg, on the alpha < 0 branch).",
        examples=[{"ankle": [-50.0, 40.0], "knee": [-140.0, 5.0], "hip": [-30.0, 125.0]}],
    )

    feasible_y_weight: float = Field(
        default=1000.0,
        gt=0,
        description="[-] With Q empty, the LQR weight on every y (the other joints' offsets from the path) of the"
        " feasible motion's transverse state [I, y, yd] (I weighs 1): the slow feasible motion's authority over I"
        " is small, so the offsets that lean the body over the passive joint are held stiffly; measured on the"
        " issue-12 trials (benchmarks/CLOSED_LOOP_START.md): 1000 with feasible_yd_weight 30 converges from"
        " +0.02 rad on every joint at <= 302 N m, identity weights do not on two of three. Q given: unused.",
        examples=[1000.0],
    )
    feasible_yd_weight: float = Field(
        default=30.0,
        gt=0,
        description="[-] With Q empty, the LQR weight on every yd (the offsets' rates) of the feasible motion (see"
        " feasible_y_weight). Q given: unused.",
        examples=[30.0],
    )
    feasible_n_intervals: int = Field(
        default=DEFAULT_N_INTERVALS,
        ge=8,
        description="[-] Collocation intervals (Hermite-Simpson) of the theta grid of the feasible VHC's first solve.",
        examples=[60],
    )
    feasible_max_intervals: int = Field(
        default=DEFAULT_MAX_INTERVALS,
        ge=8,
        description="[-] When ipopt converges but the path fails a check between the grid points (range of motion,"
        " alpha = 0, the integrated orbit's thetad^2 against the collocation's), the grid is doubled and solved"
        " again up to this many intervals (each doubling cuts the collocation error ~16x); = feasible_n_intervals:"
        " no refinement. A 60-Hz 5xSTS momentum rise failed the check at 60 intervals (0.018 > 0.001).",
        examples=[240],
    )

    @model_validator(mode="after")
    def _rom_pairs(self) -> ControlConfig:
        for joint, (low, high) in self.feasible_rom_deg.items():
            if not (math.isfinite(low) and math.isfinite(high) and low < high):
                raise ValueError(
                    f"feasible_rom_deg.{joint}: expected [lowest, highest] in deg with lowest < highest, got"
                    f" [{low}, {high}]"
                )
        return self


class SimulationConfig(_Section):
    """Closed-loop nonlinear simulation from a perturbed initial state (``imupipe.simulation``).

    ``periods``, ``control_rate_hz``, ``seed``, ``hold_compensation`` and ``mass_estimate_time_constant_s``
    default to :class:`imupipe.simulation.SimulationOptions`'s,
    ``mass_mismatch`` to :func:`imupipe.simulation.simulate_perturbed`'s; ``mode`` differs on purpose (the
    library's default is ``continuous``, the law itself; a run simulates an exoskeleton's sampled loop) and
    ``perturbation_rad`` has its one default here (the library requires it).
    """

    periods: int = Field(
        default=_SIM.periods,
        ge=1,
        description="[-] Periods simulated (or horizons, for a finite motion).",
        examples=[10],
    )
    perturbation_rad: float = Field(
        default=0.02,
        ge=0,
        description="[rad] Initial offset of every joint from the orbit; 0: start on it.",
        examples=[0.02],
    )
    mass_mismatch: float = Field(
        default=signature_default(simulate_perturbed, "mass_mismatch"),
        ge=-0.9,
        le=0.9,
        description="[-] Relative error of every segment mass in the simulated plant; 0: exact model.",
        examples=[0.2],
    )
    mode: Literal["sampled", "continuous"] = Field(
        default="sampled",
        description="[-] `sampled`: the controller runs at `control_rate_hz` with a held output (an exoskeleton's "
        "loop); `continuous`: the law is evaluated wherever the integrator needs it (can be very slow).",
        examples=["sampled"],
    )
    control_rate_hz: float = Field(
        default=_SIM.control_rate_hz,
        gt=0,
        description="[Hz] Controller sampling rate of the simulated loop.",
        examples=[1000.0],
    )
    seed: int = Field(
        default=_SIM.seed,
        ge=0,
        description="[-] Seed of the random perturbation and sensor noise (0 is a seed like any other).",
        examples=[0],
    )
    mass_estimate_time_constant_s: float = Field(
        default=_SIM.mass_estimate_time_constant_s,
        ge=0,
        description="[s] mode = 'sampled' only: time constant of the loop's own estimate of the body's mass scale"
        " over the model's (from the measured rates' change under the applied torque), by which the law's torque"
        " is scaled; 0: none (the model's masses, exactly the law of the design). Typical 0.05: with +-20 %"
        " simulation.mass_mismatch the feasible sit-to-stand then converges (|x_perp| ~0.02 at the arrival,"
        " 0.34-0.90 without).",
        examples=[0.05],
    )
    hold_compensation: bool = Field(
        default=_SIM.hold_compensation,
        description="[-] mode = 'sampled' only: evaluate the law at the state predicted half a sample ahead, so"
        " the held output is the law's mean over the sample; false: a plain zero-order hold, which alone leaves"
        " |x_perp| ~0.02 at the arrival of the feasible sit-to-stand from its exact start at 1 kHz (1e-4 with"
        " the compensation).",
        examples=[True],
    )


class VizConfig(_Section):
    """The rerun recording."""

    enabled: bool = Field(
        default=True, description="[-] Write `run.rrd` with the default blueprint.", examples=[True]
    )
    raw_max_rate_hz: float | None = Field(
        default=None,
        gt=0,
        description="[Hz] Decimate raw signals to at most this rate in the recording; None: log every sample.",
        examples=[50.0],
    )


class ReportConfig(_Section):
    """The human-readable report."""

    enabled: bool = Field(
        default=True, description="[-] Write `report.md` with PNG figures.", examples=[True]
    )
    dpi: int = Field(
        default=100,
        ge=30,
        le=600,
        description="[dots/inch] Resolution of the report figures.",
        examples=[100],
    )


class Config(_Section):
    """A whole run: one section per stage (see `imupipe config init` for the documented template)."""

    input: InputConfig = Field(default=InputConfig(), description="[-] The recording.", examples=[{}])
    fusion: FusionConfig = Field(default=FusionConfig(), description="[-] Orientation filter.", examples=[{}])
    quality: QualityConfig = Field(
        default=QualityConfig(),
        description="[-] Data-quality checks of the sensors (warnings; a refusal where a result would be meaningless).",
        examples=[{}],
    )
    calibration: AnglesConfig = Field(
        default=AnglesConfig(),
        description="[-] Static pose, sensor-to-segment calibration, angle smoother.",
        examples=[{}],
    )
    motion: MotionConfig = Field(
        default=MotionConfig(), description="[-] Phases and generator.", examples=[{}]
    )
    vhc: VhcConfig = Field(default=VhcConfig(), description="[-] Constraint fits.", examples=[{}])
    model: ModelConfig = Field(default=ModelConfig(), description="[-] Planar model.", examples=[{}])
    control: ControlConfig = Field(default=ControlConfig(), description="[-] Riccati LQR.", examples=[{}])
    simulation: SimulationConfig = Field(
        default=SimulationConfig(), description="[-] Closed-loop simulation.", examples=[{}]
    )
    balance: BalanceConfig = Field(
        default=BalanceConfig(),
        description="[-] Support polygon and falling risk (balance.json).",
        examples=[{}],
    )
    admittance: AdmittanceConfig = Field(
        default=AdmittanceConfig(),
        description="[-] Admittance loop checked for passivity (admittance.json).",
        examples=[{}],
    )
    wearer: WearerConfig = Field(
        default=WearerConfig(),
        description="[-] The wearer as a torque source (assisted simulations).",
        examples=[{}],
    )
    assist: AssistConfig = Field(
        default=AssistConfig(),
        description="[-] Assist-as-needed variable admittance (admittance.json 'loop').",
        examples=[{}],
    )
    transparency: TransparencyConfig = Field(
        default=TransparencyConfig(),
        description="[-] Beta sweep and inner loop (transparency.json).",
        examples=[{}],
    )
    viz: VizConfig = Field(default=VizConfig(), description="[-] rerun recording.", examples=[{}])
    report: ReportConfig = Field(
        default=ReportConfig(), description="[-] The report (report.md).", examples=[{}]
    )
