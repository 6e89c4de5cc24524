"""examples/dask_sweep.py on a 2-worker LocalCluster against `elbow sweep`'s own CSV.

The oracle is the `elbow` binary: for each spec, every header cell and every row cell but
`run_time_s` (each run's wall time) must be the command's text, in the command's order.

The cluster runs worker processes (processes=True), as a real cluster does: point texts go
out and cells come back pickled, and the workers run in another folder than the spec's, so
a point that still depended on a relative path or on this process would fail here.
"""

from __future__ import annotations

import importlib.util
import subprocess
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import elbow

ROOT = Path(__file__).resolve().parents[3]
pytest.importorskip("dask.distributed")


def _load_example():
    spec = importlib.util.spec_from_file_location("dask_sweep", ROOT / "examples" / "dask_sweep.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


dask_sweep = _load_example()

ARM = """gravity = 9.81
[link1]
mass = 1.2
length = 0.9
[link2]
mass = 0.8
length = 1.1
"""

# A damped spring whose arm is a file next to it (a relative path the points must not keep).
SPRING = """name = "spring"
duration = 0.4
dt = 1e-3
integrator = "rk4"
arm = "arm.toml"
[initial]
tip = [0.9, 0.8]
[controller]
kind = "stiffness"
x0 = [1.2, 0.3]
stiffness = 100.0
damping = 20.0
gravity_compensation = true
"""

# 16 points: completed runs, diverged runs (dt = 0.05), points the simulator refuses at the
# start (a target at 1e200 m: non-finite torques), points whose scenario does not build (no
# integrator "leapfrog"); string values (quoted cells), an array index and a range.
GRID = """scenario = "spring.toml"
[[vary]]
key = "integrator"
values = ["rk4", "leapfrog"]
[[vary]]
key = "controller.x0[0]"
values = [1.2, 1e200]
[[vary]]
key = "controller.stiffness"
range = [50.0, 20000.0]
steps = 2
[[vary]]
key = "dt"
values = [1e-3, 0.05]
"""

SWING = """name = "swing"
duration = 0.5
dt = 1e-3
integrator = "rk4"
[initial]
q = [0.5, 0.5]
[controller]
kind = "none"
"""

RANDOM = """scenario = "swing.toml"
mode = "random"
samples = 24
seed = 11
[[vary]]
key = "initial.q[0]"
range = [-3.14159, 3.14159]
[[vary]]
key = "arm.link2.mass"
range = [0.5, 2.0]
"""


@pytest.fixture(scope="module")
def specs(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("specs")
    for name, text in [("arm.toml", ARM), ("spring.toml", SPRING), ("grid.toml", GRID),
                       ("swing.toml", SWING), ("random.toml", RANDOM)]:
        (d / name).write_text(text)
    return d


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    """Two worker processes of one thread each, on the loopback only, in their own folder."""
    from dask.distributed import Client

    cluster = dask_sweep.local_cluster(workers=2, threads_per_worker=1, processes=True)
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def split_cells(line: str) -> list[str]:
    """A CSV line's cells as written (quotes kept), commas inside quotes not splitting."""
    cells, start, quoted = [], 0, False
    for i, ch in enumerate(line):
        if ch == '"':
            quoted = not quoted
        elif ch == "," and not quoted:
            cells.append(line[start:i])
            start = i + 1
    cells.append(line[start:])
    return cells


def differences(expected: list[str], got: list[str]) -> list[tuple[int, str, str, str]]:
    """`(line, column, expected, got)` for every cell that differs, `run_time_s` aside; a
    missing or extra line, or a line of another width, is a difference too."""
    if not expected or not got:
        return [(0, "", "\n".join(expected), "\n".join(got))]
    header = split_cells(expected[0])
    skip = header.index("run_time_s")
    out = []
    for n in range(max(len(expected), len(got))):
        e = split_cells(expected[n]) if n < len(expected) else []
        g = split_cells(got[n]) if n < len(got) else []
        if len(e) != len(g):
            out.append((n, "<width>", expected[n] if e else "", got[n] if g else ""))
            continue
        for j, (a, b) in enumerate(zip(e, g)):
            if a != b and not (n > 0 and j == skip):
                out.append((n, header[j], a, b))
    return out


def cli_csv(cli_path: Path, spec: Path, out: Path, *global_args: str) -> list[str]:
    r = subprocess.run([str(cli_path), *global_args, "sweep", str(spec), "--out", str(out),
                        "--quiet", "--threads", "2"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    assert text.endswith("\n")
    return text[:-1].split("\n")


def check_same(cli_lines: list[str], got: list[str]) -> None:
    diff = differences(cli_lines, got)
    assert not diff, f"{len(diff)} cells differ from elbow sweep's, the first: {diff[:5]}"
    # The timing column is the only one let through; it is still a time in seconds.
    j = split_cells(cli_lines[0]).index("run_time_s")
    for line in got[1:]:
        cells = split_cells(line)
        if cells[split_cells(cli_lines[0]).index("status")] != "invalid":
            assert float(cells[j]) >= 0.0


@pytest.mark.parametrize("name", ["grid.toml", "random.toml"])
def test_dask_sweep_equals_the_cli(name, specs, client, cli_path, tmp_path):
    spec = specs / name
    expected = cli_csv(cli_path, spec, tmp_path / "cli.csv")
    got = dask_sweep.run_sweep(spec, client, batch=3, window=4)
    check_same(expected, got)
    # The CSV the example writes is that table, byte for byte but the timings.
    out = tmp_path / "dask.csv"
    dask_sweep.write_csv(got, out)
    check_same(expected, out.read_text()[:-1].split("\n"))
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    if name == "grid.toml":
        status = split_cells(expected[0]).index("status")
        seen = {split_cells(line)[status] for line in expected[1:]}
        assert seen == {"completed", "diverged", "invalid"}
        reasons = " ".join(expected)
        assert "at t = 0 the torques or the energy are not finite" in reasons  # the start
        assert 'integrator = ""leapfrog""' in reasons  # the scenario


def test_dask_sweep_with_an_arm_override(specs, client, cli_path, tmp_path):
    """`SweepPlan.from_file(arm=...)` is `elbow --arm ... sweep`."""
    expected = cli_csv(cli_path, specs / "grid.toml", tmp_path / "cli.csv", "--arm", "spong")
    plan = elbow.SweepPlan.from_file(specs / "grid.toml", arm=elbow.Arm.preset("spong"))
    check_same(expected, dask_sweep.run_sweep(plan, client))


def test_the_comparison_sees_a_single_cell(specs, cli_path, tmp_path):
    """The check above would fail on one changed cell, one quote, one missing row."""
    expected = cli_csv(cli_path, specs / "grid.toml", tmp_path / "cli.csv")
    assert differences(expected, expected) == []
    for n, j, new in [(1, 7, "0.40000000000000002"), (5, 6, '"x"'), (9, 1, '"rk4"')]:
        cells = split_cells(expected[n])
        cells[j] = new
        changed = expected[:n] + [",".join(cells)] + expected[n + 1:]
        assert len(differences(expected, changed)) == 1
    assert differences(expected, expected[:-1])
    assert differences(expected, expected[:1] + expected[2:] + expected[1:2])


def test_the_plan_api(specs):
    plan = elbow.SweepPlan.from_file(specs / "grid.toml")
    assert len(plan) == 16
    assert plan.keys == ["integrator", "controller.x0[0]", "controller.stiffness", "dt"]
    assert plan.columns[:5] == ["index"] + plan.keys
    assert plan.header == ",".join(plan.columns)
    # A string value is its TOML text in a CSV quote, as the command writes it.
    assert plan.value_cells(3) == ['"""rk4"""', "1.2", "20000", "0.05"]
    text = plan.point(0)
    assert "arm.toml" not in text and "[arm.link2]" in text  # the arm file, inline
    assert "mass = 1.2" in text and "length = 1.1" in text
    with pytest.raises(ValueError, match=r"^point 8 \(integrator = \"leapfrog\""):
        plan.point(8)
    with pytest.raises(ValueError, match="not finite"):
        elbow.simulate(plan.point(4))
    with pytest.raises(IndexError):
        plan.point(16)
    with pytest.raises(IndexError):
        plan.point(-1)
    # An exception stands for an invalid point only.
    with pytest.raises(ValueError, match="point 0 can run"):
        plan.row(0, ValueError("worker lost"))
    with pytest.raises(TypeError):
        plan.row(0, "completed")
    with pytest.raises(ValueError, match="cells"):
        plan.row(0, ["completed"])
    with pytest.raises(ValueError, match=r"grid\.toml:2:1"):
        elbow.SweepPlan.from_toml("scenario = 'spring.toml'\nbogus = 1\n", base_dir=specs,
                                  name=str(specs / "grid.toml"))
    with pytest.raises(ValueError, match="cannot read .*missing.toml: No such file"):
        elbow.SweepPlan.from_file(specs / "missing.toml")


garbage = st.one_of(
    st.none(), st.booleans(), st.integers(-2**70, 2**70), st.floats(allow_nan=True),
    st.text(max_size=8), st.lists(st.text(max_size=30), max_size=25),
    st.builds(ValueError, st.text(max_size=5)), st.builds(KeyboardInterrupt),
)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tail=st.text(max_size=60), i=st.integers(-2**70, 2**70), outcome=garbage)
def test_no_panic_in_sweep_plans(specs, tail, i, outcome):
    """Garbage specs, indices and outcomes give ValueError/TypeError/IndexError/OverflowError,
    never a PanicException (a BaseException, which `except Exception` would not catch)."""
    for text in (tail, "scenario = 'spring.toml'\n[[vary]]\nkey = " + tail,
                 "scenario = 'spring.toml'\nmode = 'random'\nsamples = 3\n[[vary]]\n"
                 "key = 'dt'\nrange = [" + tail):
        try:
            plan = elbow.SweepPlan.from_toml(text, base_dir=specs)
        except ValueError:
            continue
        for call in (lambda: plan.point(i), lambda: plan.row(i, outcome),
                     lambda: plan.value_cells(i), lambda: plan.point(i % max(len(plan), 1)),
                     lambda: plan.row(i % max(len(plan), 1), outcome)):
            try:
                call()
            except (ValueError, TypeError, IndexError, OverflowError):
                pass
    plan = elbow.SweepPlan.from_file(specs / "grid.toml")
    try:
        plan.row(i % 16, outcome)
    except (ValueError, TypeError, IndexError, OverflowError):
        pass


def test_slurm_job_script_is_well_formed():
    """The job that `--slurm` would submit, without Slurm: its #SBATCH lines are the options."""
    pytest.importorskip("dask_jobqueue")
    cluster = dask_sweep.slurm_cluster(
        jobs=0, cores=3, memory="6GB", walltime="00:30:00", queue="short", account="arm-lab",
        scheduler_options={"host": "127.0.0.1", "dashboard_address": None},
    )
    try:
        script = cluster.job_script()
    finally:
        cluster.close()
    lines = script.splitlines()
    assert lines[0].startswith("#!")
    sbatch = [line for line in lines if line.startswith("#SBATCH")]
    for want in ["-J elbow-sweep", "-p short", "-A arm-lab", "-n 1", "--cpus-per-task=3",
                 "--mem=6G", "-t 00:30:00"]:
        assert f"#SBATCH {want}" in sbatch, (want, sbatch)
    worker = [line for line in lines if "distributed.cli.dask_worker" in line
              or "dask worker" in line or "dask-worker" in line]
    assert len(worker) == 1 and "tcp://127.0.0.1:" in worker[0], lines
    assert "--nthreads 3" in worker[0] and "--memory-limit" in worker[0], worker[0]
