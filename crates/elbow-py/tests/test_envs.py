"""The Gymnasium environments: Acrobot parity with Gymnasium's own, the vector envs against
single envs and SyncVectorEnv, seeding, autoreset modes, and check_env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import elbow  # noqa: F401  (registers the environments)


def pump(obs: np.ndarray) -> int:
    """An energy-pumping policy that swings the acrobot up (so episodes terminate)."""
    return 2 if obs[4] + 0.3 * obs[5] > 0 else 0


@pytest.mark.parametrize("book_or_nips", ["book", "nips"])
@pytest.mark.parametrize("policy", ["random", "pump"])
def test_acrobot_parity_with_gymnasium(book_or_nips, policy):
    """Same seeds and actions: identical observations, rewards, terminations, truncations and
    float64 states, step for step, over whole episodes."""
    ours = gym.make("elbow/Acrobot-v1", book_or_nips=book_or_nips)
    theirs = gym.make("Acrobot-v1")
    theirs.unwrapped.book_or_nips = book_or_nips
    ends = []
    for seed in range(8):
        o1, _ = theirs.reset(seed=seed)
        o2, _ = ours.reset(seed=seed)
        np.testing.assert_array_equal(o1, o2)
        rng = np.random.default_rng(seed)
        for t in range(600):
            a = int(rng.integers(3)) if policy == "random" else pump(o1)
            o1, r1, te1, tr1, _ = theirs.step(a)
            o2, r2, te2, tr2, _ = ours.step(a)
            assert o2.dtype == np.float32
            np.testing.assert_array_equal(o1, o2, err_msg=f"seed {seed} step {t}")
            np.testing.assert_array_equal(theirs.unwrapped.state, ours.unwrapped.state)
            assert (r1, te1, tr1) == (r2, te2, tr2), (seed, t)
            if te1 or tr1:
                ends.append((t, te1))
                break
    assert len(ends) == 8
    if policy == "pump":  # the swing-up terminates before the time limit
        assert all(te for _, te in ends)
    else:
        assert any(not te for _, te in ends)  # random play reaches truncation at 500


def test_acrobot_reset_options_and_dt():
    ours, theirs = gym.make("elbow/Acrobot-v1"), gym.make("Acrobot-v1")
    opts = {"low": -0.2, "high": 0.2}
    np.testing.assert_array_equal(ours.reset(seed=123, options=opts)[0],
                                  theirs.reset(seed=123, options=opts)[0])
    ours.unwrapped.dt = theirs.unwrapped.dt = 0.05
    for a in [0, 2, 2, 1, 0] * 20:
        np.testing.assert_array_equal(ours.step(a)[0], theirs.step(a)[0])
    with pytest.raises(ValueError, match="action must be 0, 1 or 2"):
        ours.unwrapped.step(3)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_acrobot_vector_equals_sync_vector_env(mode):
    n = 6
    ours = gym.make_vec("elbow/Acrobot-v1", num_envs=n, vectorization_mode="vector_entry_point",
                        autoreset_mode=mode)
    theirs = gym.make_vec("Acrobot-v1", num_envs=n, vectorization_mode="sync",
                          vector_kwargs={"autoreset_mode": mode})
    assert ours.metadata["autoreset_mode"] == mode
    assert ours.single_observation_space == theirs.single_observation_space
    assert ours.action_space == theirs.action_space
    o1, _ = theirs.reset(seed=11)
    o2, _ = ours.reset(seed=11)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    done = 0
    for t in range(700):
        # Pump half the envs (they terminate early), play the others randomly (truncation).
        a = np.where(np.arange(n) % 2 == 0, [pump(o) for o in o1], rng.integers(3, size=n))
        r1, r2 = theirs.step(a), ours.step(a)
        for k in range(4):
            np.testing.assert_array_equal(r1[k], r2[k], err_msg=f"step {t} item {k}")
        assert r1[4].keys() == r2[4].keys()
        if "final_obs" in r1[4]:
            done += 1
            np.testing.assert_array_equal(r1[4]["_final_obs"], r2[4]["_final_obs"])
            for i in np.flatnonzero(r1[4]["_final_obs"]):
                np.testing.assert_array_equal(r1[4]["final_obs"][i], r2[4]["final_obs"][i])
        o1 = r1[0]
    assert mode != AutoresetMode.SAME_STEP or done > 0
    assert ours.state.shape == (n, 4)


def test_autoreset_mode_by_name_and_seed_list():
    v = gym.make_vec("elbow/Acrobot-v1", num_envs=3, vectorization_mode="vector_entry_point",
                     autoreset_mode="same_step")
    assert v.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    obs, _ = v.reset(seed=[5, None, 7])
    single = gym.make("elbow/Acrobot-v1")
    np.testing.assert_array_equal(obs[0], single.reset(seed=5)[0])
    np.testing.assert_array_equal(obs[2], single.reset(seed=7)[0])
    with pytest.raises(ValueError, match="autoreset_mode"):
        gym.make_vec("elbow/Acrobot-v1", num_envs=2, vectorization_mode="vector_entry_point",
                     autoreset_mode="sometimes")


@pytest.mark.parametrize("env_id", ["elbow/Reach-v0", "elbow/WallPush-v0"])
def test_arm_task_vector_equals_single_envs(env_id):
    """Env i of the vector env seeded with s is the single env seeded with s + i."""
    n, seed = 4, 3
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point")
    singles = [gym.make(env_id) for _ in range(n)]
    obs, _ = vec.reset(seed=seed)
    for i, e in enumerate(singles):
        np.testing.assert_array_equal(obs[i], e.reset(seed=seed + i)[0])
    rng = np.random.default_rng(1)
    for t in range(40):
        a = rng.uniform(-5, 5, size=(n, 2))
        o, r, te, tr, _ = vec.step(a)
        for i, e in enumerate(singles):
            oi, ri, tei, tri, _ = e.step(a[i])
            np.testing.assert_array_equal(o[i], oi)
            assert (r[i], te[i], tr[i]) == (ri, tei, tri)


def test_wall_push_reaches_the_wall_and_measures_the_force():
    """Pushing towards +x with the Jacobian transpose: the tip reaches the wall and the
    contact force approaches the statics balance tau = J^T F (gravity off)."""
    arm = elbow.Arm(gravity=0.0)
    env = gym.make("elbow/WallPush-v0", arm=arm, dt=0.005)
    obs, _ = env.reset(seed=0)
    target = 10.0
    for _ in range(299):
        q = env.unwrapped.state[:2]
        qd = env.unwrapped.state[2:]
        tau = elbow.joint_torques(arm, q, [target, 0.0]) - 2.0 * qd
        obs, r, te, tr, _ = env.step(tau)
    assert abs(obs[6]) < 0.01  # at the wall (penetration of a few mm)
    np.testing.assert_allclose(obs[8], target, rtol=0.05)


def test_reach_kwargs_and_errors():
    env = gym.make("elbow/Reach-v0", arm="spong", dt=0.01, integrator="semi_implicit_euler")
    assert env.unwrapped.arm == elbow.Arm.preset("spong")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="unknown integrator"):
        gym.make("elbow/Reach-v0", integrator="leapfrog")
    with pytest.raises(ValueError, match="dt"):
        gym.make("elbow/Reach-v0", dt=-1.0)
    with pytest.raises(ValueError, match="tau must be finite"):
        env.step(np.array([np.nan, 0.0]))


@pytest.mark.parametrize("env_id", ["elbow/Acrobot-v1", "elbow/Reach-v0", "elbow/WallPush-v0"])
def test_check_env(env_id):
    check_env(gym.make(env_id).unwrapped, skip_render_check=True)


def test_square_is_pythons_pow():
    """The acrobot's x**2 shortcut equals libm's pow(x, 2.0) (what Python and NumPy's
    float64 scalars compute), including the arguments where x*x rounds differently."""
    rng = np.random.default_rng(0)
    xs = np.concatenate([
        rng.uniform(-30, 30, 200_000), rng.normal(0, 1e-3, 20_000), 10.0 ** rng.uniform(-160, 160, 20_000),
        [0.0, -0.0, 1.0, 2.0, 0.5, np.inf, -np.inf, np.nan, 1e-300, 1e300, 5e-324],
    ])
    got = np.array(elbow._elbow._python_square(xs.tolist()))
    want = np.array([np.float64(x) ** 2 for x in xs])  # NumPy scalar power: libm pow
    np.testing.assert_array_equal(got, want)
    assert (xs * xs != want).sum() > 100  # the cases that matter are in the sample


def test_fast_vector_acrobot_follows_the_exact_one():
    """fast=True: the same equations in vectorised arithmetic. Observations agree with the
    exact env to float32 rounding over the first steps (before chaos amplifies the ulp-level
    differences), terminations too, and states stay within 1e-9 for 20 steps."""
    n = 300
    exact = gym.make_vec("elbow/Acrobot-v1", num_envs=n, vectorization_mode="vector_entry_point")
    fast = gym.make_vec("elbow/Acrobot-v1", num_envs=n, vectorization_mode="vector_entry_point",
                        fast=True)
    o1, _ = exact.reset(seed=4)
    o2, _ = fast.reset(seed=4)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(2)
    for t in range(60):
        a = rng.integers(3, size=n)
        r1, r2 = exact.step(a), fast.step(a)
        np.testing.assert_allclose(r2[0], r1[0], rtol=0, atol=2e-6 * (1 + t))
        if t < 20:
            np.testing.assert_allclose(fast.unwrapped.state, exact.unwrapped.state, atol=1e-9)
            np.testing.assert_array_equal(r1[2], r2[2])
    # Far from the fast range (|θ̇| ≥ 1e4), rows take the exact path.
    exact.unwrapped.state[:] = fast.unwrapped.state[:] = [0.1, 0.2, 2e4, -1.0]
    a = np.ones(n, dtype=np.int64)
    np.testing.assert_array_equal(exact.step(a)[0], fast.step(a)[0])


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

_junk = st.one_of(
    st.none(), st.integers(-10, 10), st.floats(), st.text(max_size=3),
    st.lists(st.floats(), max_size=5), st.lists(st.integers(-5, 5), min_size=3, max_size=3),
)


@settings(max_examples=100, deadline=None)
@given(action=_junk)
def test_envs_never_panic_on_bad_actions(action):
    """Bad actions raise ValueError/TypeError (Gymnasium's own would raise IndexError or
    step with a wrapped index); a PanicException would escape and fail the test."""
    envs = [gym.make("elbow/Acrobot-v1").unwrapped, gym.make("elbow/Reach-v0").unwrapped,
            gym.make_vec("elbow/Acrobot-v1", num_envs=3, vectorization_mode="vector_entry_point"),
            gym.make_vec("elbow/WallPush-v0", num_envs=3, vectorization_mode="vector_entry_point")]
    for env in envs:
        env.reset(seed=0)
        try:
            env.step(action)
        except (ValueError, TypeError, OverflowError):
            pass


@pytest.mark.parametrize("simd", ["best", "avx2", "baseline"])
def test_fast_step_agrees_with_exact_over_the_state_space(simd):
    """One fast step from states all over the bounded state space (not only near the reset
    states) equals the exact step to ~1e-12: the fast kernel solves the 2×2 system with its
    determinant instead of Gymnasium's four divisions, and uses the branch-free sin_cos;
    each SIMD build the CPU can run (AVX-512, AVX2, baseline) agrees. Rows in groups of 32
    plus a ragged tail."""
    from elbow.envs.acrobot import AcrobotVectorEnv

    n = 32 * 40 + 7
    ex = AcrobotVectorEnv(num_envs=n)
    fa = AcrobotVectorEnv(num_envs=n, fast=True)
    fa._dyn = elbow._elbow.AcrobotDynamics(*(
        1.0, 1.0, 1.0, 0.5, 0.5, 1.0, 1.0, 9.8, 4 * np.pi, 9 * np.pi, 0.2, True,
        [-1.0, 0.0, 1.0]), fast=True, simd=simd)
    rng = np.random.default_rng(8)
    s = np.column_stack([rng.uniform(-np.pi, np.pi, (n, 2)),
                         rng.uniform(-4 * np.pi, 4 * np.pi, n), rng.uniform(-9 * np.pi, 9 * np.pi, n)])
    ex.reset(seed=0)
    fa.reset(seed=0)
    ex.state[:] = s
    fa.state[:] = s
    a = rng.integers(3, size=n)
    o1, r1, t1, _, _ = ex.step(a)
    o2, r2, t2, _, _ = fa.step(a)
    # Angles near ±π may wrap to the other end in one path and not the other.
    d = np.abs(fa.state - ex.state)
    d[:, :2] = np.minimum(d[:, :2], 2 * np.pi - d[:, :2])
    assert d.max() < 1e-11, d.max()
    np.testing.assert_allclose(o2, o1, rtol=0, atol=1e-6)
    assert (t1 != t2).sum() <= 2  # only where the tip height is within rounding of the goal
    with pytest.raises(ValueError, match="simd"):
        elbow._elbow.AcrobotDynamics(1, 1, 1, .5, .5, 1, 1, 9.8, 1, 1, .2, True, [-1, 0, 1],
                                     simd="mmx")


def test_batched_reset_observations_equal_gymnasiums_formula():
    """The vector env resets many rows at once with NumPy's float32 sin/cos over arrays; each
    row equals Gymnasium's _get_ob on that row's float32 state (NumPy's scalar path)."""
    from elbow.envs.acrobot import _reset_obs, _reset_obs_rows

    rng = np.random.default_rng(1)
    s = np.concatenate([rng.uniform(-0.1, 0.1, (20000, 4)), rng.uniform(-1e4, 1e4, (5000, 4)),
                        rng.normal(0, 1e-3, (2000, 4))]).astype(np.float32)
    got = _reset_obs_rows(s)
    want = np.array([_reset_obs(r) for r in s])
    np.testing.assert_array_equal(got.view(np.uint32), want.view(np.uint32))
    # And the vector env with many simultaneous resets matches SyncVectorEnv's reset.
    n = 64
    ours = gym.make_vec("elbow/Acrobot-v1", num_envs=n, vectorization_mode="vector_entry_point")
    theirs = gym.make_vec("Acrobot-v1", num_envs=n, vectorization_mode="sync")
    np.testing.assert_array_equal(ours.reset(seed=9)[0], theirs.reset(seed=9)[0])
    for t in range(501):  # all truncate at step 500 together: 64 rows reset in one step
        a = np.ones(n, dtype=np.int64)
        r1, r2 = theirs.step(a), ours.step(a)
        np.testing.assert_array_equal(r1[0], r2[0], err_msg=f"step {t}")
