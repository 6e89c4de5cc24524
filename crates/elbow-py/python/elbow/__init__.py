"""elbow: the planar two-link revolute (2R elbow) arm, from Python.

Units are SI throughout and angles are in radians. ``q = (q1, q2)``: ``q1`` is link 1's angle
from +x, ``q2`` link 2's angle relative to link 1 (counter-clockwise positive); gravity acts
along -y.

Every function takes the arm first and arrays of shape ``(..., 2)`` (anything NumPy converts
to float64, any layout or strides; leading shapes broadcast) and returns new arrays of the
matching leading shape. Large inputs run with the GIL released on several threads. Bad input
raises ``ValueError`` with the library's one-line message (the same as the ``elbow`` CLI's).

Importing ``elbow`` registers the Gymnasium environments ``elbow/Acrobot-v1``,
``elbow/Reach-v0`` and ``elbow/WallPush-v0`` when Gymnasium is installed.
"""

from elbow._elbow import (
    Arm,
    MissingFileError,
    Simulation,
    SweepPlan,
    __version__,
    coriolis,
    energy,
    forward_dynamics,
    forward_kinematics,
    gravity,
    ik,
    ik_all,
    inverse_dynamics,
    jacobian,
    joint_torques,
    linearize,
    mass_matrix,
    step,
    step_derivatives,
)

from elbow._elbow import REGRESSOR_COLUMNS, Identification, identify, regressor
from elbow._simulation import SimulationResult, simulate
from elbow._sweep import run_sweep_points
from elbow._plan import PlanResult, plan

__all__ = [
    "Arm",
    "MissingFileError",
    "Simulation",
    "SimulationResult",
    "simulate",
    "SweepPlan",
    "run_sweep_points",
    "__version__",
    "coriolis",
    "energy",
    "forward_dynamics",
    "forward_kinematics",
    "gravity",
    "ik",
    "ik_all",
    "inverse_dynamics",
    "jacobian",
    "joint_torques",
    "linearize",
    "mass_matrix",
    "step",
    "step_derivatives",
    "plan",
    "PlanResult",
]

__all__ += ["Identification", "REGRESSOR_COLUMNS", "identify", "regressor"]

try:
    import gymnasium as _gymnasium  # noqa: F401
except ImportError:  # the environments need Gymnasium; the rest of the package does not
    pass
else:
    from elbow.envs import register as _register

    _register()
