"""Type stubs of the compiled module ``elbow._elbow`` (re-exported by ``elbow``).

Arrays: ``ArrayLike`` inputs of real numbers, shape ``(..., 2)``, are converted to float64 (any layout;
strings, complex numbers and dates raise TypeError);
outputs are new float64 arrays with the inputs' broadcast leading shape. SI units, radians.
"""

from collections.abc import Sequence
from os import PathLike
from typing import Literal, TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from elbow._simulation import SimulationResult

__version__: str
PARALLEL_MIN: int

F64 = NDArray[np.float64]

class LinkDict(TypedDict, total=False):
    mass: float  # kg, > 0
    length: float  # m, > 0
    com: float  # m from the link's own joint, 0 <= com <= length (default length/2)
    inertia: float  # kg m^2 about the centre of mass (default mass*length^2/12)

class Arm:
    """A validated planar 2R arm (SI units)."""

    def __init__(
        self,
        link1: LinkDict | None = None,
        link2: LinkDict | None = None,
        gravity: float = 9.81,
        friction: tuple[float, float] = (0.0, 0.0),
        torque_limit: tuple[float, float] | None = None,
    ) -> None: ...
    @staticmethod
    def from_toml(text: str, name: str = "<string>") -> Arm:
        """Parse an arm file's text; errors read ``NAME:LINE:COL: message``."""
    @staticmethod
    def from_file(path: str | PathLike[str]) -> Arm:
        """Read an arm file (TOML)."""
    @staticmethod
    def preset(name: str) -> Arm:
        """``"default"``, ``"spong"`` or ``"gymnasium"``."""
    @staticmethod
    def presets() -> list[str]: ...
    @property
    def link1(self) -> dict[str, float]:
        """mass (kg), length (m), com (m), inertia (kg m^2) of link 1."""
    @property
    def link2(self) -> dict[str, float]:
        """mass (kg), length (m), com (m), inertia (kg m^2) of link 2."""
    @property
    def gravity(self) -> float:
        """g (m/s^2), along -y."""
    @property
    def friction(self) -> tuple[float, float]:
        """Viscous joint friction (N m s/rad)."""
    @property
    def torque_limit(self) -> tuple[float, float] | None:
        """Symmetric joint torque limits (N m)."""
    @property
    def lengths(self) -> tuple[float, float]:
        """(l1, l2) (m)."""
    @property
    def reach(self) -> float:
        """l1 + l2 (m)."""
    @property
    def inner_reach(self) -> float:
        """|l1 - l2| (m)."""
    def to_toml(self) -> str:
        """The arm as an arm file that ``from_toml`` reads back equal."""

def forward_kinematics(arm: Arm, q: ArrayLike) -> tuple[F64, F64]:
    """(elbow, tip) positions (m), each (..., 2), from joint angles q (rad) (..., 2)."""

def jacobian(arm: Arm, q: ArrayLike) -> F64:
    """Tip Jacobian (m/rad), (..., 2, 2)."""

def ik(
    arm: Arm,
    target: ArrayLike,
    branch: Literal["up", "down"] = "up",
    errors: Literal["raise", "nan"] = "raise",
) -> F64:
    """Joint angles (rad) (..., 2) putting the tip at target (m) (..., 2)."""

def ik_all(arm: Arm, target: ArrayLike, errors: Literal["raise", "nan"] = "raise") -> F64:
    """Both IK solutions (rad), (..., 2, 2): [..., 0, :] elbow up, [..., 1, :] elbow down."""

def joint_torques(arm: Arm, q: ArrayLike, force: ArrayLike, with_gravity: bool = False) -> F64:
    """tau = J^T F (+ g(q)) (N m) (..., 2) for the tip force F (N) the tip exerts."""

def mass_matrix(arm: Arm, q: ArrayLike) -> F64:
    """M(q) (kg m^2), (..., 2, 2)."""

def coriolis(arm: Arm, q: ArrayLike, qd: ArrayLike) -> F64:
    """C(q, qd) qd (N m), (..., 2)."""

def gravity(arm: Arm, q: ArrayLike) -> F64:
    """g(q) (N m), (..., 2)."""

