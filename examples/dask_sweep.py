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

``--out`` is written as ``elbow sweep --out`` writes it (the command's own writer,
``elbow._elbow.OutputFile``): a regular file is replaced only once the new table is complete
(a temporary beside it, renamed; mode 0666 less the umask), a symlink is written through to
its target, a device or FIFO is written in place, and the file is locked while the sweep
runs, so a second writer (this example or ``elbow sweep``) is refused at once. The path is
checked before the cluster starts. Ctrl-C keeps every finished row (in index order) in
``--out`` and exits with 130; ``elbow sweep SPEC --out FILE --resume`` then runs only the
missing points. Exit status: 0 done, 2 bad input, 1 an I/O or connection error, 130
interrupted.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
from collections.abc import Iterator
from pathlib import Path

import elbow


def run_sweep(plan: elbow.SweepPlan | str | os.PathLike, client, batch: int = 8,
              window: int = 64) -> list[str]:
    """Run every point of ``plan`` (a ``SweepPlan`` or a spec file) on the Dask ``client``
    and return the CSV's lines (no newlines): the header, then one row per point in index
    order, as ``elbow sweep`` writes them. A point whose scenario does not build, or that
    ``elbow.simulate`` refuses, gets the command's ``invalid`` row and its reason."""
    if not isinstance(plan, elbow.SweepPlan):
        plan = elbow.SweepPlan.from_file(plan)
    outcomes: dict[int, object] = {}
    run_points(plan, client, outcomes, batch=batch, window=window)
    return table(plan, outcomes)


def table(plan: elbow.SweepPlan, outcomes: dict) -> list[str]:
    """The CSV's lines of the points in ``outcomes`` (index → outcome): the header, then
    their rows in index order (all of them after a whole run; those finished, after an
    interruption: ``elbow sweep --resume`` runs the others)."""
    return [plan.header] + [plan.row(i, outcomes[i]) for i in sorted(outcomes)]


def run_points(plan: elbow.SweepPlan, client, outcomes: dict, batch: int = 8,
               window: int = 64) -> None:
    """Run the points of ``plan`` on ``client``, putting each point's outcome (its cells, or
    the exception that makes its ``invalid`` row) in ``outcomes[index]`` as it finishes, so
    that what is there when an exception (KeyboardInterrupt) stops this is kept."""
    from dask.distributed import as_completed

    if batch < 1 or window < 1:
        raise ValueError(f"batch = {batch}, window = {window}: both must be at least 1")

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


def write_csv(lines: list[str], out: Path | elbow._elbow.OutputFile) -> None:
    """Write the lines to ``out`` (a path, or an ``OutputFile`` claimed earlier) as
    ``elbow sweep --out`` writes its CSV: whole or not at all for a regular file, through a
    symlink, in place for a device or FIFO (see the module's documentation)."""
    text = "".join(line + "\n" for line in lines)
    if isinstance(out, elbow._elbow.OutputFile):
        out.write(text)
    else:
        with elbow._elbow.OutputFile(out) as f:
            f.write(text)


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


