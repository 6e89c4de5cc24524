"""Sweeps run anywhere: the worker's half of ``SweepPlan`` (a task of a Dask cluster, a
process pool, ...). It lives in the package so that a worker imports it by name: only point
texts go to the worker and only the rows' cells come back."""

from __future__ import annotations

from collections.abc import Iterable

from elbow._elbow import _simulate
from elbow._simulation import _result


def run_sweep_points(points: Iterable[str]) -> list[tuple[str, ...] | ValueError]:
    """Run sweep points one after the other with ``elbow.simulate``.

    ``points``: scenario texts from ``SweepPlan.point(i)`` (self-contained: no file is read).
    Returns, per point in order, the run's ``sweep_cells``, or the ``ValueError`` that
    ``simulate`` raised for a point it refuses (``SweepPlan.row(i, outcome)`` makes either
    into the point's CSV line, the latter an ``invalid`` row in the command's words).
    The runs keep no time series (as ``elbow sweep``), so a long point's memory stays flat.
    Ctrl-C raises KeyboardInterrupt (its ``.result`` the interrupted point's run, without
    samples); the points already run are lost with it: run fewer per call.
    """
    out: list[tuple[str, ...] | ValueError] = []
    for text in points:
        try:
            *res, raised = _simulate(text, None, False)
        except ValueError as e:
            out.append(e)
            continue
        if raised is not None:
            raised.result = _result(*res)
            raise raised
        out.append(tuple(res[-1]))
    return out
