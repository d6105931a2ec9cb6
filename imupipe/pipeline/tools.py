"""The commands beside ``run``, ``batch`` and ``control`` as library calls: what the CLI prints for a recording, a
synthetic trial written, the recording opened in the viewer, the config template written, a run's table.

The CLI (``cli/imupipe_cli``) calls this layer and :mod:`imupipe.config` only; each function here sequences the
library (io, synth, viz, report) and returns the text to print. Heavy libraries load inside the functions
(pandas for the readers, rerun for the viewer), so importing this module costs nothing.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from imupipe.errors import ConfigError, InputFormatError


def inspect_recording(
    source: str | Path,
    *,
    rate_hz: float | None = None,
    as_json: bool = False,
    out_dir: str | Path | None = None,
) -> list[str]:
    """``imupipe ingest``: what a file, a trial folder, an .mvnx or a Motion-BIDS recording holds, as lines.

    Args:
        source: The recording.
        rate_hz: Sample rate [Hz] when the files do not state it; None: read from the files.
        as_json: The summary as JSON (sorted keys) instead of the table for people.
        out_dir: Also write the synchronised streams into this folder (not for an .mvnx); None: write nothing.

    Raises:
        InputFormatError: ``source`` does not exist, cannot be read, or is an .mvnx with ``out_dir``.
        OutputError: ``out_dir`` cannot be written.
    """
    from imupipe.report.table import format_ingest

    src = Path(source)
    if not src.exists():
        raise InputFormatError(f"{src}: no such file or folder")
    if src.suffix.lower() == ".mvnx":
        from imupipe.io.mvnx import read_mvnx

        data = read_mvnx(src)
        info: dict[str, Any] = {
            "path": str(src),
            "frame_rate_hz": data.frame_rate_hz,
            "frames": int(len(data.time_ms)),
            "segments": list(data.segments),
            "sensors": list(data.sensors),
            "joints": list(data.joints),
            "columns": {tag: list(arr.shape) for tag, arr in sorted(data.data.items())},
            "calibration_frames": sorted(data.calibration),
        }
        if out_dir:
            raise InputFormatError(f"{src}: -o writes synchronised streams of MT exports; an .mvnx has none")
        return [json.dumps(info, indent=2, sort_keys=True) if as_json else format_ingest(info)]
    from imupipe.io.recording import read_recording
    from imupipe.io.trial import summarise, write_streams

    trial = read_recording(src, rate_hz=rate_hz)  # MT Manager / DOT exports, or a Motion-BIDS *_motion.tsv
    summary = summarise(trial)
    lines = [
        json.dumps(summary, indent=2, sort_keys=True, default=str) if as_json else format_ingest(summary)
    ]
    if out_dir:
        write_streams(trial, Path(out_dir))
        if not as_json:
            lines.append(f"streams written to {out_dir}")
    return lines


def synthetic_presets() -> tuple[str, ...]:
    """The names ``imupipe synth --preset`` takes."""
    from imupipe.synth import preset_names

    return preset_names()


def write_synthetic(
    out_dir: str | Path, *, seed: int, preset: str | None = None, mounts: str | None = None, **options: Any
) -> str:
    """``imupipe synth``: a synthetic trial (MT Manager exports and its ground truth) in ``out_dir``; one line.

    Args:
        out_dir: The folder to write.
        seed: Seed of the trial's randomness.
        preset: A named scenario (:func:`synthetic_presets`) the options add to; None: the options alone.
        mounts: ``segment=face[:upside_down],...`` (:func:`imupipe.synth.parse_mounts`); None: the default faces.
        options: The other :func:`imupipe.synth.scenario` options given (protocol, strategies, start, side,
            sensors, mode, rate_hz, overshoot, height_m, speed); None or empty ones are left out.

    Raises:
        SynthConfigError / ConfigError: an unknown preset, option or value (before any folder is created).
        OutputError: ``out_dir`` cannot be a folder or be written.
    """
    from imupipe.io.atomic import ensure_dir
    from imupipe.synth import parse_mounts, scenario, synthesize
    from imupipe.synth import preset as named

    given = {k: v for k, v in options.items() if v is not None and v != []}
    if mounts:
        given["mounts"] = parse_mounts(mounts)
    cfg = named(preset, seed=seed, **given) if preset else scenario(seed=seed, **given)
    ensure_dir(out_dir)  # a path that cannot be a folder: one line naming it, before any work
    path = synthesize(Path(out_dir), config=cfg)
    what = f"{cfg.protocol}, starts {cfg.initial_posture}" + (f", preset {preset}" if preset else "")
    return f"synthetic trial (seed {seed}, {what}) written to {path}"


def view_recording(target: str | Path, *, save_only: bool = False) -> str | None:
    """``imupipe view``: open a run's ``run.rrd`` in the rerun viewer; with ``save_only`` only check it (headless)
    and return the line saying so.

    Raises:
        InputFormatError: no recording at ``target``, or one that cannot be read.
    """
    from imupipe.viz.view import entity_paths, view  # view() with save_only only validates the file

    rrd = view(target, save_only=save_only)
    if save_only:
        return f"{rrd}: {len(entity_paths(rrd))} entities, readable (not opened: --save-only)"
    return None


def write_config_template(out: str | Path, text: str) -> None:
    """Write the config template ``text`` to a new file ``out`` (atomically; an existing file is kept).

    Raises:
        ConfigError: ``out`` exists. OutputError: it cannot be written.
    """
    from imupipe.io.atomic import write_text

    path = Path(out)
    if path.exists():
        raise ConfigError(f"{path}: already exists (not overwritten)")
    write_text(path, text)


def run_table(summary: Mapping[str, Any]) -> str:
    """The per-stage table of a run's ``summary.json`` (status, time, headline numbers)."""
    from imupipe.report.table import format_run_table

    return format_run_table(summary)


def control_lines(
    control: Mapping[str, Any], simulation: Mapping[str, Any], out_dir: str | Path
) -> list[str]:
    """What ``imupipe control`` prints: the headline keys of its two documents and the folder, as JSON."""
    keys_c = ("kind", "period_s", "closed_loop_multipliers", "riccati_residual", "riccati_periodicity_error")
    keys_s = ("orbit_distance_initial", "orbit_distance_final", "max_abs_torque_nm", "within_capacity")
    summary = {
        "control": {k: control.get(k) for k in keys_c},
        "simulation": {k: simulation.get(k) for k in keys_s},
        "out_dir": str(out_dir),
    }
    return [json.dumps(summary, indent=2, sort_keys=True)]


def os_error_line(err: OSError) -> str | None:
    """An OS error no library call turned into an :class:`OutputError` (a full disk, a read-only folder...), as
    the one line the CLI prints; None when it is not the environment's (a bug: the CLI prints the traceback)."""
    from imupipe.io.atomic import ENVIRONMENT_ERRNOS, output_error

    if err.errno not in ENVIRONMENT_ERRNOS:
        return None
    where = err.filename if err.filename is not None else "a file"
    return str(output_error(err, where, ""))
