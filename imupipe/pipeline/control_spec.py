"""``imupipe control SPEC.toml``: the control chain alone for a given model and VHC -> control.json, simulation.json.

The spec is validated by :mod:`imupipe.config.spec` (the run's ``[model]`` and ``[simulation]`` models, the run's
``[control]`` fields under the spec's ``[orbit]`` and ``[lqr]`` names) and executed by
:mod:`imupipe.pipeline.control_chain`, the code of the control and simulation stages. Its two documents keep their
0.1.0 contract: ``control.json`` is :func:`~imupipe.control.document.control_document` as the control stage builds
it, with the Riccati wall time ``riccati_solve_time_s`` (the run records it in ``summary.json``) and without the
run's ``riccati_tol``; ``simulation.json`` is the closed loop's ``to_json()`` rounded to 12 significant digits with
the simulation's settings and the source of the capacity, without the run's status, verdict and validity. A closed
loop that leaves the orbit is an error here (exit 2), a finding recorded in the run.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from imupipe.config.spec import ControlSpec, load_control_spec
from imupipe.io.atomic import ensure_dir, write_json
from imupipe.pipeline import control_chain

#: Result files of ``imupipe control``.
CONTROL, SIMULATION = "control.json", "simulation.json"


def synthesise_spec(spec: ControlSpec) -> control_chain.ControlArtifact:
    """Model, orbit, transverse linearisation and controller of a validated spec (:func:`control_chain.synthesise`).

    Raises:
        SingularityError: no motion passes ``alpha = 0`` from the spec's start (the message says where).
        ModelError, NotStabilisableError, RiccatiNotConverged, ConfigError: from the library.
    """
    model = control_chain.planar_model(spec.model)
    vhc, orbit, lqr = spec.vhc, spec.orbit, spec.lqr
    return control_chain.synthesise(
        model,
        vhc.generator,
        vhc.polynomials,
        theta0=orbit.theta0,
        thetadot0=orbit.thetadot0,
        theta_end=orbit.theta_end,
        stop_at_rest=orbit.stop_at_rest,
        t_max_s=orbit.t_max_s,
        q_weights=lqr.Q,
        r_weights=lqr.R,
        terminal_weight=lqr.terminal_weight,
        torque_limit_nm=lqr.torque_limit_nm,
        table_points=lqr.n_grid,
        riccati_tol=lqr.tol,
        generator_weights=vhc.generator_weights,
    )


def synthesise_from_spec(
    spec: Mapping[str, Any] | str | Path, base_dir: str | Path | None = None
) -> tuple[Any, ControlSpec]:
    """The :class:`~imupipe.control.law.TransverseController` of a spec file (or mapping) and the validated spec.

    ``base_dir`` resolves a mapping's relative ``model.urdf`` (default: the working directory)."""
    parsed = load_control_spec(spec, base_dir)
    return synthesise_spec(parsed).controller, parsed


def control_json(artifact: control_chain.ControlArtifact) -> dict[str, Any]:
    """``imupipe control``'s ``control.json``: the control stage's document with the wall time, without the tol."""
    doc = {k: v for k, v in artifact.doc.items() if k != "riccati_tol"}
    doc["riccati_solve_time_s"] = artifact.solve_time_s
    return doc


def simulation_json(result: Any, spec: ControlSpec) -> dict[str, Any]:
    """``imupipe control``'s ``simulation.json``: the closed loop rounded, its settings, the capacity's source."""
    from imupipe.control.document import rounded
    from imupipe.simulation.capacity import HUMAN_CAPACITY_SOURCE

    s = spec.simulation
    human = "" if spec.model.urdf else f"; human: {HUMAN_CAPACITY_SOURCE}"
    doc = {k: rounded(v) for k, v in result.to_json().items()}
    doc.update(
        {
            "perturbation_rad": s.perturbation_rad,
            "mass_mismatch": s.mass_mismatch,
            "mode": s.mode,
            "control_rate_hz": s.control_rate_hz,
            "seed": s.seed,
            "capacity_source": "actuator: lqr.torque_limit_nm" + human,
        }
    )
    return doc


def run_control_spec(
    spec: Mapping[str, Any] | str | Path, out_dir: str | Path, *, base_dir: str | Path | None = None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run the control chain of ``spec`` and write ``control.json``, ``simulation.json`` into ``out_dir``.

    Args:
        spec: A TOML file or its parsed mapping (see :mod:`imupipe.config.spec`).
        out_dir: The folder to write (created if needed).
        base_dir: Folder a mapping's relative ``model.urdf`` is resolved against (default: the working directory).

    Returns:
        ``(control_dict, simulation_dict)``, the documents written.

    Raises:
        ConfigError: unknown or missing key, bad value (one line naming the file and the key).
        SingularityError: no motion passes ``alpha = 0``. ClosedLoopDiverged: the closed loop left the orbit.
        ModelError, NotStabilisableError, RiccatiNotConverged, SimulationError: from the library.
        OutputError: ``out_dir`` cannot be created or written.
    """
    parsed = load_control_spec(spec, base_dir)
    artifact = synthesise_spec(parsed)
    result = control_chain.closed_loop(  # every [simulation] key is an argument of closed_loop
        artifact,
        body_mass_kg=None if parsed.model.urdf else parsed.model.human.mass_kg,
        **parsed.simulation.model_dump(),
    )
    control, simulation = control_json(artifact), simulation_json(result, parsed)
    out = ensure_dir(out_dir)
    write_json(out / CONTROL, control)
    write_json(out / SIMULATION, simulation)
    return control, simulation
