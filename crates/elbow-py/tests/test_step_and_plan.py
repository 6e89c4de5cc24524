"""`elbow.step`, `elbow.step_derivatives` and `elbow.plan`.

Oracles: the step against RK4 / Euler composed in NumPy from `elbow.forward_dynamics`, and the
semi-implicit step against its defining momentum equation; the Jacobians against central
differences of `elbow.step`; the plan against the `elbow plan` command's files and against its
own replay through `elbow.step`.
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import elbow

INTEGRATORS = ["rk4", "euler", "semi_implicit_euler"]

FRICTION_ARM = """gravity = 9.81
friction = [0.2, 0.1]
coulomb = [0.3, 0.15]
coulomb_speed = 0.5
rotor_inertia = [0.01, 0.02]
gear_ratio = [3.0, -2.0]
[link1]
mass = 1.3
length = 0.8
com = 0.3
inertia = 0.05
[link2]
mass = 0.9
length = 1.1
com = 0.6
inertia = 0.08
"""


def arms():
    return {
        "default": elbow.Arm.preset("default"),
        "dfki-acrobot": elbow.Arm.preset("dfki-acrobot"),
        "friction+rotors": elbow.Arm.from_toml(FRICTION_ARM),
    }


def random_rows(seed: int, n: int):
    rng = np.random.default_rng(seed)
    x = np.column_stack([rng.uniform(-3, 3, (n, 2)), rng.uniform(-4, 4, (n, 2))])
    u = rng.uniform(-3, 3, (n, 2))
    return x, u


def xdot(arm, x, u):
    return np.concatenate([x[..., 2:], elbow.forward_dynamics(arm, x[..., :2], x[..., 2:], u)], axis=-1)


@pytest.mark.parametrize("name", ["default", "dfki-acrobot", "friction+rotors"])
def test_explicit_steps_match_numpy_compositions(name):
    arm = arms()[name]
    x, u = random_rows(1, 50)
    dt = 0.01
    k1 = xdot(arm, x, u)
    k2 = xdot(arm, x + 0.5 * dt * k1, u)
    k3 = xdot(arm, x + 0.5 * dt * k2, u)
    k4 = xdot(arm, x + dt * k3, u)
    rk4 = x + dt / 6 * (k1 + 2 * (k2 + k3) + k4)
    np.testing.assert_allclose(elbow.step(arm, x, u, dt), rk4, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(elbow.step(arm, x, u, dt, integrator="euler"), x + dt * k1,
                               rtol=1e-13, atol=1e-13)
    # The adaptive method (rtol 1e-8) follows the same flow as 100 RK4 steps of dt / 100.
    fine = x
    for _ in range(100):
        fine = elbow.step(arm, fine, u, dt / 100)
    np.testing.assert_allclose(elbow.step(arm, x, u, dt, integrator="dopri45"), fine,
                               rtol=0, atol=1e-7)


def test_semi_implicit_step_solves_its_momentum_equation():
    # M(q) v = M(q) qd + dt (tau - b v - g(q) + dT/dq(q, v)),  q+ = q + dt v,
    # qd+ = M(q+)^-1 M(q) v; with viscous friction only, dT/dq by central differences of M.
    arm = elbow.Arm(link1={"mass": 1.2, "length": 0.9}, link2={"mass": 0.7, "length": 1.2},
                    friction=(0.3, 0.2))
    x, u = random_rows(2, 20)
    dt = 0.02
    xn = elbow.step(arm, x, u, dt, integrator="semi_implicit_euler")
    q, qd = x[:, :2], x[:, 2:]
    v = (xn[:, :2] - q) / dt
    m = elbow.mass_matrix(arm, q)
    h = 1e-6
    dm = (elbow.mass_matrix(arm, q + [0, h]) - elbow.mass_matrix(arm, q - [0, h])) / (2 * h)
    dtdq = np.column_stack([np.zeros(len(q)), 0.5 * np.einsum("ni,nij,nj->n", v, dm, v)])
    rhs = np.einsum("nij,nj->ni", m, qd) + dt * (u - np.array([0.3, 0.2]) * v
                                                 - elbow.gravity(arm, q) + dtdq)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", m, v), rhs, rtol=1e-8, atol=1e-10)
    p_next = np.einsum("nij,nj->ni", elbow.mass_matrix(arm, xn[:, :2]), xn[:, 2:])
    np.testing.assert_allclose(p_next, np.einsum("nij,nj->ni", m, v), rtol=1e-12, atol=1e-12)


def central_differences(arm, x, u, dt, integrator, h=1e-6):
    a = np.empty(x.shape[:-1] + (4, 4))
    b = np.empty(x.shape[:-1] + (4, 2))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        a[..., :, j] = (elbow.step(arm, x + e, u, dt, integrator)
                        - elbow.step(arm, x - e, u, dt, integrator)) / (2 * h)
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        b[..., :, j] = (elbow.step(arm, x, u + e, dt, integrator)
                        - elbow.step(arm, x, u - e, dt, integrator)) / (2 * h)
    return a, b


@pytest.mark.parametrize("integrator", INTEGRATORS)
@pytest.mark.parametrize("name", ["default", "dfki-acrobot", "friction+rotors"])
def test_step_derivatives_match_central_differences(name, integrator):
    arm = arms()[name]
    x, u = random_rows(3, 40)
    dt = 0.005 if name == "dfki-acrobot" else 0.01
    a, b = elbow.step_derivatives(arm, x, u, dt, integrator=integrator)
    fa, fb = central_differences(arm, x, u, dt, integrator)
    # Central differences' error: h² f''' ~ 1e-12 and rounding ε/h ~ 1e-10, relative.
    scale_a = np.maximum(1.0, np.abs(a).max(axis=(-1, -2), keepdims=True))
    scale_b = np.maximum(1e-3, np.abs(b).max(axis=(-1, -2), keepdims=True))
    assert np.all(np.abs(a - fa) <= 2e-7 * scale_a), np.abs(a - fa).max()
    assert np.all(np.abs(b - fb) <= 2e-7 * scale_b), np.abs(b - fb).max()


def test_step_derivatives_at_the_small_step_limit_are_the_linearisation():
    # dx+/dx = I + dt A + O(dt²), dx+/du = dt B + O(dt²) for every integrator.
    arm = arms()["default"]
    x, u = random_rows(4, 5)
    a_c, b_c = elbow.linearize(arm, x[:, :2], x[:, 2:], u)
    dt = 1e-7
    for integrator in INTEGRATORS:
        a, b = elbow.step_derivatives(arm, x, u, dt, integrator=integrator)
        np.testing.assert_allclose((a - np.eye(4)) / dt, a_c, rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(b / dt, b_c, rtol=1e-5, atol=1e-5)


def test_shapes_broadcast_and_layouts():
    arm = arms()["friction+rotors"]
    x, u = random_rows(5, 6)
    x = x.reshape(2, 3, 4)
    u1 = u[:3]  # (3, 2) broadcasts against (2, 3, 4)
    xs = elbow.step(arm, x, u1, 0.01)
    a, b = elbow.step_derivatives(arm, x, u1, 0.01)
    assert xs.shape == (2, 3, 4) and a.shape == (2, 3, 4, 4) and b.shape == (2, 3, 4, 2)
    for i in range(2):
        for j in range(3):
            np.testing.assert_array_equal(xs[i, j], elbow.step(arm, x[i, j], u1[j], 0.01))
            a1, b1 = elbow.step_derivatives(arm, x[i, j], u1[j], 0.01)
            assert a1.shape == (4, 4) and b1.shape == (4, 2)
            np.testing.assert_array_equal(a[i, j], a1)
            np.testing.assert_array_equal(b[i, j], b1)
    # A strided view and a Python list give the same values.
    big = np.zeros((2, 3, 8))
    big[..., ::2] = x
    np.testing.assert_array_equal(elbow.step(arm, big[..., ::2], u1, 0.01), xs)
    np.testing.assert_array_equal(elbow.step(arm, x[0, 0].tolist(), [float(v) for v in u1[0]], 0.01),
                                  xs[0, 0])


def test_large_batches_run_threaded_with_the_same_values():
    arm = arms()["dfki-acrobot"]
    n = elbow._elbow.PARALLEL_MIN + 17
    x, u = random_rows(6, n)
    a, b = elbow.step_derivatives(arm, x, u, 0.002)
    for i in [0, 4095, 4096, n - 1]:
        a1, b1 = elbow.step_derivatives(arm, x[i], u[i], 0.002)
        np.testing.assert_array_equal(a[i], a1)
        np.testing.assert_array_equal(b[i], b1)
    xs = elbow.step(arm, x, u, 0.002)
    np.testing.assert_array_equal(xs[n - 1], elbow.step(arm, x[n - 1], u[n - 1], 0.002))


def test_errors_name_what_to_change():
    arm = arms()["default"]
    x, u = random_rows(7, 4)
    with pytest.raises(ValueError, match=r"x must have shape \(\.\.\., 4\), got \(4, 2\)"):
        elbow.step(arm, u, u, 0.01)
    with pytest.raises(ValueError, match=r"u must have shape \(\.\.\., 2\), got \(4, 4\)"):
        elbow.step_derivatives(arm, x, x, 0.01)
    with pytest.raises(ValueError, match=r"shapes do not broadcast: x \(4, 4\), u \(3, 2\)"):
        elbow.step(arm, x, u[:3], 0.01)
    bad = x.copy()
    bad[2, 3] = np.nan
    with pytest.raises(ValueError, match=r"x \(qd1, qd2\) must be finite.*\(at index \(2,\)\)"):
        elbow.step_derivatives(arm, bad, u, 0.01)
    with pytest.raises(ValueError, match=r"integrator must be 'rk4'.*got 'rk5'"):
        elbow.step(arm, x, u, 0.01, integrator="rk5")
    with pytest.raises(ValueError, match="dopri45"):
        elbow.step_derivatives(arm, x, u, 0.01, integrator="dopri45")
    for dt in (0.0, -1.0, math.inf):
        with pytest.raises(ValueError, match="dt"):
            elbow.step(arm, x, u, dt)
        with pytest.raises(ValueError, match="dt"):
            elbow.step_derivatives(arm, x, u, dt)


PROBLEM = {
    "arm": "default",
    "dt": 0.02,
    "duration": 2.0,
    "integrator": "rk4",
    "start": {"q": [-math.pi / 2, 0.0], "qd": [0.0, 0.0]},
    "goal": {"q": [math.pi / 2, 0.0], "qd": [0.0, 0.0]},
    "cost": {"state": [1.0, 1.0, 0.1, 0.1], "torque": [0.01, 0.01],
             "final": [1000.0, 1000.0, 100.0, 100.0]},
}

PROBLEM_TOML = """arm = "default"
dt = 0.02
duration = 2.0
integrator = "rk4"
[start]
q = [-1.5707963267948966, 0.0]
qd = [0.0, 0.0]
[goal]
q = [1.5707963267948966, 0.0]
qd = [0.0, 0.0]
[cost]
state = [1.0, 1.0, 0.1, 0.1]
torque = [0.01, 0.01]
final = [1000.0, 1000.0, 100.0, 100.0]
"""


def test_plan_replays_through_step_and_matches_the_command(cli_path, tmp_path):
    p = elbow.plan(PROBLEM)
    assert p.converged, p.report["reason"]
    n = p.report["knots"]
    assert n == 100 and p.t.shape == (101,) and p.x.shape == (101, 4)
    assert p.u.shape == (100, 2) and p.gains.shape == (100, 2, 4)
    arm = elbow.Arm.preset("default")
    np.testing.assert_array_equal(elbow.step(arm, p.x[:-1], p.u, 0.02), p.x[1:])
    np.testing.assert_array_equal(p.x[0], [-math.pi / 2, 0, 0, 0])
    assert abs(math.remainder(p.x[-1, 0] - math.pi / 2, 2 * math.pi)) < 1e-2
    # The command on the same problem writes the same numbers (the solve is deterministic).
    (tmp_path / "p.toml").write_text(PROBLEM_TOML)
    import subprocess
    r = subprocess.run([str(cli_path), "plan", "p.toml", "--out", "out", "--json"], cwd=tmp_path,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    report = json.loads(r.stdout)
    assert set(report) == set(p.report)
    for key in ("cost", "iterations", "converged", "final_error", "reason", "knots"):
        assert report[key] == p.report[key], key
    with open(tmp_path / "out" / "trajectory.csv") as f:
        rows = [[float(v) for v in row] for row in list(csv.reader(f))[1:]]
    rows = np.array(rows)
    np.testing.assert_array_equal(rows[:, 0], p.t)
    np.testing.assert_array_equal(rows[:, 1:5], p.x)
    np.testing.assert_array_equal(rows[:-1, 5:7], p.u)
    np.testing.assert_array_equal(rows[:-1, 7:].reshape(100, 2, 4), p.gains)
    # The same problem as TOML text and as a path.
    for same in (PROBLEM_TOML, tmp_path / "p.toml", str(tmp_path / "p.toml")):
        q = elbow.plan(same)
        np.testing.assert_array_equal(q.u, p.u)
    # A warm start from the plan converges in fewer iterations.
    warm = elbow.plan(PROBLEM, init=p.u)
    assert warm.converged and warm.report["iterations"] < p.report["iterations"]


def test_plan_keeps_a_passive_joint_at_zero_and_the_limits():
    problem = dict(PROBLEM, arm="dfki-acrobot", dt=0.01, duration=3.0,
                   cost=dict(PROBLEM["cost"], torque=[0.1, 0.1]))
    p = elbow.plan(problem)
    arm = elbow.Arm.preset("dfki-acrobot")
    assert np.all(p.u[:, 0] == 0.0)
    assert np.all(np.abs(p.u[:, 1]) <= arm.torque_limit[1])
    assert np.all(p.gains[:, 0, :] == 0.0)
    np.testing.assert_array_equal(elbow.step(arm, p.x[:-1], p.u, 0.01), p.x[1:])


def test_plan_reports_problems_it_cannot_solve_and_bad_input():
    weak = dict(PROBLEM, arm={"torque_limit": [0.5, 0.5], "link1": {"mass": 1.0, "length": 1.0},
                              "link2": {"mass": 1.0, "length": 1.0}},
                solver={"max_iterations": 50})
    p = elbow.plan(weak)
    assert not p.converged
    assert p.report["reason"] and p.report["final_error"] > 0.01
    with pytest.raises(ValueError, match="horizon"):
        elbow.plan(dict(PROBLEM, horizon=3.0))
    with pytest.raises(ValueError, match="dt = -0.1"):
        elbow.plan(dict(PROBLEM, dt=-0.1))
    with pytest.raises(ValueError, match="integrator"):
        elbow.plan(dict(PROBLEM, integrator="dopri45"))
    with pytest.raises(ValueError, match="init must have shape"):
        elbow.plan(PROBLEM, init=np.zeros(3))
    with pytest.raises(ValueError, match="init row 1"):
        elbow.plan(PROBLEM, init=[[0, 0], [np.nan, 0]])
    with pytest.raises(TypeError):
        elbow.plan(3)
    with pytest.raises(ValueError, match="cannot read no/such/problem.toml"):
        elbow.plan("no/such/problem.toml")


def test_step_inputs_go_through_the_checked_conversion():
    """step, step_derivatives and plan's init take real numbers only, as the other NumPy
    functions do (strings and complex numbers were converted silently), and a broadcast
    whose size overflows is a ValueError, not an abort."""
    arm = elbow.Arm()
    for bad in (np.array(["1", "2", "3", "4"]), np.zeros(4, dtype=complex)):
        with pytest.raises(TypeError):
            elbow.step(arm, bad, [0.0, 0.0], 0.01)
        with pytest.raises(TypeError):
            elbow.step_derivatives(arm, [0.0] * 4, bad[:2], 0.01)
    huge = np.broadcast_to(np.zeros(4), (2**20, 2**20, 4))
    with pytest.raises((ValueError, MemoryError)):
        elbow.step(arm, huge, [0.0, 0.0], 0.01)
