"""The synthesised controller as self-contained C files and a JSON manifest, and their compiled form.

The law is the library's casadi Function (:func:`imupipe.control.export.controller_function`, seed 004 eq. 4.55,
4.59, 4.76); :mod:`imupipe.io.c_export` writes and compiles it: ``control/`` writes no file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from imupipe.control.export import controller_function, controller_manifest
from imupipe.control.law import TransverseController
from imupipe.io.atomic import write_json
from imupipe.io.c_export import CExport, CompiledFunction, compile_shared, export_c


@dataclass(frozen=True)
class ControllerExport:
    """An exported controller: the C files and the layout of its flat interface.

    Attributes:
        c: The generated files (``NAME.c``, ``NAME.h``, ``NAME_api.c``) and sizes.
        layout: ``{"inputs": [...], "outputs": [...]}``, each a list of ``[name, size]`` in order.
        manifest: ``NAME.json`` describing the layout, joints and table sizes.
    """

    c: CExport
    layout: dict[str, list[list[object]]]
    manifest: Path


def export_controller(
    controller: TransverseController,
    out_dir: str | Path,
    name: str = "transverse_controller",
    *,
    mass_scale_input: bool = False,
) -> ControllerExport:
    """Generate the self-contained C of the controller in ``out_dir`` (plus the JSON manifest ``NAME.json``).

    ``mass_scale_input``: the entry point takes ``x = [q, qd, mass_scale]``, the body's mass scale over the
    model's (the loop's estimate, :mod:`imupipe.simulation.mass_estimate`, kept by the embedded side), and scales
    the torque by it (:func:`~imupipe.control.export.controller_function`).

    Raises:
        OutputError: the manifest cannot be written (the folder is created by the C export).
    """
    out = Path(out_dir)
    c_export = export_c(controller_function(controller, name, mass_scale_input=mass_scale_input), out, name)
    manifest = controller_manifest(controller, name, mass_scale_input=mass_scale_input)
    write_json(out / f"{name}.json", manifest)
    return ControllerExport(c_export, manifest["layout"], out / f"{name}.json")


def compile_controller(export: ControllerExport) -> CompiledFunction:
    """Compile the export with the system C compiler and load it (ctypes): ``f([q, qd]) -> [u, tau, x_perp, v]``.

    Raises:
        ImupipeError: no C compiler on PATH, or the compilation failed (its first line of errors).
    """
    return CompiledFunction(compile_shared(export.c), export.c)
