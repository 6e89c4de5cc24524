"""``elbow.plan``: trajectory optimisation (iLQR / box-DDP) from Python, as ``elbow plan``."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from elbow._elbow import Arm, _plan


@dataclass(frozen=True)
class PlanResult:
    """A solved plan: the arrays of ``elbow plan``'s trajectory.csv and its plan.json.

    ``t`` (N+1,) s: the knot times ``k dt``. ``x`` (N+1, 4): the states ``(q1, q2, qd1, qd2)``
    (rad, rad/s), ``x[k + 1]`` one integrator step of ``x[k]`` under ``u[k]``
    (``elbow.step(arm, x[k], u[k], dt, integrator)`` reproduces it bit for bit). ``u`` (N, 2):
    the torques (N·m) within the limits, row ``k`` held over ``[t_k, t_{k+1}]``, exactly 0 at a
    passive joint. ``gains`` (N, 2, 4): ``K_k`` of the feedback law
    ``tau = clamp(u[k] - K_k (x - x[k]))`` (N·m per rad and per rad/s), zero rows where a
    torque was clamped. ``report``: plan.json's dict (``cost``, ``iterations``,
    ``converged``, ``solve_time_s``, ``final_error``, ``reason``, ``knots``).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    gains: np.ndarray
    report: dict[str, Any] = field(repr=False)

    @property
    def converged(self) -> bool:
        """Whether the solve converged with the goal reached (``report["converged"]``)."""
        return bool(self.report["converged"])

    @property
    def cost(self) -> float:
        """The plan's cost ``J`` (``report["cost"]``)."""
        return float(self.report["cost"])


def plan(problem: str | os.PathLike | dict, init: ArrayLike | None = None,
         arm: Arm | None = None) -> PlanResult:
    """Solve a trajectory-optimisation problem exactly as ``elbow plan`` does.

    ``problem``: a path to a problem file, its TOML text, or a dict of the same keys
    (``arm``, ``dt``, ``duration``, ``integrator``, ``start``, ``goal``, ``cost``, optional
    ``solver``; docs/cli.md). ``init``: warm-start torques of shape (M, 2), e.g. an earlier
    plan's ``u`` (held at the last row when shorter than the horizon). ``arm``: replaces the
    problem's arm. A plan that does not converge (an unreachable goal, limits too tight) is
    still returned with ``converged`` false and ``report["reason"]`` saying why; bad input
    raises ValueError (also a file that cannot be read; TypeError for a wrong type).
    """
    t, x, u, gains, report = _plan(problem, None if init is None else np.asarray(init, float), arm)
    return PlanResult(t=t, x=x, u=u, gains=gains, report=report)
