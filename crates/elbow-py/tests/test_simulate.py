"""`elbow.simulate` and `elbow.Simulation` against `elbow simulate` and physics."""

from __future__ import annotations

import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

import elbow

ROOT = Path(__file__).resolve().parents[3]

SCENARIOS = ["spring-damped", "passive-swing", "wall-push"]


@pytest.mark.parametrize("name", SCENARIOS)
def test_simulate_equals_the_cli(cli_path, tmp_path, name):
    path = ROOT / "scenarios" / f"{name}.toml"
    r = subprocess.run([str(cli_path), "simulate", str(path), "--out", str(tmp_path),
                        "--no-plots", "--quiet"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    csv = np.genfromtxt(tmp_path / "timeseries.csv", delimiter=",", names=True)
    res = elbow.simulate(path)
    assert res.status == "completed"
    assert list(res.columns) == list(csv.dtype.names[:14])
    for col in res.columns:
        np.testing.assert_array_equal(res.columns[col], csv[col], err_msg=col)
    assert res.summary["rows"] == len(csv)
    assert res.q1.flags["C_CONTIGUOUS"] and res.q1.base is not None  # a view of one block
    # The same scenario as TOML text, and as a dict, gives the same run.
    text = path.read_text()
    np.testing.assert_array_equal(elbow.simulate(text).data, res.data)
    np.testing.assert_array_equal(elbow.simulate(tomllib.loads(text)).data, res.data)


def test_simulate_errors_are_the_clis(cli_path, tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('duration = 1.0\ndt = 1e-3\n[controller]\nkind = "pid"\n')
    r = subprocess.run([str(cli_path), "simulate", str(p), "--out", str(tmp_path / "o"),
                        "--no-plots", "--quiet"], capture_output=True, text=True)
    assert r.returncode != 0
    with pytest.raises(ValueError) as e:
        elbow.simulate(p)
    assert "elbow: " + str(e.value) == r.stderr.strip().splitlines()[-1]
    with pytest.raises(ValueError, match="cannot read missing.toml: No such file"):
        elbow.simulate("missing.toml")
    with pytest.raises(TypeError):
        elbow.simulate(3.5)


def test_python_controller_of_zero_equals_passive():
    path = ROOT / "scenarios" / "passive-swing.toml"
    a, b = elbow.Simulation(path), elbow.Simulation(path, controller=lambda t, q, qd: (0.0, 0.0))
    assert a.run_until(0.7) is None and b.run_until(0.7) is None
    for x, y in zip(a.state, b.state):
        np.testing.assert_array_equal(x, y)
    assert a.run_until(1e9) == "completed" and a.outcome[0] == "completed"


def test_tip_force_balances_gravity_by_statics():
    """A passive arm at rest stays at rest when the force on its tip is F = J^-T g(q)."""
    path = ROOT / "scenarios" / "passive-swing.toml"
    sim = elbow.Simulation(path)
    arm = sim.arm
    q = np.array([0.3, 0.9])
    sim.set_state(q, (0.0, 0.0))
    f = np.linalg.solve(elbow.jacobian(arm, q).T, elbow.gravity(arm, q))
    sim.apply_tip_force(tuple(f))
    sim.run_until(0.5)
    qs, qds = sim.state
    np.testing.assert_allclose(qs, q, atol=1e-9)
    np.testing.assert_allclose(qds, 0.0, atol=1e-9)
    sim.apply_tip_force((0.0, 0.0))  # released: it falls
    sim.run_until(1.0)
    assert np.abs(sim.state[0] - q).max() > 1e-2


def test_python_controller_failure_is_an_outcome():
    path = ROOT / "scenarios" / "passive-swing.toml"

    def ctl(t, q, qd):
        if t > 0.1:
            raise RuntimeError("boom")
        return (0.0, 0.0)

    sim = elbow.Simulation(path, controller=ctl)
    assert sim.run_until(1.0) == "controller_failed"
    assert "boom" in sim.outcome[1]
    with pytest.raises(ValueError, match="controller failed"):
        elbow.Simulation(path, controller=lambda t, q, qd: 1 / 0)
    with pytest.raises(ValueError, match="non-finite"):
        elbow.Simulation(path, controller=lambda t, q, qd: (np.nan, 0.0))


def test_balance_times_equal_the_clis(cli_path, tmp_path):
    """The swing-up's time to reach and hold upright, from Python and from summary.json."""
    import json

    path = ROOT / "scenarios" / "acrobot-swingup.toml"
    r = subprocess.run([str(cli_path), "simulate", str(path), "--out", str(tmp_path),
                        "--no-plots", "--quiet", "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    cli = json.loads(r.stdout)["balance"]
    py = elbow.simulate(path).summary["balance"]
    assert py["held_from"] is not None
    assert (py["reached_at"], py["held_from"]) == (cli["reached_at"], cli["held_from"])
    assert list(py["target"]) == cli["target"]
    assert elbow.simulate(ROOT / "scenarios" / "passive-swing.toml").summary["balance"] is None
