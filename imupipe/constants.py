"""Physical constants and unit conversions, declared once (a base module: every layer may import it).

Two values of gravity live side by side on purpose:

* :data:`STANDARD_GRAVITY_MPS2` (9.80665 m/s^2, the CGPM's standard acceleration of gravity) is the *unit* g: an
  accelerometer table recorded in g, a noise density given in ug/sqrt(Hz), the norm the data-quality checks
  compare a sensor at rest with.
* :data:`GRAVITY_MPS2` (9.81 m/s^2) is the gravity *of the world the library models*: the planar models'
  Pinocchio gravity (hence alpha, beta, gamma of the reduced dynamics, seed 004 eq. (3.13), every orbit, gain and
  closed loop), the synthetic trials' specific force, the hip-height integration of the kinematics, the ZMP and
  the still test of the static pose. It stays 9.81: the demo's result files and the three control configs'
  documents depend on it (switching it to 9.80665 changes ``control.json``, ``simulation.json`` and the files of
  the interaction stage), and the bundled dataset was generated with it. A measured local g differs from either
  by up to 0.3 %, more than their difference (0.035 %).

Angles are radians inside the library; :data:`RAD_PER_DEG` and :data:`DEG_PER_RAD` convert at the edges
(``x_rad = x_deg * RAD_PER_DEG``, ``x_deg = x_rad * DEG_PER_RAD``), like ``np.deg2rad`` and ``np.rad2deg``.
"""

from __future__ import annotations

import math

#: Standard acceleration of gravity [m/s^2] (3rd CGPM, 1901): the unit g of accelerometer data and noise figures.
STANDARD_GRAVITY_MPS2 = 9.80665
#: Gravity of the modelled world [m/s^2]: models, synthetic trials, kinematics, balance (see the module docstring).
GRAVITY_MPS2 = 9.81
#: Radians per degree [rad/deg]: ``x_rad = x_deg * RAD_PER_DEG``.
RAD_PER_DEG = math.pi / 180.0
#: Degrees per radian [deg/rad]: ``x_deg = x_rad * DEG_PER_RAD``.
DEG_PER_RAD = 180.0 / math.pi
