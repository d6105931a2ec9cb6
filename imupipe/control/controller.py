"""The import path of the controller before 0.2.0 split it into :mod:`.tables`, :mod:`.law` and
:mod:`.synthesis`: its names still resolve here (CHANGELOG 0.2.0). New code imports them from those modules;
nothing inside imupipe imports this one."""

from imupipe.control.law import ControlOutput, TransverseController
from imupipe.control.synthesis import (
    ControllerProblem,
    build_controller_problem,
    synthesise_controller,
    wide_integral,
)
from imupipe.control.tables import ChebyshevSeries, GainTable, OrbitTable

__all__ = [
    "ChebyshevSeries",
    "ControlOutput",
    "ControllerProblem",
    "GainTable",
    "OrbitTable",
    "TransverseController",
    "build_controller_problem",
    "synthesise_controller",
    "wide_integral",
]
