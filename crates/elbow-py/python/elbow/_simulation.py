"""``elbow.simulate``: run a scenario file to the end and get its time series as arrays."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from elbow._elbow import Arm, _simulate


@dataclass(frozen=True)
class SimulationResult:
    """A finished run.

    ``columns``: the CSV's columns of ``elbow simulate`` (``t`` s, ``q1 q2`` rad, ``qd1 qd2``
    rad/s, ``tau1 tau2`` N·m, ``x y`` m, ``xd yd`` m/s, ``fx fy`` N the tip exerts on the
    obstacles, ``energy`` J) as float64 arrays, each a contiguous view of one (14, rows) block
    (also attributes: ``result.q1``). ``summary``: every key of ``elbow simulate``'s
    summary.json, with the same values (``scenario``, ``status``, ``controller``, ``steps``,
    ``rows``, ``initial_state`` and ``final_state``, ``tracking_error`` with its RMS,
    settling time and overshoot, the ``energy`` account, the ``contact`` block, ``balance``
    (for ``lqr``/``swing_up``: ``target`` rad, ``reached_at`` and ``held_from`` s, the first
    instant within 0.01 rad and 0.1 rad/s of the target and the one from which it stayed so
    to the end; else ``None``), ...), then the initial and final samples (``initial``,
    ``final``: dicts of the columns), the error maxima and the peak contact force.
    ``status``: ``"completed"``, ``"diverged"``,
    ``"controller_failed"`` or ``"interrupted"``; ``outcome``: its one-line message.
    ``sweep_cells``: the run's row of an ``elbow sweep`` CSV after the index and the varied
    values (``status``, ``reason``, ``t_final`` s, ..., ``run_time_s`` s: the columns of
    ``SweepPlan.columns`` after the keys), as the command writes them; ``SweepPlan.row``
    makes the whole line.
    """

    columns: dict[str, np.ndarray]
    summary: dict[str, Any]
    status: str
    outcome: str
    data: np.ndarray = field(repr=False)
    sweep_cells: tuple[str, ...] = field(default=(), repr=False)

    def __getattr__(self, name: str) -> np.ndarray:
        cols = object.__getattribute__(self, "columns")
        if name in cols:
            return cols[name]
        raise AttributeError(name)


def _result(data, names, summary, status, outcome, cells) -> SimulationResult:
    return SimulationResult(
        columns={n: data[i] for i, n in enumerate(names)},
        summary=summary, status=status, outcome=outcome, data=data,
        sweep_cells=tuple(cells),
    )


def simulate(scenario: str | os.PathLike | dict, arm: Arm | None = None) -> SimulationResult:
    """Run a scenario (a path to a scenario file, its TOML text, or a dict of the same
    keys) as ``elbow simulate`` does, with the GIL released; ``arm`` overrides the
    scenario's arm.

    Raises ValueError (with ``NAME:LINE:COL``) for a bad scenario, for a start whose torques
    or energy are not finite (as ``elbow simulate`` refuses it), for a file the command would
    not read (missing, a folder, larger than 8 MiB: ``cannot read PATH: ...``), and for a run
    whose time series would be larger than ``elbow simulate`` writes (4 GB as CSV: raise
    ``record_every`` or shorten ``duration``).

    Ctrl-C (SIGINT) stops the run within a fraction of a second: the KeyboardInterrupt (or
    whatever the signal handler raised) is raised with the partial run attached as its
    ``.result`` attribute, a ``SimulationResult`` with status ``"interrupted"`` that holds
    every row recorded up to the stop::

        try:
            r = elbow.simulate("long.toml")
        except KeyboardInterrupt as e:
            r = e.result   # r.status == "interrupted"
    """
    *out, raised = _simulate(
        os.fspath(scenario) if isinstance(scenario, os.PathLike) else scenario, arm
    )
    result = _result(*out)
    if raised is not None:
        raised.result = result
        raise raised
    return result
