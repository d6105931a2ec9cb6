"""Stage 5, vhc: fit q_j = Phi_j(theta) per phase and pooled per kind -> vhc.json."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from imupipe.config import Config
from imupipe.io.atomic import write_json
from imupipe.pipeline.base import Stage, StageResult

OUTPUT = "vhc.json"


def run(inputs: dict[str, Any], cfg: Config, out_dir: Path) -> StageResult:
    from imupipe.vhc.fit import VhcParams, fit_vhc

    t, q, qd, _ = inputs["angles"].available_series()
    choice = inputs["motion"].choice
    params = VhcParams(
        degree=cfg.vhc.degree,
        constrain_rest_poses=cfg.vhc.constrain_rest_poses,
        rest_window_s=cfg.vhc.rest_window_s,
    )
    result = fit_vhc(t, q, qd, choice, params=params)
    doc = result.to_json()
    write_json(out_dir / OUTPUT, doc)
    worst = max(
        (max(p["rms_residual_rad"].values(), default=0.0) for p in doc["phases"]), default=float("nan")
    )
    summary = {
        "headline": {
            "generator": result.generator,
            "degree": result.degree,
            "phases": len(result.phases),
            "worst_rms_deg": float(np.degrees(worst)),
        },
        "pooled_kinds": [p.kind for p in result.pooled],
    }
    data = [
        {
            "label": f"{ph.kind} {i + 1}",
            "time_s": t[gen.start_index : gen.end_index + 1],
            "generator": result.generator,
            "theta": np.asarray(gen.theta.theta_rad),
            "q": {k: v[gen.start_index : gen.end_index + 1] for k, v in q.items() if k != result.generator},
            "coefficients": ph.coefficients(),
        }
        for i, (ph, gen) in enumerate(zip(result.phases, choice.phases, strict=True))
    ]
    return StageResult(artifact={"result": result, "log": data}, summary=summary, outputs=(OUTPUT,))


def log(rec: Any, artifact: Any, cfg: Config) -> None:
    from imupipe.viz.log import log_vhc, log_vhc_body

    log_vhc(rec, artifact["log"])
    phases = artifact["log"]
    if phases:
        t = np.concatenate([p["time_s"] for p in phases])
        coords = set.intersection(*(set(p["coefficients"]) for p in phases))
        fit = {
            c: np.concatenate(
                [np.polynomial.polynomial.polyval(p["theta"], p["coefficients"][c]) for p in phases]
            )
            for c in coords
        }
        fit[phases[0]["generator"]] = np.concatenate([p["theta"] for p in phases])
        log_vhc_body(rec, t, fit, height_m=cfg.model.human.height_m)


STAGE = Stage(
    name="vhc",
    description="Fit the virtual holonomic constraints q_j = Phi_j(theta) per phase and pooled",
    version=3,
    sections=("vhc",),
    needs=("angles", "motion"),
    library=(("imupipe.vhc.fit", "fit_vhc"),),
    run=run,
    log=log,
)
