"""Ctrl-C, sizes and files: `elbow.simulate` and friends stop on SIGINT with the partial run,
refuse what the `elbow` command refuses (with its messages), and keep sweep points flat in
memory.

The Ctrl-C tests run in a child process that signals itself (SIGINT goes to Python's main
thread there, as from a terminal); its timeout only guards against a hang: a run that ignored
the signal would take days.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import elbow

ROOT = Path(__file__).resolve().parents[3]
PASSIVE = ROOT / "scenarios" / "passive-swing.toml"


def long_scenario(duration: float, record_every: int | None = None) -> str:
    """The passive swing, `duration` s long (1e6 s: 1e9 steps, days of computing)."""
    text = PASSIVE.read_text()
    assert "duration = 10.0" in text
    text = text.replace("duration = 10.0", f"duration = {duration!r}")
    if record_every is not None:
        text += f"\n[output]\nrecord_every = {record_every}\n"
    return text


def interrupted_child(body: str, sig: str = "SIGINT") -> dict:
    """Run `body` (which sets `result`, a dict) in a child that gets signal `sig` 0.5 s after
    the start of its last line; the child's JSON line and its stderr."""
    code = f"""
import json, os, signal, sys, threading, time
import elbow
SCENARIO = {long_scenario(1e6, 10000)!r}
def later():
    time.sleep(0.5)
    os.kill(os.getpid(), signal.{sig})
threading.Thread(target=later, daemon=True).start()
{body}
print(json.dumps(result))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "PanicException" not in r.stderr and "panicked" not in r.stderr, r.stderr
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_ctrl_c_stops_simulate_with_the_partial_result():
    got = interrupted_child("""
try:
    elbow.simulate(SCENARIO)
    result = {"raised": None}
except KeyboardInterrupt as e:
    r = e.result
    result = {"raised": type(e).__name__, "status": r.status, "rows": len(r.t),
              "summary_rows": r.summary["rows"], "t_last": float(r.t[-1]),
              "t_final": r.summary["final"]["t"], "outcome": r.outcome,
              "cells": list(r.sweep_cells[:3]), "contiguous": bool(r.q1.flags["C_CONTIGUOUS"])}
""")
    assert got["raised"] == "KeyboardInterrupt"
    assert got["status"] == "interrupted" and got["cells"][0] == "interrupted"
    assert got["outcome"].startswith("interrupted at t = ")
    # Rows were kept, every one recorded: the last is the instant the run stopped, long
    # before the end (1e6 s).
    assert got["rows"] > 0 and got["rows"] == got["summary_rows"]
    assert got["t_last"] == got["t_final"] and 0 < got["t_last"] < 1e6
    assert got["contiguous"]


def test_ctrl_c_stops_run_sweep_points():
    got = interrupted_child("""
try:
    elbow.run_sweep_points([SCENARIO])
    result = {"raised": None}
except KeyboardInterrupt as e:
    result = {"raised": type(e).__name__, "status": e.result.status,
              "rows": e.result.summary["rows"], "kept": len(e.result.t)}
""")
    assert got == {"raised": "KeyboardInterrupt", "status": "interrupted",
                   "rows": got["rows"], "kept": 0}
    assert got["rows"] > 0


def test_ctrl_c_stops_simulation_run_until_and_it_goes_on():
    got = interrupted_child("""
sim = elbow.Simulation(SCENARIO)
try:
    sim.run_until(1e6)
    result = {"raised": None}
except KeyboardInterrupt:
    t = sim.time
    result = {"raised": "KeyboardInterrupt", "t": t, "outcome": sim.outcome,
              "step": sim.step(), "after": sim.time}
