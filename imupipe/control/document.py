"""The contract's ``control.json`` of a synthesised controller, and the rounding that makes reruns byte-identical.

Pure functions of library results (no file is written here): the pipeline's control stage and ``imupipe control
SPEC.toml`` (:mod:`imupipe.pipeline.control_spec`) both build their document with :func:`control_document`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from imupipe.control.law import TransverseController

#: Significant digits of every number of the result documents: the last digits of a solver vary between BLAS
#: builds, these do not.
SIGNIFICANT_DIGITS = 12


def significant(x: float) -> float:
    """``x`` rounded to :data:`SIGNIFICANT_DIGITS` significant digits (reruns give the same bytes)."""
    return float(f"{float(x):.{SIGNIFICANT_DIGITS}g}")


def multiplier_pairs(values: np.ndarray) -> list[list[float]]:
    """Floquet multipliers as ``[re, im]``, largest modulus first (ties: by re, then im), rounded."""
    v = np.asarray(values, complex).ravel()
    order = np.lexsort((v.imag, v.real, -np.round(np.abs(v), 12)))  # moduli equal to 12 decimals tie
    return [[significant(v[i].real), significant(v[i].imag)] for i in order]


def rounded(value: Any) -> Any:
    """A JSON-like tree with every float rounded by :func:`significant` (bools, ints, strings, None kept)."""
    if isinstance(value, bool) or value is None or isinstance(value, (int, str)):
        return value
    if isinstance(value, float):
        return significant(value)
    if isinstance(value, Mapping):
        return {k: rounded(v) for k, v in value.items()}
    return [rounded(v) for v in value]


def control_document(controller: TransverseController, *, residual_points: int = 40) -> dict[str, Any]:
    """The contract's ``control.json`` of a synthesised controller (seed 004 eq. 4.69-4.76).

    For a finite motion the multipliers are the eigenvalues of the transition matrix over its duration and the
    periodicity error is null. ``riccati_solve_time_s`` is a wall time (the one non-reproducible number).

    Args:
        controller: The synthesised controller.
        residual_points: Points at which the Riccati residual is evaluated over ``[0, T]``.
    """
    sol, system = controller.riccati, controller.system
    periodic = controller.kind == "periodic"
    gains = controller.gain_table.gains
    num = significant
    return {
        "kind": controller.kind,
        "period_s": num(controller.period_s),
        "generator": system.vhc.generator,
        "generator_weights": system.vhc.weights_by_joint(),
        "passive_joint": system.model.passive_joint,
        "actuated_joints": list(controller.actuated_joints),
        "vhc_polynomials": {j: [num(c) for c in cs] for j, cs in system.vhc.polynomials().items()},
        "theta0": num(system.orbit.theta0),
        "thetadot0": num(system.orbit.thetadot0),
        "Q_diag": [num(x) for x in np.diag(controller.Q)],
        "R_diag": [num(x) for x in np.diag(controller.R)],
        "open_loop_multipliers": multiplier_pairs(controller.open_loop_multipliers()),
        "closed_loop_multipliers": multiplier_pairs(controller.closed_loop_multipliers()),
        "riccati_closed_loop_multipliers": multiplier_pairs(sol.hamiltonian_multipliers) if periodic else [],  # type: ignore[union-attr, arg-type]
        "riccati_residual": num(sol.residual(residual_points)),
        "riccati_periodicity_error": num(sol.periodicity_error()) if periodic else None,  # type: ignore[union-attr]
        "riccati_integration_error": num(sol.integration_error),
        "riccati_solve_time_s": float(controller.riccati_solve_time_s),
        "max_abs_P": num(np.abs(sol.P_nodes).max()),
        "orbit_closure_error": num(system.orbit.closure_error),
        "integral_max_abs": num(system.orbit.integral_max_abs),
        "torque_limit_nm": [(num(x) if np.isfinite(x) else None) for x in controller.torque_limit_nm],
        "K_table": {
            "points": int(gains.shape[0]),
            "shape": [int(gains.shape[1]), int(gains.shape[2])],
            "min": [[num(x) for x in row] for row in gains.min(axis=0)],
            "max": [[num(x) for x in row] for row in gains.max(axis=0)],
            "max_abs": num(np.abs(gains).max()),
        },
    }