def forward_dynamics(arm: Arm, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> F64:
    """qdd (rad/s^2) (..., 2) from q (rad), qd (rad/s), tau (N m)."""

def inverse_dynamics(arm: Arm, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> F64:
    """tau (N m) (..., 2) from q (rad), qd (rad/s), qdd (rad/s^2)."""

def energy(arm: Arm, q: ArrayLike, qd: ArrayLike) -> tuple[F64, F64]:
    """(kinetic, potential) energies (J), each of the leading shape."""

def linearize(arm: Arm, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> tuple[F64, F64]:
    """(A (..., 4, 4), B (..., 4, 2)) of x' = f(x, tau), x = (q1, q2, qd1, qd2)."""

Integrator = Literal["rk4", "euler", "semi_implicit_euler", "dopri45"]

def step(arm: Arm, x: ArrayLike, u: ArrayLike, dt: float, integrator: Integrator = "rk4") -> F64:
    """One integrator step x+ (..., 4) from x (..., 4) under u (..., 2) N·m held over dt s."""

def step_derivatives(
    arm: Arm, x: ArrayLike, u: ArrayLike, dt: float,
    integrator: Literal["rk4", "euler", "semi_implicit_euler"] = "rk4",
) -> tuple[F64, F64]:
    """(A = dx+/dx (..., 4, 4), B = dx+/du (..., 4, 2)) of one step, exact."""

def _plan(
    problem: str | PathLike[str] | dict, init: ArrayLike | None = None, arm: Arm | None = None
) -> tuple[F64, F64, F64, F64, dict]:
    """(t, x, u, gains, report) of `elbow plan` on `problem` (elbow.plan wraps it)."""

class AcrobotDynamics:
    """Gymnasium's Acrobot-v1 dynamics with fixed settings (used by elbow.envs)."""

    def __init__(
        self,
        m1: float,
        m2: float,
        l1: float,
        lc1: float,
        lc2: float,
        i1: float,
        i2: float,
        g: float,
        max_vel1: float,
        max_vel2: float,
        dt: float,
        book: bool,
        torques: list[float],
        fast: bool = False,
        simd: str = "best",
    ) -> None: ...
    def step(
        self, state: list[float], action: int
    ) -> tuple[NDArray[np.float32], list[float], bool]: ...
    def vec_step(
        self,
        state: F64,
        actions: NDArray[np.int64],
        skip: NDArray[np.bool_],
        obs: NDArray[np.float32],
        reward: F64,
        terminated: NDArray[np.bool_],
        truncated: NDArray[np.bool_],
        steps: NDArray[np.int64],
        max_steps: int,
    ) -> None: ...

def arm_env_step(
    arm: Arm,
    integrator: str,
    dt: float,
    state: F64,
    tau: F64,
    tip: F64,
    force: F64,
    wall: tuple[tuple[float, float], tuple[float, float], float, float, float] | None = None,
) -> list[int]:
    """The rows whose step failed (each kept as it was)."""
def check_wall(
    wall: tuple[tuple[float, float], tuple[float, float], float, float, float],
) -> None: ...
def check_integrator(name: str) -> None: ...
def render_arms(
    lengths: tuple[float, float],
    actuated: tuple[bool, bool],
    q: F64,
    size: tuple[int, int],
    radius: float,
    targets: F64 | None = None,
    wall: tuple[tuple[float, float], tuple[float, float]] | None = None,
    wall_half_length: float = 1.0,
    goal_y: float | None = None,
) -> NDArray[np.uint8]: ...

def _simulate(
    scenario: str | dict, arm: Arm | None = None, keep: bool = True
) -> tuple[F64, list[str], dict, str, str, list[str], BaseException | None]: ...

class OutputFile:
    """An output file claimed (checked, locked) and written as ``elbow sweep --out`` writes:
    temporary + rename for a regular file, through a symlink, in place for a device/FIFO."""

    def __init__(self, path: str | PathLike) -> None: ...
    def write(self, text: str) -> None:
        """Write the whole file (OSError with the command's message)."""
    def close(self) -> None:
        """Release the lock."""
    @property
    def path(self) -> PathLike[str]: ...
    def __enter__(self) -> OutputFile: ...
    def __exit__(self, *exc: object) -> None: ...

class MissingFileError(FileNotFoundError, ValueError):
    """A file that is not there (also a ValueError, as elbow's other input errors)."""

class Simulation:
    """A scenario being stepped; ``controller`` is an optional ``tau = f(t, q, qd)``."""

    def __init__(self, scenario: str | dict, controller: object = None, arm: Arm | None = None) -> None: ...
    def step(self) -> str | None:
        """One dt; None while running, else the outcome's status."""
    def run_until(self, t: float) -> str | None:
        """Advance to time t (s); Ctrl-C raises KeyboardInterrupt, the run left where it got to,
        every step whole, and ready to go on (also when it arrives inside the controller)."""
    @property
    def time(self) -> float:
        """Simulated time (s)."""
    @property
    def state(self) -> tuple[F64, F64]:
        """(q (rad), qd (rad/s))."""
    def set_state(self, q: tuple[float, float], qd: tuple[float, float]) -> None: ...
    def apply_tip_force(self, force: tuple[float, float]) -> None:
        """External force on the tip (N), held until changed."""
    def sample(self) -> dict[str, float]: ...
    def summary(self) -> dict: ...
    @property
    def outcome(self) -> tuple[str, str] | None: ...
    @property
    def arm(self) -> Arm: ...

class SweepPlan:
    """The points of an ``elbow sweep`` spec, numbered as the command numbers them;
    ``plan.row(i, elbow.simulate(plan.point(i)))`` is the command's CSV line of point i."""

    @staticmethod
    def from_file(path: str | PathLike[str], arm: Arm | None = None) -> SweepPlan:
        """Read a spec file; its ``scenario`` is relative to the spec's folder. ValueError
        (``PATH:LINE:COL: ...``) for a bad spec, ``cannot read PATH: ...`` for a file that is
        missing, a folder or larger than 8 MiB (the command's reader)."""
    @staticmethod
    def from_toml(
        text: str,
        base_dir: str | PathLike[str] = ".",
        arm: Arm | None = None,
        name: str = "<string>",
    ) -> SweepPlan:
        """A spec from its text; its ``scenario`` is relative to ``base_dir``."""
    def __len__(self) -> int:
        """The number of points."""
    @property
    def name(self) -> str: ...
    @property
    def keys(self) -> list[str]:
        """The varied keys, in the spec's order."""
    @property
    def columns(self) -> list[str]:
        """``index``, the keys, ``status``, ``reason``, ``t_final`` (s), ..., ``run_time_s`` (s)."""
    @property
    def header(self) -> str:
        """The CSV's first line (no newline)."""
    def point(self, index: int) -> str:
        """Point ``index``'s scenario as self-contained TOML text (arm inline, no paths).
        ValueError (the row's reason) for an invalid point, IndexError out of range."""
    def value_cells(self, index: int) -> list[str]:
        """Point ``index``'s values as the CSV writes them."""
    def row(
        self, index: int, outcome: SimulationResult | Sequence[str] | BaseException
    ) -> str:
        """Point ``index``'s CSV line (no newline) from its ``SimulationResult``, its
        ``sweep_cells``, or the exception ``point``/``simulate`` raised (an invalid row)."""

# System identification (src/sysid.rs; docs/sysid.md, docs/python.md).
REGRESSOR_COLUMNS: list[str]

class Identification:
    """The result of identify: the fitted arm, the report, the arm file."""

    @property
    def arm(self) -> Arm:
        """The fitted arm, with the base arm's driven joints and torque limits."""
    @property
    def report(self) -> dict[str, object]:
        """The dict of `elbow sysid --json` (docs/sysid.md)."""
    def to_toml(self) -> str:
        """The fitted arm file (TOML) with the fit's figures in comments."""

def identify(
    paths: str | PathLike[str] | Sequence[str | PathLike[str]],
    *,
    arm: Arm,
    convention: Literal["dfki", "elbow"] | None = None,
    model: Literal["rigid", "viscous", "coulomb", "rotor"] | None = None,
    holdout: str | PathLike[str] | Sequence[str | PathLike[str]] | None = None,
    columns: str | None = None,
    gear: tuple[float, float] | None = None,
    leave_one_out: bool = False,
) -> Identification:
    """Fit arm's parameters to measured runs (CSV logs, plain or gzipped), as `elbow sysid`."""

def regressor(
    q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *, arm: Arm, coulomb_speed: float | None = None
) -> F64:
    """Y (..., 2, 9) of tau = Y theta, columns in the order of REGRESSOR_COLUMNS."""
