"""examples/dask_sweep.py as a command: its --out is written as `elbow sweep --out` writes
(symlinks through, devices and FIFOs in place, the command's file mode, a lock), bad
arguments and outputs are refused before any work with one line and exit 2 or 1, and Ctrl-C
keeps the finished rows in a file that `elbow sweep --resume` finishes.

The oracle is the `elbow` binary: its own output's mode, its `--resume`, and its table.
"""

from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import elbow

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "dask_sweep.py"
pytest.importorskip("dask.distributed")

from test_dask_sweep import check_same, cli_csv, dask_sweep  # noqa: E402

SWING = (ROOT / "scenarios" / "passive-swing.toml").read_text()


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> Path:
    """12 short points."""
    d = tmp_path_factory.mktemp("small")
    (d / "swing.toml").write_text(SWING.replace("duration = 10.0", "duration = 0.2"))
    (d / "spec.toml").write_text('scenario = "swing.toml"\n[[vary]]\nkey = "initial.q[0]"\n'
                                 "range = [-3.0, 3.0]\nsteps = 12\n")
    return d / "spec.toml"


def example(*args: str, timeout: float = 180) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(EXAMPLE), *args], capture_output=True,
                          text=True, timeout=timeout)


def one_line(r: subprocess.CompletedProcess) -> str:
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("dask_sweep: ")
    return lines[0]


@pytest.mark.parametrize("args", [["--batch", "0"], ["--window", "0"], ["--workers", "0"],
                                  ["--workers", "-1"], ["--batch", "x"],
                                  ["--scheduler", "garbage"], ["--scheduler", "tcp://h:99999"]])
def test_bad_arguments_are_one_line_and_exit_2(small, args):
    r = example(str(small), *args, timeout=60)
    assert r.returncode == 2
    assert args[0] in one_line(r)


def test_an_unreachable_scheduler_is_one_line_and_exit_1(small):
    r = example(str(small), "--scheduler", "tcp://127.0.0.1:1", "--connect-timeout", "1",
                timeout=60)
    assert r.returncode == 1
    assert "cannot connect to the scheduler at tcp://127.0.0.1:1" in one_line(r)


@pytest.mark.parametrize("where", ["missing/x.csv", "."])
def test_an_unwritable_out_is_refused_before_the_cluster(small, tmp_path, where):
    out = tmp_path / where
    r = example(str(small), "--out", str(out), timeout=60)
    assert r.returncode == 1
    said = one_line(r)  # nothing ran: no "running N points" line
    assert said.startswith(f"dask_sweep: cannot write {out}")
    assert "does not exist" in said or "directory" in said


def test_out_is_written_as_the_cli_writes(small, tmp_path, cli_path):
    lines = ["a,b", "1,2"]
    # A symlink is written through: the link stays, its target gets the table.
    target, link = tmp_path / "target.csv", tmp_path / "link.csv"
    target.write_text("old\n")
    link.symlink_to(target)
    dask_sweep.write_csv(lines, link)
    assert link.is_symlink() and target.read_text() == "a,b\n1,2\n"
    # A new file gets the mode of the command's own output (0666 less the umask).
    cli_csv(cli_path, small, tmp_path / "cli.csv")
    dask_sweep.write_csv(lines, tmp_path / "new.csv")
    assert (stat.S_IMODE((tmp_path / "new.csv").stat().st_mode)
            == stat.S_IMODE((tmp_path / "cli.csv").stat().st_mode))
    # A FIFO is written in place, not replaced by a file.
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    got: list[str] = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()))
    reader.start()
    dask_sweep.write_csv(lines, fifo)
    reader.join(30)
    assert got == ["a,b\n1,2\n"] and stat.S_ISFIFO(fifo.lstat().st_mode)
    # /dev/null, a device, stays one.
    dask_sweep.write_csv(lines, Path("/dev/null"))
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)
    # While claimed, a second writer (here, the command) is refused.
    with elbow._elbow.OutputFile(tmp_path / "held.csv"):
        r = subprocess.run([str(cli_path), "sweep", str(small), "--out",
                            str(tmp_path / "held.csv"), "--quiet"], capture_output=True,
                           text=True, timeout=60)
        assert r.returncode == 1 and "in use" in r.stderr
        with pytest.raises(OSError, match="in use"):
            elbow._elbow.OutputFile(tmp_path / "held.csv")
    assert not [p for p in tmp_path.iterdir() if ".tmp" in p.name]


def test_a_full_device_is_an_error_and_stays_a_device(small):
    """`--out /dev/full`: written in place (never renamed over: the writer renames only
    regular files, as the symlink and FIFO cases above show), so the write fails: exit 1."""
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full")
    before = os.stat("/dev/full")
    assert stat.S_ISCHR(before.st_mode)
    r = example(str(small), "--out", "/dev/full", "--workers", "1")
    assert r.returncode == 1, r.stderr
    assert "cannot write /dev/full" in r.stderr and "Traceback" not in r.stderr
    after = os.stat("/dev/full")
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev


def test_ctrl_c_keeps_the_finished_rows_and_elbow_sweep_resumes_them(tmp_path, cli_path):
    # 300 points of about 30 ms each on one worker: about 10 s, interrupted after 1.5 s.
    (tmp_path / "swing.toml").write_text(SWING.replace("duration = 10.0", "duration = 200.0"))
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "swing.toml"\n[[vary]]\nkey = "initial.q[0]"\n'
                    "range = [-3.0, 3.0]\nsteps = 300\n")
    out = tmp_path / "dask.csv"
    p = subprocess.Popen([sys.executable, str(EXAMPLE), str(spec), "--out", str(out),
                          "--workers", "1", "--batch", "1", "--window", "4"],
                         stderr=subprocess.PIPE, text=True)
    try:
        assert p.stderr.readline().startswith("dask_sweep: running 300 points")
        threading.Event().wait(1.5)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=120)
    finally:
        p.kill()
    assert p.returncode == 130, err
    assert "Traceback" not in err
    said = [line for line in err.splitlines() if line.startswith("dask_sweep: interrupted")]
    assert len(said) == 1 and "--resume" in said[0]
    kept = out.read_text().splitlines()
    assert f"kept the {len(kept) - 1} finished rows of 300" in said[0]
    assert 0 < len(kept) - 1 < 300
    indices = [int(line.split(",")[0]) for line in kept[1:]]
    assert indices == sorted(set(indices))
    # The command finishes it, running only the missing points: the whole table.
    r = subprocess.run([str(cli_path), "sweep", str(spec), "--out", str(out), "--resume",
                        "--quiet", "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    import json
    assert json.loads(r.stdout)["ran"] == 300 - (len(kept) - 1)
    whole = out.read_text()[:-1].split("\n")
    check_same(cli_csv(cli_path, spec, tmp_path / "cli.csv"), whole)
    # The kept rows are still there, as the example wrote them.
    assert set(kept[1:]) <= set(whole)