""")
    assert got["raised"] == "KeyboardInterrupt"
    assert 0 < got["t"] < 1e6 and got["outcome"] is None
    assert got["step"] is None and got["after"] > got["t"]  # still running, one step on


@pytest.mark.parametrize("sig, raised", [("SIGINT", "KeyboardInterrupt"), ("SIGTERM", "SystemExit")])
def test_a_signal_inside_a_python_controller_and_the_run_goes_on(sig, raised):
    """Ctrl-C (or a SIGTERM handler that calls sys.exit) while a Python controller runs: the
    exception is raised by run_until, the state up to there is kept (equal to an
    uninterrupted run's at that time), and the run goes on from there, as a Python loop
    would."""
    got = interrupted_child("""
signal.signal(signal.SIGTERM, lambda *a: sys.exit(3))
def pd(t, q, qd):
    return (-2.0 * q[0] - 0.5 * qd[0], -1.0 * q[1] - 0.2 * qd[1])
def same(a, b):
    return a.time == b.time and all(bool((x == y).all()) for x, y in zip(a.state, b.state))
sim = elbow.Simulation(SCENARIO, controller=pd)
try:
    sim.run_until(1e6)
    result = {"raised": None}
except BaseException as e:
    t = sim.time
    ref = elbow.Simulation(SCENARIO, controller=pd)
    ref.run_until(t)
    result = {"raised": type(e).__name__, "t": t, "outcome": sim.outcome, "same": same(sim, ref)}
    result["status"] = sim.run_until(t + 0.05)
    ref.run_until(t + 0.05)
    result["after"], result["same_after"] = sim.time, same(sim, ref)
""", sig)
    assert got["raised"] == raised
    assert 0 < got["t"] < 1e6 and got["outcome"] is None and got["same"]
    assert got["status"] is None and got["after"] > got["t"] and got["same_after"]


def test_an_interrupted_run_is_not_a_sweep_row():
    plan = elbow.SweepPlan.from_toml(
        f"scenario = {str(PASSIVE)!r}\n[[vary]]\nkey = 'dt'\nvalues = [1e-3]\n")
    cells = list(elbow.simulate(plan.point(0)).sweep_cells)
    plan.row(0, cells)
    cells[0] = "interrupted"
    with pytest.raises(ValueError, match="interrupted run has no row"):
        plan.row(0, cells)


def test_too_long_a_time_series_is_refused_as_the_cli_refuses_it(cli_path, tmp_path):
    text = long_scenario(1e6)
    p = tmp_path / "long.toml"
    p.write_text(text)
    r = subprocess.run([str(cli_path), "simulate", str(p), "--out", str(tmp_path / "o"),
                        "--no-plots", "--quiet"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "would hold 1000000002 rows" in r.stderr
    with pytest.raises(ValueError, match="would hold 1000000002 rows") as e:
        elbow.simulate(p)
    assert "record_every" in str(e.value) and "duration" in str(e.value)
    # The limit is on the rows kept: 1e8 rows are still too many, 1000 are not.
    with pytest.raises(ValueError, match="would hold 100000002 rows"):
        elbow.simulate(long_scenario(1e6, 10))
    plan = elbow.Simulation(long_scenario(1e6, 10**6))  # builds: nothing refused up front
    assert plan.time == 0.0


def test_sweep_points_keep_no_time_series():
    """`run_sweep_points` gives `simulate`'s cells (but the timing) without keeping the
    samples: a 4e6-step point (0.6 GB of samples and arrays if kept) stays at flat memory."""
    short = PASSIVE.read_text()
    want = elbow.simulate(short).sweep_cells
    [got] = elbow.run_sweep_points([short])
    assert got[:-1] == want[:-1]
    code = f"""
import resource, elbow
elbow.run_sweep_points([{PASSIVE.read_text()!r}])
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
[cells] = elbow.run_sweep_points([{long_scenario(4000.0)!r}])
assert cells[0] == "completed", cells
print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    grown_mb = float(r.stdout.strip())
    assert grown_mb < 50, f"a sweep point grew the process by {grown_mb:.0f} MB"


def cli_message(cli_path: Path, *args: str) -> str:
    r = subprocess.run([str(cli_path), *args], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith("elbow: ")
    return line[len("elbow: "):]


@pytest.mark.parametrize("what", ["/dev/zero", "folder", "missing.toml"])
def test_files_are_read_as_the_cli_reads_them(cli_path, tmp_path, what):
    """An endless device, a folder, a missing file: the command's one-line message, as a
    ValueError (for /dev/zero in a child under a timeout: unbounded, it would eat memory)."""
    path = {"/dev/zero": Path("/dev/zero"), "folder": tmp_path,
            "missing.toml": tmp_path / "missing.toml"}[what]
    if what == "/dev/zero" and not path.exists():
        pytest.skip("no /dev/zero")
    expected = {
        "simulate": cli_message(cli_path, "simulate", str(path), "--out", str(tmp_path / "o")),
        "SweepPlan.from_file": cli_message(cli_path, "sweep", str(path),
                                           "--out", str(tmp_path / "o.csv")),
        "Arm.from_file": cli_message(cli_path, "--arm", str(path), "info"),
    }
    if what == "missing.toml":  # `--arm NAME` may also be a preset: its own message there
        expected["Arm.from_file"] = expected["simulate"]
    code = f"""
import json, elbow
out = {{}}
for name, f in [("simulate", elbow.simulate), ("SweepPlan.from_file", elbow.SweepPlan.from_file),
                ("Arm.from_file", elbow.Arm.from_file)]:
    try:
        f({str(path)!r})
        out[name] = None
    except ValueError as e:
        out[name] = str(e)
print(json.dumps(out))
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == expected
    assert "cannot read" in expected["simulate"]


def test_sweep_rows_take_only_a_runs_cells():
    plan = elbow.SweepPlan.from_toml(
        f"scenario = {str(PASSIVE)!r}\n[[vary]]\nkey = 'dt'\nvalues = [1e-3, 2e-3]\n")
    res = elbow.simulate(plan.point(1))
    line = plan.row(1, res)
    assert line == plan.row(np.int64(1), list(res.sweep_cells))
    assert line.count(",") == len(plan.columns) - 1
    good = list(res.sweep_cells)
    for column, bad in [("status", "completed,x"), ("reason", "a,b"), ("reason", '"a\nb"'),
                        ("reason", '"a"b"'), ("t_final", "1,2"), ("q1", "\n"), ("q1", "x")]:
        cells = list(good)
        cells[plan.columns.index(column) - 1 - len(plan.keys)] = bad
        with pytest.raises(ValueError, match=f"sweep_cells: {column} = "):
            plan.row(1, cells)
    cells = list(good)
    cells[1] = '"said ""so"", twice"'  # a quoted reason with quotes and a comma is a run's
    assert plan.row(1, cells).count('"') == 6
    for huge in (2**63, 2**64, 2**200, -2**63 - 1):
        for call in (plan.point, plan.value_cells, lambda i: plan.row(i, res)):
            with pytest.raises(IndexError, match="the sweep has points 0 to 1"):
                call(huge)
    with pytest.raises(TypeError):
        plan.point(1.0)


def test_simulate_with_a_path_to_a_folder_or_device_is_not_toml(tmp_path):
    """Only a line that names nothing on disk is taken as TOML text or called missing."""
    with pytest.raises(ValueError, match="it is a directory"):
        elbow.simulate(os.fspath(tmp_path))
    with pytest.raises(ValueError, match="cannot read"):
        elbow.simulate(tmp_path / "nothing.toml")
