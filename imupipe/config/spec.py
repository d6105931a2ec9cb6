"""The ``imupipe control SPEC.toml`` schema: the control chain alone for a given model and VHC.

A spec has the contract's sections (``shared/notes/contract.md``, "imupipe control SPEC.toml")::

    [model]       the run's [model]: urdf (relative to the spec file) | builtin = "human4"; passive_joint
                  (required with urdf); [model.human] height_m, mass_kg, preset
    [vhc]         generator; [vhc.polynomials] joint = [c0, c1, ...]; [vhc.generator_weights] joint = w_j
    [orbit]       theta0 [rad], thetadot0 [rad/s], stop_at_rest, theta_end [rad], t_max_s [s]
    [lqr]         Q, R, terminal_weight, torque_limit_nm, n_grid, tol
    [simulation]  the run's [simulation] plus noise_q, noise_qd, hold_compensation

``[model]`` is :class:`~imupipe.config.schema.ModelConfig` and ``[simulation]`` a subclass of
:class:`~imupipe.config.schema.SimulationConfig`, the models ``imupipe run`` validates with. ``[orbit]`` and
``[lqr]`` are the spec's names for fields of the run's ``[control]``; those they share are the run's fields (bounds,
default, description), not copies: ``orbit.thetadot0`` is ``control.thetadot0_rad_s``, ``orbit.stop_at_rest``
``control.stop_at_rest``, ``lqr.Q``/``lqr.R``/``lqr.n_grid`` the same names and ``lqr.tol`` ``control.riccati_tol``.

One default differs from the run on purpose: ``simulation.mode`` is ``"continuous"`` in a spec (the control law
itself, evaluated wherever the integrator needs it, as ``imupipe control`` has always simulated) and
``"sampled"`` in a run (an exoskeleton's loop at ``control_rate_hz``). The configs in ``configs/`` state it.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, Field, field_validator

from imupipe.config._base import _Section
from imupipe.config.load import _resolve_paths, read_toml, validate_section
from imupipe.config.schema import ControlConfig, ModelConfig, SimulationConfig
from imupipe.dynamics.orbit import DEFAULT_T_MAX_S
from imupipe.errors import ConfigError
from imupipe.simulation.closed_loop import SimulationOptions

__all__ = ["ControlSpec", "LqrSpec", "OrbitSpec", "SpecSimulationConfig", "VhcSpec", "load_control_spec"]

_OPTIONS = SimulationOptions()
_Positive = Annotated[float, Field(gt=0)]


def _run_field(section: type[BaseModel], name: str) -> Any:
    """The field ``name`` of a run section as it is (default, bounds, unit, typical value), for a spec field."""
    return copy.deepcopy(section.model_fields[name])


class VhcSpec(_Section):
    """The virtual holonomic constraint q = Phi(theta) the controller is built on (given, not fitted)."""

    generator: str = Field(
        description="[-] The joint whose angle is theta, or the name of a combination theta = sum_j w_j q_j "
        "(with `generator_weights`).",
        examples=["pendulum"],
    )
    polynomials: dict[str, list[float]] = Field(
        description="[rad or m] q_j(theta) = sum_k c_k theta^k (theta in rad), low to high order, for every "
        "joint but the generator (a combination: every joint but one, which follows from w^T q = theta, or "
        "every joint).",
        examples=[{"cart": [0.73468, -1.5, -0.5668, 2.63595]}],
    )
    generator_weights: dict[str, float] | None = Field(
        default=None,
        description="[-] w_j of a combination generator theta = sum_j w_j q_j; None: `generator` is a joint.",
        examples=[{"ankle": 1.0, "knee": 1.0}],
    )


class OrbitSpec(_Section):
    """The motion of the reduced dynamics the controller stabilises (a closed orbit or a finite motion)."""

    theta0: float = Field(
        description="[rad] Initial theta of the reduced dynamics (required).", examples=[0.1]
    )
    thetadot0: float = _run_field(ControlConfig, "thetadot0_rad_s")
    stop_at_rest: bool = _run_field(ControlConfig, "stop_at_rest")
    theta_end: float | None = Field(
        default=None,
        description="[rad] End the motion at this theta (a finite motion, finite-horizon Riccati LQR); None: a "
        "closed orbit or, with `stop_at_rest`, the first rest.",
        examples=[-0.03],
    )
    t_max_s: float = Field(
        default=DEFAULT_T_MAX_S,
        gt=0,
        description="[s] Longest integration of the reduced dynamics in search of the orbit's closure or end "
        "(the library's limit).",
        examples=[DEFAULT_T_MAX_S],
    )


class LqrSpec(_Section):
    """Weights and limits of the (periodic or finite-horizon) Riccati LQR."""

    Q: list[float] = _run_field(ControlConfig, "Q")
    R: list[float] = _run_field(ControlConfig, "R")
    terminal_weight: list[float] | None = Field(
        default=None,
        description="[-] Diagonal of the terminal weight P(T) of a finite motion (2n-1 entries); None: Q. "
        "Unused for a closed orbit.",
        examples=[[10000.0, 10000.0, 10000.0]],
    )
    torque_limit_nm: list[_Positive] | None = Field(
        default=None,
        description="[N m] Saturation of every actuated joint (one value), or one value per actuated joint (N "
        "for a prismatic joint); None: unlimited.",
        examples=[150.0],
    )
    n_grid: int = _run_field(ControlConfig, "n_grid")
    tol: float = _run_field(ControlConfig, "riccati_tol")

    @field_validator("torque_limit_nm", mode="before")
    @classmethod
    def _one_for_all(cls, value: Any) -> Any:
        """One number stands for every actuated joint (a list of one: the chain broadcasts it)."""
        return [value] if isinstance(value, int | float) and not isinstance(value, bool) else value


class SpecSimulationConfig(SimulationConfig):
    """The run's closed-loop simulation, with the spec's default mode and measurement noise."""

    mode: Literal["sampled", "continuous"] = Field(
        default="continuous",
        description="[-] `continuous`: the law is evaluated wherever the integrator needs it (the spec's "
        "default, unlike `imupipe run`'s `sampled`); `sampled`: the controller runs at `control_rate_hz` "
        "with a held output (an exoskeleton's loop).",
        examples=["continuous"],
    )
    noise_q: float = Field(
        default=_OPTIONS.noise_q,
        ge=0,
        description="[rad] Std of the position measurement noise of every joint (m for a prismatic joint); 0: "
        "none. Needs mode = 'sampled'.",
        examples=[0.001],
    )
    noise_qd: float = Field(
        default=_OPTIONS.noise_qd,
        ge=0,
        description="[rad/s] Std of the velocity measurement noise (m/s for a prismatic joint); 0: none. Needs "
        "mode = 'sampled'.",
        examples=[0.01],
    )
    hold_compensation: bool = Field(
        default=_OPTIONS.hold_compensation,
        description="[-] mode = 'sampled' only: evaluate the law at the state predicted half a sample ahead, so"
        " the held output is the law's mean over the sample; false: a plain zero-order hold, which alone leaves"
        " |x_perp| ~0.02 at the arrival of the feasible sit-to-stand from its exact start at 1 kHz (1e-4 with"
        " the compensation).",
        examples=[False],
    )


class ControlSpec(_Section):
    """A whole ``imupipe control`` spec: model, constraint, orbit, LQR weights, closed-loop simulation."""

    model: ModelConfig = Field(
        default=ModelConfig(), description="[-] The planar model (the run's [model]).", examples=[{}]
    )
    vhc: VhcSpec = Field(description="[-] The constraint (required).", examples=[{"generator": "pendulum"}])
    orbit: OrbitSpec = Field(description="[-] The motion (required).", examples=[{"theta0": 0.1}])
    lqr: LqrSpec = Field(default=LqrSpec(), description="[-] Riccati LQR.", examples=[{}])
    simulation: SpecSimulationConfig = Field(
        default=SpecSimulationConfig(),
        description="[-] Closed-loop simulation (the run's [simulation] plus noise).",
        examples=[{}],
    )


def load_control_spec(
    spec: Mapping[str, Any] | str | Path, base_dir: str | Path | None = None
) -> ControlSpec:
    """Read and validate a spec: a TOML file (``model.urdf`` relative to it) or its parsed mapping.

    Args:
        spec: The spec file or a mapping of its sections.
        base_dir: Folder a mapping's relative ``model.urdf`` is resolved against; None: the working directory.

    Raises:
        ConfigError: The file cannot be read or is not TOML; an unknown or missing key, or a bad value (one line
            naming the file and the key path); ``model.urdf`` without ``model.passive_joint``.
    """
    if isinstance(spec, Mapping):
        data, base, where = dict(spec), Path(base_dir or Path.cwd()).resolve(), "control spec"
    else:
        path = Path(spec)
        data, base, where = read_toml(path), path.resolve().parent, str(path)
    out = validate_section(ControlSpec, _resolve_paths(data, base), where)
    if out.model.urdf and "passive_joint" not in out.model.model_fields_set:
        raise ConfigError(f"{where}: missing key 'model.passive_joint' (required with model.urdf)")
    return out
