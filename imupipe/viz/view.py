"""``imupipe view``: open a run's recording in the rerun viewer, or just check it (``--save-only``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from imupipe.errors import InputFormatError


def find_rrd(target: str | Path) -> Path:
    """``DIR`` -> ``DIR/run.rrd``; an ``.rrd`` file as is. Exit-2 error when there is none."""
    p = Path(target)
    rrd = p / "run.rrd" if p.is_dir() else p
    if not rrd.is_file():
        raise InputFormatError(f"{rrd}: no rerun recording (run `imupipe run` first, or pass an .rrd file)")
    if rrd.suffix != ".rrd":
        raise InputFormatError(f"{rrd}: not an .rrd file")
    return rrd


def entity_paths(rrd: Path) -> list[str]:
    """The entity paths stored in ``rrd`` (reads the file back; raises InputFormatError if it cannot)."""
    from rerun.chunk import RrdReader

    try:
        return sorted({str(chunk.entity_path) for chunk in RrdReader(str(rrd)).stream()})
    except Exception as err:
        raise InputFormatError(f"{rrd}: cannot be read as a rerun recording ({err})") from err


def view(target: str | Path, *, save_only: bool = False) -> Path:
    """Open the viewer on the recording (a detached ``rerun`` process); ``save_only``: find it, open nothing."""
    rrd = find_rrd(target)
    if save_only:
        return rrd
    subprocess.Popen([sys.executable, "-m", "rerun", str(rrd)])
    return rrd