def positive(text: str) -> int:
    """An argparse type: an integer of at least 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"{n}: must be at least 1")
    return n


ADDRESS = re.compile(r"^(?:(tcp|tls|ws|wss|ucx)://)?(\[[0-9a-fA-F:]+\]|[A-Za-z0-9.-]+):(\d{1,5})$")


def scheduler_address(text: str) -> str:
    """An argparse type: a scheduler's address, ``[tcp://]HOST:PORT``."""
    m = ADDRESS.match(text)
    if not m or not 0 < int(m.group(3)) < 65536:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a scheduler address; give tcp://HOST:PORT")
    return text


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (``dask_sweep: MESSAGE (see --help)``), exit 2."""

    def error(self, message: str):
        self.exit(2, f"dask_sweep: {message} (see --help)\n")


def say(message: str) -> None:
    print(f"dask_sweep: {message}", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__.split("\n\n")[0])
    p.add_argument("spec", type=Path, help="sweep spec (TOML, the `elbow sweep` format)")
    p.add_argument("--out", type=Path, help="output CSV (default: print it)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", type=scheduler_address,
                       help="address of a running scheduler, tcp://HOST:PORT")
    where.add_argument("--workers", type=positive, default=2, help="LocalCluster worker processes")
    where.add_argument("--slurm", action="store_true", help="start a SLURMCluster")
    p.add_argument("--jobs", type=positive, default=4, help="with --slurm: Slurm jobs (workers)")
    p.add_argument("--cores", type=positive, default=4, help="with --slurm: threads per job")
    p.add_argument("--memory", default="4GB", help="with --slurm: memory per job")
    p.add_argument("--walltime", default="01:00:00", help="with --slurm: HH:MM:SS per job")
    p.add_argument("--queue", help="with --slurm: partition")
    p.add_argument("--account", help="with --slurm: account")
    p.add_argument("--batch", type=positive, default=8, help="points per task")
    p.add_argument("--window", type=positive, default=64, help="tasks in flight at most")
    p.add_argument("--connect-timeout", type=positive, default=10,
                   help="seconds to wait for the scheduler or the cluster (default 10)")
    a = p.parse_args(argv)

    try:
        plan = elbow.SweepPlan.from_file(a.spec)
    except (ValueError, OSError) as e:
        say(str(e))
        return 2
    # The output is claimed (checked and locked) before any work, as `elbow sweep` does.
    out = None
    if a.out is not None:
        try:
            out = elbow._elbow.OutputFile(a.out)
        except (ValueError, OSError) as e:
            say(str(e))
            return 1
    outcomes: dict[int, object] = {}
    try:
        return _run(a, plan, out, outcomes)
    except KeyboardInterrupt:
        lines = table(plan, outcomes)
        where = a.out if out is not None else "standard output"
        try:
            if out is not None:
                write_csv(lines, out)
            else:
                sys.stdout.write("".join(line + "\n" for line in lines))
        except (ValueError, OSError) as e:
            say(f"interrupted, and the finished rows are lost: {e}")
            return 130
        resume = (f"; run `elbow sweep {a.spec} --out {a.out} --resume` to finish"
                  if out is not None else "")
        say(f"interrupted; kept the {len(lines) - 1} finished rows of {len(plan)} "
            f"in {where}{resume}")
        return 130
    finally:
        if out is not None:
            out.close()


def _run(a, plan: elbow.SweepPlan, out, outcomes: dict) -> int:
    from dask.distributed import Client

    cluster = None
    try:
        if a.scheduler:
            client = Client(a.scheduler, timeout=a.connect_timeout)
        else:
            # Workers that ignore SIGINT (inherited: Python keeps an ignored SIGINT ignored):
            # Ctrl-C is this process's to handle, and the workers are closed in order.
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                cluster = (slurm_cluster(a.jobs, a.cores, a.memory, a.walltime, a.queue,
                                         a.account) if a.slurm else local_cluster(a.workers))
            finally:
                signal.signal(signal.SIGINT, previous)
            client = Client(cluster, timeout=a.connect_timeout)
    except (OSError, TimeoutError) as e:
        if cluster is not None:
            cluster.close()
        what = f"the scheduler at {a.scheduler}" if a.scheduler else "the cluster"
        said = str(e).splitlines()[0] if str(e) else f"no answer in {a.connect_timeout} s"
        say(f"cannot connect to {what}: {said}")
        return 1
    try:
        say(f"running {len(plan)} points")
        run_points(plan, client, outcomes, batch=a.batch, window=a.window)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    lines = table(plan, outcomes)
    if out is not None:
        try:
            write_csv(lines, out)
        except (ValueError, OSError) as e:
            say(str(e))
            return 1
        invalid = sum(1 for line in lines[1:] if ",invalid," in line)
        print(f"{len(lines) - 1} runs ({invalid} invalid) -> {a.out}", file=sys.stderr)
    else:
        sys.stdout.write("".join(line + "\n" for line in lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
