"""Create a recording stream and save it atomically with the default blueprint."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from imupipe.io.atomic import atomic_path


def new_recording(recording_id: str) -> Any:
    """A buffered (not yet saved) stream; everything logged before :func:`save_recording` ends up in the file."""
    import rerun as rr

    return rr.RecordingStream("imupipe", recording_id=recording_id)


def save_recording(rec: Any, path: str | Path) -> None:
    """Write everything logged so far, with :func:`~imupipe.viz.blueprint.default_blueprint`, to ``path``."""
    from imupipe.viz.blueprint import default_blueprint

    with atomic_path(path) as tmp:
        rec.save(tmp, default_blueprint=default_blueprint())
        rec.flush()
        rec.disconnect()
