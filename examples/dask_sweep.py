"""A parameter study on a Dask cluster: the points of an ``elbow sweep`` spec run as tasks
with ``elbow.simulate``, and the table that comes back is ``elbow sweep SPEC --out X.csv``'s
for the same spec: the same header, rows, cell text and index order. Only ``run_time_s``
(each run's wall time) differs between any two runs.

    python examples/dask_sweep.py scenarios/sweeps/spring-gains.toml --out gains.csv
    python examples/dask_sweep.py SPEC --workers 4               # a LocalCluster, CSV printed
    python examples/dask_sweep.py SPEC --scheduler tcp://host:8786   # a running cluster
    python examples/dask_sweep.py SPEC --slurm --jobs 8 --queue short --walltime 01:00:00

The rows are the command's own: ``elbow.SweepPlan`` is the command's planner (the same
numbering of the points, the same scenario per point), ``SimulationResult.sweep_cells`` and
``SweepPlan.row`` its row writer. Workers need only ``elbow`` installed: a task gets point
texts (self-contained TOML, the arm written inline, no path in them) and sends back cells.
Points go in batches (``--batch``), so the per-task overhead of Dask (about a millisecond)
stays small beside the runs, and at most ``--window`` batches are in flight, so memory stays
flat in the number of points (but for the table itself: for 1e7 points and more, use
``elbow sweep --shard K/N`` on each machine and ``elbow sweep merge``).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import elbow


def run_sweep(plan: elbow.SweepPlan | str | os.PathLike, client, batch: int = 8,
              window: int = 64) -> list[str]:
    """Run every point of ``plan`` (a ``SweepPlan`` or a spec file) on the Dask ``client``
    and return the CSV's lines (no newlines): the header, then one row per point in index
    order, as ``elbow sweep`` writes them. A point whose scenario does not build, or that
    ``elbow.simulate`` refuses, gets the command's ``invalid`` row and its reason."""
    from dask.distributed import as_completed

    if not isinstance(plan, elbow.SweepPlan):
        plan = elbow.SweepPlan.from_file(plan)
    if batch < 1 or window < 1:
        raise ValueError(f"batch = {batch}, window = {window}: both must be at least 1")
    outcomes: list = [None] * len(plan)

    def batches() -> Iterator[tuple[list[int], list[str]]]:
        idx: list[int] = []
        texts: list[str] = []
        for i in range(len(plan)):
            try:
                texts.append(plan.point(i))
                idx.append(i)
            except ValueError as e:  # an invalid point: its row needs no run
                outcomes[i] = e
            if len(idx) == batch:
                yield idx, texts
                idx, texts = [], []
        if idx:
            yield idx, texts

    todo = batches()
    running = as_completed()
    which = {}

    def submit() -> None:
        for idx, texts in todo:
            fut = client.submit(elbow.run_sweep_points, texts, pure=False)
            which[fut.key] = idx
            running.add(fut)
            return

    for _ in range(window):
        submit()
    for fut in running:
        for i, outcome in zip(which.pop(fut.key), fut.result()):
            outcomes[i] = outcome
        fut.release()
        submit()
    return [plan.header] + [plan.row(i, outcomes[i]) for i in range(len(plan))]


def write_csv(lines: list[str], out: Path) -> None:
    """Write the lines to ``out`` atomically: a temporary file next to it, renamed over it
    once complete, so a reader never sees half a table."""
    out = Path(out)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent or ".")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write("".join(line + "\n" for line in lines))
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, out)
    except BaseException:
        os.unlink(tmp)
        raise


def local_cluster(workers: int = 2, threads_per_worker: int = 1, processes: bool = True):
    """A ``LocalCluster`` on this machine: ``workers`` processes (or threads, with
    ``processes=False``) of ``threads_per_worker`` threads, listening on the loopback only."""
    from dask.distributed import LocalCluster

    return LocalCluster(n_workers=workers, threads_per_worker=threads_per_worker,
                        processes=processes, host="127.0.0.1", dashboard_address=None)


def slurm_cluster(jobs: int = 0, cores: int = 4, memory: str = "4GB", walltime: str = "01:00:00",
                  queue: str | None = None, account: str | None = None, **kwargs):
    """A ``dask_jobqueue.SLURMCluster``: each Slurm job (``sbatch``) starts one worker process
    of ``cores`` threads with ``memory`` for at most ``walltime`` (``HH:MM:SS``), in
    partition ``queue`` charged to ``account``; ``jobs`` of them are asked for at once (more
    with ``cluster.scale(jobs=N)`` or ``cluster.adapt(...)``). ``kwargs`` go to
    ``SLURMCluster`` (e.g. ``job_extra_directives=["--constraint=skylake"]``). The scheduler
    runs here; the jobs' nodes must reach it and have ``elbow`` installed."""
    from dask_jobqueue import SLURMCluster

    cluster = SLURMCluster(cores=cores, processes=1, memory=memory, walltime=walltime,
                           queue=queue, account=account, job_name="elbow-sweep", **kwargs)
    if jobs:
        cluster.scale(jobs=jobs)
    return cluster


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("spec", type=Path, help="sweep spec (TOML, the `elbow sweep` format)")
    p.add_argument("--out", type=Path, help="output CSV (default: print it)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running scheduler, tcp://HOST:PORT")
    where.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes")
    where.add_argument("--slurm", action="store_true", help="start a SLURMCluster")
    p.add_argument("--jobs", type=int, default=4, help="with --slurm: Slurm jobs (workers)")
    p.add_argument("--cores", type=int, default=4, help="with --slurm: threads per job")
    p.add_argument("--memory", default="4GB", help="with --slurm: memory per job")
    p.add_argument("--walltime", default="01:00:00", help="with --slurm: HH:MM:SS per job")
    p.add_argument("--queue", help="with --slurm: partition")
    p.add_argument("--account", help="with --slurm: account")
    p.add_argument("--batch", type=int, default=8, help="points per task")
    p.add_argument("--window", type=int, default=64, help="tasks in flight at most")
    a = p.parse_args(argv)

    from dask.distributed import Client

    try:
        plan = elbow.SweepPlan.from_file(a.spec)
    except (ValueError, OSError) as e:
        print(f"dask_sweep: {e}", file=sys.stderr)
        return 2
    cluster = None
    if a.scheduler:
        client = Client(a.scheduler)
    else:
        cluster = (slurm_cluster(a.jobs, a.cores, a.memory, a.walltime, a.queue, a.account)
                   if a.slurm else local_cluster(a.workers))
        client = Client(cluster)
    try:
        lines = run_sweep(plan, client, batch=a.batch, window=a.window)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    if a.out:
        write_csv(lines, a.out)
        invalid = sum(1 for line in lines[1:] if ",invalid," in line)
        print(f"{len(lines) - 1} runs ({invalid} invalid) -> {a.out}", file=sys.stderr)
    else:
        sys.stdout.write("".join(line + "\n" for line in lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
