"""validation/derive_optimal.py's checks of docs/derivation.md §13 run as a test; the Rust
closed forms (through `elbow.step_derivatives`) against its 40-digit chain rule; and signs
that the checks can fail."""
import pathlib
import random
import sys

import mpmath
import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import derive  # noqa: E402
import derive_optimal as do  # noqa: E402

elbow = pytest.importorskip("elbow")


def test_section_13_is_checked_and_run_by_derive():
    done = do.run_checks()
    assert len(done) == 4 and all(s.startswith("§13 ") for s in done)
    assert any(s.startswith("§13 ") for s in derive.run_checks())


def elbow_arm(name):
    p = do.ARMS[name]
    return elbow.Arm(
        link1={"mass": p["m1"], "length": p["l1"], "com": p["lc1"], "inertia": p["I1"]},
        link2={"mass": p["m2"], "length": p["l2"], "com": p["lc2"], "inertia": p["I2"]},
        gravity=p["g"], friction=(p.get("b1", 0.0), p.get("b2", 0.0)),
        coulomb=(p.get("cf1", 0.0), p.get("cf2", 0.0)), coulomb_speed=p.get("v_c", 0.01))


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
@pytest.mark.parametrize("name", sorted(do.ARMS))
def test_rust_step_jacobians_equal_the_chain_rule_to_1e_12(name, integrator):
    arm = elbow_arm(name)
    rng = random.Random(3)
    for _ in range(4):
        x = [rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-4, 4), rng.uniform(-4, 4)]
        u = [rng.uniform(-3, 3), rng.uniform(-3, 3)]
        dt = rng.choice([0.002, 0.01, 0.05])
        a, b = elbow.step_derivatives(arm, x, u, dt, integrator=integrator)
        ea, eb = do.step_jacobian(name, x, u, dt, integrator)
        ea = np.array(ea.tolist(), dtype=float)
        eb = np.array(eb.tolist(), dtype=float)
        assert np.abs(a - ea).max() <= 1e-12 * max(1.0, np.abs(ea).max())
        assert np.abs(b - eb).max() <= 1e-12 * max(1e-3, np.abs(eb).max())
        # The step itself, too.
        xs = np.array(do.step_value(name, x, u, dt, integrator).tolist(), dtype=float).ravel()
        np.testing.assert_allclose(elbow.step(arm, x, u, dt, integrator=integrator), xs,
                                   rtol=1e-13, atol=1e-13)


def test_a_chain_rule_without_the_stage_states_is_caught():
    # Freezing ∂x_i/∂x = I (evaluating A at each stage but not chaining) is wrong at O(dt²).
    _, fa, _ = do.rate_functions("default")
    x, u, dt = [0.3, -0.4, 1.0, 2.0], [0.5, -0.2], 0.05
    a, _ = do.step_jacobian("default", x, u, dt)
    with mpmath.workdps(40):
        frozen = mpmath.eye(4) + dt * mpmath.matrix(fa(*x, *u))
    assert mpmath.norm(a - frozen) > 1e-4


def test_a_gain_on_a_clamped_torque_is_caught():
    # With torque 0 clamped, the unconstrained gain -Quu⁻¹ Qux is not the step's derivative.
    sp = do.sp
    quu = sp.Matrix([[2, sp.Rational(1, 2)], [sp.Rational(1, 2), 1]])
    qu = sp.Matrix([-5, sp.Rational(1, 4)])
    qux = sp.Matrix([[1, 0, 2, 0], [0, 1, 0, 1]])
    lo, hi = [-1, -1], [1, 1]
    d = do.box_qp(quu, qu, lo, hi)
    assert d[0] == 1 and -1 < d[1] < 1  # torque 0 at its upper bound
    eps = sp.Rational(1, 10**6)
    dx = sp.Matrix([0, 0, eps, 0])
    deriv = (do.box_qp(quu, qu + qux * dx, lo, hi) - d) / eps
    naive = -(quu.inv() * qux)[:, 2]
    assert deriv[0] == 0 and not derive.is_zero(deriv - naive)
