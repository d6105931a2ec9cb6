"""Imported once by the forkserver of ``imupipe batch -j N`` (N > 1), before it forks the workers.

A worker forked from this process starts with the libraries a run imports (numpy, scipy, pandas, pyarrow,
numba, pinocchio, matplotlib, the stage modules: ~2 s) already loaded, so ``-j N`` pays them once instead of
N times; its pages are shared copy-on-write. Importing is the only thing done here: no file is written, and a
library that fails to import is left to the run that needs it (an internal error there, with its traceback).

Not preloaded: ``rerun``. Importing it starts a tokio runtime (two threads), and a forked child would inherit
the runtime without its threads; each worker imports it itself (~0.25 s) when it opens its recording. The
only other thread started here is pyarrow's jemalloc background thread; jemalloc is fork-safe (it registers
``pthread_atfork`` handlers), as is pyarrow's own thread pool (created on first use, after the fork).
"""

from __future__ import annotations

import importlib

#: Imported inside functions by the stages (so ``imupipe --help`` stays fast), imported here up front: the
#: heavy libraries and the library modules each stage calls.
LAZY = (
    "numpy",
    "scipy.linalg",
    "scipy.signal",
    "scipy.spatial.transform",
    "scipy.integrate",
    "scipy.optimize",
    "scipy.ndimage",
    "pandas",
    "pyarrow",
    "pyarrow.csv",
    "pyarrow.pandas_compat",
    "numba",
    "pinocchio",
    "casadi",  # the feasible-VHC programme (ipopt); no thread at import (a process with it has one task)
    "matplotlib.pyplot",  # after matplotlib.use("Agg"), as the report figures do
    "matplotlib.backends.backend_agg",
    "imupipe.config",
    "imupipe.pipeline.runner",
    "imupipe.pipeline.batch",
    "imupipe.io.trial",
    "imupipe.fusion",
    "imupipe.kinematics.result",
    "imupipe.io.opensim_mot",
    "imupipe.balance.interaction",
    "imupipe.viz.log",  # the imupipe.viz modules import rerun inside their functions only
    "imupipe.viz.recording",
    "imupipe.viz.blueprint",
    "imupipe.viz.interaction",
    "imupipe.report.markdown",
    "imupipe.report.figures",
    "imupipe.io.recording",
    "imupipe.quality",
    "imupipe.io.opensense",
    "imupipe.kinematics",
    "imupipe.io.angles_csv",
    "imupipe.motion.phases",
    "imupipe.motion.generator",
    "imupipe.vhc.fit",
    "imupipe.dynamics.urdf",
    "imupipe.control.synthesis",
    "imupipe.dynamics.transverse",
    "imupipe.dynamics.orbit",
    "imupipe.control.feasible",
    "imupipe.control.constraint_choice",
    "imupipe.control.validity",
    "imupipe.simulation",
    "imupipe.balance.zmp",
    "imupipe.balance.transparency",
)


def preload() -> list[str]:
    """Import the stage modules and :data:`LAZY`; return the modules that failed."""
    from imupipe.pipeline import stages

    stages()
    failed = []
    try:
        import matplotlib

        matplotlib.use("Agg", force=True)
    except ImportError:
        failed.append("matplotlib")
    for name in LAZY:
        try:
            importlib.import_module(name)
        except Exception:  # an optional or broken library: the run reports it, not the preload
            failed.append(name)
    return failed


FAILED = preload()
