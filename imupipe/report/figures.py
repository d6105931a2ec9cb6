"""Report figures (matplotlib, Agg backend) drawn from the contract's result files, never from library objects."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from imupipe.conventions import JOINTS, SEGMENTS
from imupipe.io.atomic import atomic_path

_PHASE_COLORS = {"stand_to_sit": "#f4a582", "sit_to_stand": "#92c5de"}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path, dpi: int) -> None:
    """Save ``fig`` as PNG atomically (no temporary file stays when it fails) and close it in every case."""
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi, format="png", metadata={"Software": None})
    finally:
        _plt().close(fig)


def read_angles_csv(path: Path) -> dict[str, np.ndarray]:
    """``angles.csv`` -> column name -> (N,) array (empty cells are NaN)."""
    import pyarrow.csv as pacsv

    # Arrow's parser converts decimal text to the nearest double, as Python's float() does.
    table = pacsv.read_csv(path, convert_options=pacsv.ConvertOptions(strings_can_be_null=False))
    return {
        name: np.asarray(table.column(name).to_numpy(zero_copy_only=False), dtype=float)
        for name in table.column_names
    }


def plot_angles(
    angles: Mapping[str, np.ndarray], phases: Sequence[Mapping[str, Any]], path: Path, dpi: int
) -> None:
    """Plot the angles [deg] over time with the phases shaded; save a PNG at ``dpi``."""
    plt = _plt()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    t = angles["time_s"]
    for ax, names, title in ((axes[0], SEGMENTS, "segment angles"), (axes[1], JOINTS, "joint angles")):
        for name in names:
            if name in angles and np.isfinite(angles[name]).any():
                ax.plot(t, np.degrees(angles[name]), label=name, lw=1)
        for p in phases:
            ax.axvspan(
                p["start_s"], p["end_s"], color=_PHASE_COLORS.get(p["kind"], "#dddddd"), alpha=0.4, lw=0
            )
        ax.set_ylabel(f"{title} [deg]")
        ax.legend(loc="upper right", fontsize=7, ncol=4)
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("time [s] (shaded: stand-to-sit orange, sit-to-stand blue)")
    fig.tight_layout()
    _save(fig, path, dpi)


def plot_vhc(
    angles: Mapping[str, np.ndarray],
    vhc: Mapping[str, Any],
    phases: Sequence[Mapping[str, Any]],
    path: Path,
    dpi: int,
) -> None:
    """q_j against theta: the measured samples of every phase and the fitted polynomials."""
    plt = _plt()
    gen = vhc.get("generator")
    coords = [c for c in (*JOINTS, *SEGMENTS) if c != gen and c in angles and np.isfinite(angles[c]).any()]
    n = max(1, len(coords))
    cols = min(4, n)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 2.6 * rows), squeeze=False)
    t = angles["time_s"]
    theta = angles.get(gen) if gen else None
    weights = vhc.get("generator_weights") or {}
    if theta is None and weights and all(j in angles for j in weights):  # theta = w^T q ("combination")
        theta = np.sum([float(w) * np.asarray(angles[j], dtype=float) for j, w in weights.items()], axis=0)
    # time is increasing: each phase's samples start_s <= t <= end_s are one index range; the samples of every
    # phase of a kind are drawn as one line of markers (NaN between phases), and the fits as one black line,
    # so the cost is two artists per kind whatever the number of repetitions
    spans: dict[str, list[slice]] = {}
    for p in phases:
        lo = int(np.searchsorted(t, p["start_s"], side="left"))
        hi = int(np.searchsorted(t, p["end_s"], side="right"))
        spans.setdefault(p["kind"], []).append(slice(lo, hi))
    grids = [
        (np.linspace(ph["theta_range"][0], ph["theta_range"][1], 100), ph.get("coefficients", {}))
        for ph in vhc.get("phases", [])
        if ph.get("theta_range") is not None
    ]
    for k, coord in enumerate(coords):
        ax = axes[k // cols][k % cols]
        for kind, sl in spans.items():
            if theta is None:
                break
            ax.plot(
                np.degrees(_joined([theta[m] for m in sl])),
                np.degrees(_joined([angles[coord][m] for m in sl])),
                ".",
                ms=1.5,
                color=_PHASE_COLORS.get(kind, "grey"),
            )
        fits = [(g, c[coord]) for g, c in grids if coord in c]
        if fits:
            ax.plot(
                np.degrees(_joined([g for g, _ in fits])),
                np.degrees(_joined([np.polynomial.polynomial.polyval(g, c) for g, c in fits])),
                "k-",
                lw=0.8,
            )
        ax.set_title(coord, fontsize=9)
        ax.set_xlabel(f"theta = {gen} [deg]", fontsize=8)
        ax.grid(alpha=0.3)
    for k in range(len(coords), rows * cols):
        axes[k // cols][k % cols].axis("off")
    fig.tight_layout()
    _save(fig, path, dpi)


def _joined(parts: Sequence[np.ndarray]) -> np.ndarray:
    """The arrays one after the other with a NaN between two (a break in a matplotlib line)."""
    if not parts:
        return np.zeros(0)
    out = [parts[0]]
    for part in parts[1:]:
        out += [np.array([np.nan]), part]
    return np.concatenate(out)


def plot_multipliers(control: Mapping[str, Any], path: Path, dpi: int) -> None:
    """Plot the closed-loop Floquet multipliers against the unit circle; save a PNG at ``dpi``."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4.2, 4.2))
    circle = np.exp(1j * np.linspace(0, 2 * np.pi, 200))
    ax.plot(circle.real, circle.imag, "k-", lw=0.6)
    for key, marker, label in (
        ("open_loop_multipliers", "x", "open loop"),
        ("closed_loop_multipliers", "o", "closed loop"),
    ):
        m = np.asarray(control.get(key, []), dtype=float).reshape(-1, 2)
        if m.size:
            ax.plot(m[:, 0], m[:, 1], marker, label=label, mfc="none")
    ax.set_aspect("equal")
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.legend(fontsize=8)
    ax.set_title("characteristic multipliers", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path, dpi)


def plot_series(
    series: Mapping[str, np.ndarray], time_s: np.ndarray, ylabel: str, path: Path, dpi: int
) -> None:
    """Plot named series over ``time_s`` [s] with ``ylabel``; save a PNG at ``dpi``."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3))
    for name, v in series.items():
        ax.plot(time_s, v, label=name, lw=1)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path, dpi)
