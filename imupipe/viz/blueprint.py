"""The default layout of ``run.rrd``, declared in code."""

from __future__ import annotations

from typing import Any

from imupipe.viz import paths


def default_blueprint() -> Any:
    """The default rerun blueprint: one view per stage."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(
        rrb.Tabs(
            rrb.Horizontal(
                rrb.TimeSeriesView(origin=paths.RAW, name="Raw signals"),
                rrb.Spatial3DView(origin=paths.FUSION, name="Fused orientations"),
                name="Sensors",
            ),
            rrb.Horizontal(
                rrb.TimeSeriesView(origin=paths.KINEMATICS, name="Angles"),
                rrb.Spatial3DView(origin=paths.BODY, name="Stick figure (recorded vs VHC)"),
                name="Kinematics",
            ),
            rrb.Spatial2DView(origin=paths.VHC, name="q_j against theta"),
            rrb.Horizontal(
                rrb.Spatial2DView(origin=paths.control_orbit(), name="Phase portrait"),
                rrb.TimeSeriesView(origin=f"{paths.CONTROL}/K", name="K(t)"),
                name="Control",
            ),
            rrb.Horizontal(
                rrb.Spatial3DView(origin=paths.sim_body(), name="Closed loop"),
                rrb.Vertical(
                    rrb.TimeSeriesView(origin=f"{paths.SIM}/torque", name="Torques"),
                    rrb.TimeSeriesView(origin=paths.sim_distance(), name="Distance to the orbit"),
                ),
                name="Simulation",
            ),
            rrb.Horizontal(
                rrb.Vertical(
                    rrb.TimeSeriesView(
                        origin=f"{paths.BALANCE}/recorded/x", name="Recorded: CoM, ZMP, support [m]"
                    ),
                    rrb.TimeSeriesView(origin=f"{paths.BALANCE}/recorded", name="Recorded: margin, risk"),
                ),
                rrb.Vertical(
                    rrb.TimeSeriesView(origin=f"{paths.BALANCE}/simulated", name="Simulated closed loop"),
                    rrb.TimeSeriesView(origin=f"{paths.INTERACTION}/beta", name="Beta sweep"),
                    rrb.TimeSeriesView(origin=f"{paths.INTERACTION}/assist", name="Admittance loop"),
                ),
                name="Balance",
            ),
        ),
        collapse_panels=True,
    )
