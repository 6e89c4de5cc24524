"""Every vectorised function against the `elbow` CLI's JSON, for random arms and states,
with leading shapes (), (N,), (N, M) and non-contiguous inputs."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import elbow

SETTINGS = settings(
    max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
SHAPES = [(), (3,), (2, 2)]


@st.composite
def arms(draw):
    def link():
        m = draw(st.floats(0.2, 5.0))
        length = draw(st.floats(0.3, 2.0))
        com = draw(st.floats(0.05, 1.0)) * length
        inertia = draw(st.floats(0.0, 0.5))
        return {"mass": m, "length": length, "com": com, "inertia": inertia}

    friction = (draw(st.floats(0.0, 1.0)), draw(st.floats(0.0, 1.0)))
    return elbow.Arm(link1=link(), link2=link(), gravity=draw(st.floats(0.0, 12.0)),
                     friction=friction)


def arm_file(tmp_path, arm: elbow.Arm):
    p = tmp_path / "arm.toml"
    p.write_text(arm.to_toml())
    return p


def states(seed: int, shape: tuple, scale: float = 3.0, noncontig: bool = False) -> np.ndarray:
    """Random (shape + (2,)) float64 values; optionally a strided view of a bigger array."""
    rng = np.random.default_rng(seed)
    if not noncontig:
        return rng.uniform(-scale, scale, size=shape + (2,))
    big = rng.uniform(-scale, scale, size=shape + (2, 3))
    v = big[..., 1]  # stride 3 on the last axis
    assert not v.flags["C_CONTIGUOUS"] or v.size <= 2
    return v


def rows(a: np.ndarray):
    lead = a.shape[:-1]
    for idx in itertools.product(*[range(d) for d in lead]):
        yield idx, a[idx]


CASES = [(shape, nc) for shape in SHAPES for nc in (False, True) if shape or not nc]


@pytest.mark.parametrize("shape,noncontig", CASES)
@SETTINGS
@given(arm=arms(), seed=st.integers(0, 2**32 - 1))
def test_kinematics_and_statics_match_cli(cli, tmp_path, shape, noncontig, arm, seed):
    f = arm_file(tmp_path, arm)
    q = states(seed, shape, noncontig=noncontig)
    force = states(seed + 1, shape, scale=20.0, noncontig=noncontig)
    el, tip = elbow.forward_kinematics(arm, q)
    jac = elbow.jacobian(arm, q)
    tau = elbow.joint_torques(arm, q, force)
    tau_g = elbow.joint_torques(arm, q, force, with_gravity=True)
    for a in (el, tip, tau, tau_g):
        assert a.shape == shape + (2,) and a.dtype == np.float64
    assert jac.shape == shape + (2, 2)
    for idx, qi in rows(q):
        fk = cli.json("fk", qi[0], qi[1], arm=f)
        np.testing.assert_allclose(el[idx], fk["elbow"], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(tip[idx], fk["tip"], rtol=1e-14, atol=1e-14)
        j = cli.json("jacobian", qi[0], qi[1], arm=f)
        np.testing.assert_allclose(jac[idx], j["jacobian"], rtol=1e-14, atol=1e-14)
        fi = force[idx]
        s = cli.json("statics", qi[0], qi[1], "--force", fi[0], fi[1], arm=f)
        np.testing.assert_allclose(tau[idx], s["tau"], rtol=1e-14, atol=1e-12)
        s = cli.json("statics", qi[0], qi[1], "--force", fi[0], fi[1], "--with-gravity", arm=f)
        np.testing.assert_allclose(tau_g[idx], s["tau"], rtol=1e-14, atol=1e-12)


@pytest.mark.parametrize("shape,noncontig", CASES)
@SETTINGS
@given(arm=arms(), seed=st.integers(0, 2**32 - 1))
def test_dynamics_match_cli(cli, tmp_path, shape, noncontig, arm, seed):
    f = arm_file(tmp_path, arm)
    q = states(seed, shape, noncontig=noncontig)
    qd = states(seed + 1, shape, scale=5.0, noncontig=noncontig)
    tau = states(seed + 2, shape, scale=10.0, noncontig=noncontig)
    m = elbow.mass_matrix(arm, q)
    c = elbow.coriolis(arm, q, qd)
    g = elbow.gravity(arm, q)
    qdd = elbow.forward_dynamics(arm, q, qd, tau)
    ke, pe = elbow.energy(arm, q, qd)
    back = elbow.inverse_dynamics(arm, q, qd, qdd)
    assert m.shape == shape + (2, 2) and qdd.shape == shape + (2,) and ke.shape == shape
    for idx, qi in rows(q):
        d = cli.json("dynamics", qi[0], qi[1], qd[idx][0], qd[idx][1],
                     "--tau", tau[idx][0], tau[idx][1], arm=f)
        np.testing.assert_allclose(m[idx], d["mass_matrix"], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(c[idx], d["coriolis"], rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(g[idx], d["gravity"], rtol=1e-13, atol=1e-12)
        # The batch (SIMD) path agrees with the CLI's scalar closed form to a few ulps.
        np.testing.assert_allclose(qdd[idx], d["qdd"], rtol=1e-11, atol=1e-10)
        np.testing.assert_allclose(ke[idx], d["energy"]["kinetic"], rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(pe[idx], d["energy"]["potential"], rtol=1e-13, atol=1e-12)
        # Inverse dynamics from the CLI's own terms: tau = M qdd + C qd + g + b qd.
        want = (np.array(d["mass_matrix"]) @ np.array(d["qdd"]) + d["coriolis"] + d["gravity"]
                + np.array(arm.friction) * qd[idx])
        np.testing.assert_allclose(back[idx], want, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(back[idx], tau[idx], rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("shape,noncontig", CASES)
@SETTINGS
@given(arm=arms(), seed=st.integers(0, 2**32 - 1))
def test_ik_matches_cli(cli, tmp_path, shape, noncontig, arm, seed):
    f = arm_file(tmp_path, arm)
    rng = np.random.default_rng(seed)
    # Targets inside, and some beyond, the workspace.
    r = rng.uniform(0.0, 1.3 * arm.reach, size=shape)
    a = rng.uniform(-np.pi, np.pi, size=shape)
    t = np.stack([r * np.cos(a), r * np.sin(a)], axis=-1)
    if noncontig:
        t = np.asfortranarray(t) if t.ndim > 1 else t[::1]
    both = elbow.ik_all(arm, t, errors="nan")
    up = elbow.ik(arm, t, branch="up", errors="nan")
    down = elbow.ik(arm, t, branch="down", errors="nan")
    assert both.shape == shape + (2, 2)
    for idx, ti in rows(t):
        inside = arm.inner_reach < np.hypot(*ti) < arm.reach
        if not inside:
            msg = cli.fail("ik", ti[0], ti[1], arm=f)
            assert np.isnan(up[idx]).all() and np.isnan(both[idx]).all()
            with pytest.raises(ValueError) as e:
                elbow.ik(arm, ti)
            assert str(e.value) == msg
            continue
        for branch, got in (("up", up), ("down", down)):
            sol = cli.json("ik", ti[0], ti[1], "--branch", branch, arm=f)["solutions"]
            np.testing.assert_allclose(got[idx], sol[0]["q"], rtol=1e-14, atol=1e-14)
        sols = cli.json("ik", ti[0], ti[1], arm=f)["solutions"]
        np.testing.assert_allclose(both[idx][0], sols[0]["q"], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(both[idx][1], sols[-1]["q"], rtol=1e-14, atol=1e-14)


@SETTINGS
@given(arm=arms(), seed=st.integers(0, 2**32 - 1))
def test_linearize_matches_finite_differences(arm, seed):
    q = states(seed, (4,))
    qd = states(seed + 1, (4,), scale=3.0)
    tau = states(seed + 2, (4,), scale=5.0)
    A, B = elbow.linearize(arm, q, qd, tau)
    assert A.shape == (4, 4, 4) and B.shape == (4, 4, 2)
    h = 1e-6

    def f(x, u):
        return np.concatenate([x[..., 2:], elbow.forward_dynamics(arm, x[..., :2], x[..., 2:], u)],
                              axis=-1)

    x = np.concatenate([q, qd], axis=-1)
    # Central differences err by about h^2 times the third derivative: scale the tolerance
    # by the Jacobian's size.
    scale = max(np.abs(A).max(), np.abs(B).max())
    for j in range(4):
        e = np.zeros(4)
        e[j] = h
        col = (f(x + e, tau) - f(x - e, tau)) / (2 * h)
        np.testing.assert_allclose(A[..., :, j], col, rtol=1e-5, atol=1e-6 * (1 + scale))
    for j in range(2):
        e = np.zeros(2)
        e[j] = h
        col = (f(x, tau + e) - f(x, tau - e)) / (2 * h)
        np.testing.assert_allclose(B[..., :, j], col, rtol=1e-5, atol=1e-6 * (1 + scale))


def test_broadcasting_and_array_likes():
    arm = elbow.Arm()
    q = np.zeros((5, 1, 2))
    qd = np.ones((3, 2))
    ke, pe = elbow.energy(arm, q, qd)
    assert ke.shape == (5, 3)
    assert elbow.forward_kinematics(arm, [0, 0])[1].tolist() == [2.0, 0.0]  # ints and lists
    assert elbow.gravity(arm, np.zeros((0, 2))).shape == (0, 2)
    q32 = np.random.default_rng(0).uniform(-1, 1, (7, 2)).astype(np.float32)
    np.testing.assert_array_equal(elbow.jacobian(arm, q32), elbow.jacobian(arm, q32.astype(float)))


def test_large_inputs_run_in_parallel_and_agree_with_small_calls():
    """Above the threshold the work is split over threads; results equal per-row calls."""
    arm = elbow.Arm.preset("spong")
    n = elbow._elbow.PARALLEL_MIN * 2 + 17
    rng = np.random.default_rng(5)
    q, qd, tau = (rng.uniform(-3, 3, (n, 2)) for _ in range(3))
    big = elbow.forward_dynamics(arm, q, qd, tau)
    pick = rng.integers(0, n, 50)
    for i in pick:
        np.testing.assert_array_equal(big[i], elbow.forward_dynamics(arm, q[i], qd[i], tau[i]))
    t = elbow.ik(arm, elbow.forward_kinematics(arm, q)[1], errors="nan")
    tip = elbow.forward_kinematics(arm, t)[1]
    np.testing.assert_allclose(tip, elbow.forward_kinematics(arm, q)[1], atol=1e-9)
    q[n - 3, 1] = np.nan
    with pytest.raises(ValueError, match=rf"q must be finite, got \[.*NaN\] \(at index \({n - 3},\)\)"):
        elbow.forward_dynamics(arm, q, qd, tau)
