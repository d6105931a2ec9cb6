"""The one place that names rerun entity paths; the tree mirrors the pipeline stages.

::

    /raw/<sensor>/{acc,gyr,mag}          ingest: raw signals per sensor (time series)
    /fusion/<sensor>/orientation         fusion: sensor -> world rotation (3D frame)
    /fusion/<sensor>/attitude_std        fusion: 1-sigma attitude error [rad]
    /fusion/<sensor>/gating              fusion: acc / mag update flags (0 no sample, 1 used, 2 gated)
    /kinematics/<coord>                  angles: q of every joint and segment [rad]
    /body/recorded, /body/vhc            stick figure of the 4-segment model (recorded, rebuilt from the VHC)
    /vhc/<coord>/data, /vhc/<coord>/fit  vhc: q_j against theta, measured points and fitted curves
    /control/orbit                       control: phase portrait (theta, theta_dot) with the orbit
    /control/orbit/levels                control: level sets of the first integral H (neighbouring motions)
    /control/orbit/singular              control: alpha = 0 (vertical lines: no motion crosses, or one rate)
    /control/K/<i>                       control: feedback gains K(t)
    /sim/distance, /sim/torque/<joint>, /sim/body   simulation: closed loop
    /balance/<motion>/x/{com,zmp,support}   interaction: CoM x, ZMP (multibody, cart-table), support bounds [m]
    /balance/<motion>/{margin,risk}      interaction: ZMP margin [m], falling risk (1) per sample
    /interaction/beta/<metric>           interaction: the beta sweep, on the beta_permille timeline
    /interaction/assist/{dq,corrective,wearer}/<joint>   interaction: the admittance loop (beta = 1)
"""

from __future__ import annotations

TIME = "time"
"""Timeline of the recording [s from the first common sample]."""
ORBIT_TIME = "orbit_time"
"""Timeline along one period (or horizon) of the reference motion [s]."""
SIM_TIME = "sim_time"
"""Timeline of the closed-loop simulation [s]."""
BETA = "beta_permille"
"""Sequence timeline of the beta sweep: 1000 beta (integer)."""
ASSIST_TIME = "assist_time"
"""Timeline of the simulated admittance loop [s] (the recording's clock along the repetition)."""

RAW = "/raw"
FUSION = "/fusion"
KINEMATICS = "/kinematics"
BODY = "/body"
VHC = "/vhc"
CONTROL = "/control"
SIM = "/sim"
BALANCE = "/balance"
INTERACTION = "/interaction"


def raw(sensor: str, kind: str) -> str:
    """Raw signal ``kind`` (``acc``, ``gyr`` or ``mag``) of one sensor."""
    assert kind in ("acc", "gyr", "mag"), kind
    return f"{RAW}/{sensor}/{kind}"


def fusion_frame(sensor: str) -> str:
    """Entity path of a sensor's fused frame."""
    return f"{FUSION}/{sensor}"


def fusion_orientation(sensor: str) -> str:
    """Entity path of a sensor's fused orientation."""
    return f"{FUSION}/{sensor}/orientation"


def fusion_std(sensor: str) -> str:
    """Entity path of a sensor's attitude std [rad]."""
    return f"{FUSION}/{sensor}/attitude_std"


def fusion_gating(sensor: str) -> str:
    """Per-sample update flags of one sensor: 0 no sample, 1 used, 2 gated (acc and mag series)."""
    return f"{FUSION}/{sensor}/gating"


def kinematics(coord: str) -> str:
    """Entity path of a joint or segment angle."""
    return f"{KINEMATICS}/{coord}"


def body(which: str) -> str:
    """Stick figure: ``recorded`` (from the angles) or ``vhc`` (rebuilt from theta and the constraints)."""
    return f"{BODY}/{which}"


def vhc_data(coord: str) -> str:
    """Entity path of a coordinate's recorded samples against theta."""
    return f"{VHC}/{coord}/data"


def vhc_fit(coord: str) -> str:
    """Entity path of a coordinate's fitted constraint Phi_j(theta)."""
    return f"{VHC}/{coord}/fit"


def control_orbit() -> str:
    """Entity path of the orbit in the phase plane."""
    return f"{CONTROL}/orbit"


def control_levels() -> str:
    """Entity path of the integral-of-motion levels."""
    return f"{CONTROL}/orbit/levels"


def control_singular() -> str:
    """Entity path of the singular points (alpha = 0)."""
    return f"{CONTROL}/orbit/singular"


def control_gain(index: int) -> str:
    """Entity path of the gain K(t) entry ``index``."""
    return f"{CONTROL}/K/{index}"


def sim_distance() -> str:
    """Entity path of the closed loop's distance to the orbit."""
    return f"{SIM}/distance"


def sim_torque(joint: str) -> str:
    """Entity path of a joint's closed-loop torque [N m]."""
    return f"{SIM}/torque/{joint}"


def sim_body() -> str:
    """Entity path of the simulated body."""
    return f"{SIM}/body"


def balance(motion: str, quantity: str) -> str:
    """``motion`` recorded or simulated; ``quantity`` com, zmp, support (under ``x/``), margin or risk."""
    assert motion in ("recorded", "simulated"), motion
    assert quantity in ("com", "zmp", "support", "margin", "risk"), quantity
    sub = "x/" if quantity in ("com", "zmp", "support") else ""
    return f"{BALANCE}/{motion}/{sub}{quantity}"


def beta_metric(metric: str) -> str:
    """Entity path of a transparency metric over beta."""
    return f"{INTERACTION}/beta/{metric}"


def assist(quantity: str, joint: str) -> str:
    """Entity path of an assist quantity (``dq``, ``corrective``, ``wearer``) of a joint."""
    assert quantity in ("dq", "corrective", "wearer"), quantity
    return f"{INTERACTION}/assist/{quantity}/{joint}"
