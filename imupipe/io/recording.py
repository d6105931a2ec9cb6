"""Any recording a lab has, read into one :class:`~imupipe.io.streams.SyncedTrial`: MT Manager and Movella DOT
exports (:mod:`~imupipe.io.xsens_text`), column-mapped tables of any vendor (:mod:`~imupipe.io.table`) and Motion-BIDS
recordings (:mod:`~imupipe.io.bids_read`). Each reader gives per-sensor records; the segments, the one-sensor-per-
segment rule and the synchronisation by counter are the same for all (:mod:`~imupipe.io.trial`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Literal

from imupipe.errors import ImupipeError, InputFormatError
from imupipe.io.bids_read import find_motion_tsv, read_bids_records, sibling
from imupipe.io.discover import Source, discover
from imupipe.io.mappings import read_opensense_settings
from imupipe.io.streams import SyncedTrial
from imupipe.io.table import read_table
from imupipe.io.table_layout import TableLayout
from imupipe.io.trial import read_trial, select_and_synchronise

__all__ = ["Format", "detect_format", "read_recording", "recording_files"]

Format = Literal["auto", "xsens", "table", "bids"]


def _is_bids(p: Path) -> bool:
    if p.is_file():
        return p.name.endswith(("_motion.tsv", "_motion.tsv.gz"))
    if p.is_dir() and not any(p.glob("*.txt")) and not any(p.glob("*.txt.gz")):
        return any(f for f in p.rglob("*_motion.tsv*") if "derivatives" not in f.parts)
    return False


def detect_format(source: Source, table: TableLayout | None) -> Literal["xsens", "table", "bids"]:
    """``bids`` for a ``*_motion.tsv`` (or a folder holding one and no ``.txt`` export), ``table`` when a layout with
    sensors is given, ``xsens`` otherwise."""
    if isinstance(source, str | os.PathLike) and _is_bids(Path(source)):
        return "bids"
    if table is not None and table.sensors:
        return "table"
    return "xsens"


def read_recording(
    source: Source,
    *,
    format: Format = "auto",
    table: TableLayout | None = None,
    rate_hz: float | None = None,
    sensors: Mapping[str, str] | None = None,
    mapping_xml: str | os.PathLike[str] | None = None,
    max_interp_gap: int = 0,
    side: str = "r",
) -> SyncedTrial:
    """Read and synchronise one recording in any of the supported formats.

    Args:
        source: Exports (as :func:`imupipe.io.trial.read_trial`), a table or the folder of its files, or a
            ``*_motion.tsv`` (or a folder holding one).
        format: ``"xsens"``, ``"table"``, ``"bids"``, or ``"auto"`` (:func:`detect_format`).
        table: The table's layout (``format = "table"``).
        rate_hz: Sample rate [Hz] when the files do not give it (a table's: instead of measuring it on the time
            column).
        sensors: Sensor -> segment; sensors are device IDs (or file stems), table sensor names or tracked points.
        mapping_xml: OpenSense mapping (device ID -> model frame).
        max_interp_gap: Longest gap filled by interpolation [samples].
        side: ``"r"`` or ``"l"``: the side of the mapping's sensors that stand for the segments.

    Raises:
        InputFormatError: A table without layout, a list of files for a table or Motion-BIDS, and every error of
            the readers and of the synchronisation (each naming its file).
    """
    kind = detect_format(source, table) if format == "auto" else format
    if kind == "xsens":
        return read_trial(
            source,
            rate_hz=rate_hz,
            sensors=sensors,
            mapping_xml=mapping_xml,
            max_interp_gap=max_interp_gap,
            side=side,
        )
    if not isinstance(source, str | os.PathLike):
        raise InputFormatError(
            f"input.path: a {kind} recording is one file or folder, not a list of {len(source)} files"
        )
    frames = read_opensense_settings(mapping_xml).name_of_sensor if mapping_xml is not None else None
    if kind == "table":
        if table is None or not table.sensors:
            raise InputFormatError('input.table.sensors: format = "table" needs each sensor\'s columns')
        records = read_table(Path(source), table, rate_hz=rate_hz, placed=True)
    else:
        records = read_bids_records(source, placed=True)
    return select_and_synchronise(
        records,
        rate_hz=rate_hz,
        sensors=sensors,
        model_frames=frames,
        side=side,
        max_interp_gap=max_interp_gap,
    )


def recording_files(
    source: Source, *, format: Format = "auto", table: TableLayout | None = None
) -> list[Path]:
    """Every file a recording is read from (the cache key and the provenance hash them): the exports a folder or
    prefix stands for, a table's files, a Motion-BIDS recording with its two sidecars. Files that cannot be found
    are left out (reading them names the problem)."""
    kind = detect_format(source, table) if format == "auto" else format
    paths = [Path(s) for s in ([source] if isinstance(source, str | os.PathLike) else source)]
    try:
        if kind == "xsens":
            return sorted(set(discover(source).files))
        if kind == "bids":
            motion = find_motion_tsv(paths[0])
            return [
                f
                for f in (motion, sibling(motion, "_channels.tsv"), sibling(motion, "_motion.json"))
                if f.is_file()
            ]
    except ImupipeError:
        pass
    if kind == "table" and table is not None and paths and paths[0].is_dir():
        return sorted({paths[0] / s.file for s in table.sensors if s.file and (paths[0] / s.file).is_file()})
    return sorted(
        f
        for p in paths
        for f in ([p] if p.is_file() else sorted(p.rglob("*")) if p.is_dir() else [])
        if f.is_file()
    )
