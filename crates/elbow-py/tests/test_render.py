"""render_mode="rgb_array" of the Gymnasium environments: shape and dtype, check_env, the links'
pixels where forward kinematics (computed here, from Gymnasium's and the textbook formulas)
puts them, the target and the wall, vector frames, and that rendering changes nothing."""

from __future__ import annotations

import warnings
from math import pi

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import elbow
from elbow._elbow import render_arms

IDS = ["elbow/Acrobot-v1", "elbow/Reach-v0", "elbow/WallPush-v0"]
DIM = 500


def to_px(p, radius):
    """Pixel (row, col) of the point p (m): the base at the centre, `radius` m to each edge."""
    s = DIM / (2 * radius)
    return int(DIM / 2 - s * p[1]), int(DIM / 2 + s * p[0])


def along(a, b, fracs=np.linspace(0.25, 0.75, 9)):
    return [np.asarray(a) + f * (np.asarray(b) - np.asarray(a)) for f in fracs]


def colours(img, pts, radius):
    return {tuple(img[to_px(p, radius)]) for p in pts}


def link_check(img, base, elbow_, tip, radius, away):
    """Samples along each link have one colour each, not the background's, the two differ;
    the points `away` (clear of everything drawn) are background."""
    bg = tuple(img[0, 0])
    c1, c2 = colours(img, along(base, elbow_), radius), colours(img, along(elbow_, tip), radius)
    assert len(c1) == 1 and len(c2) == 1, (c1, c2)
    assert bg not in c1 | c2 and c1 != c2
    assert colours(img, away, radius) == {bg}


def acrobot_points(th, l1=1.0, l2=1.0):
    """Gymnasium's acrobot geometry: θ1 from the downward vertical (its _terminal height)."""
    e = (l1 * np.sin(th[0]), -l1 * np.cos(th[0]))
    t = (e[0] + l2 * np.sin(th[0] + th[1]), e[1] - l2 * np.cos(th[0] + th[1]))
    return (0.0, 0.0), e, t


@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_frame_and_check_env(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    assert env.metadata["render_modes"] == ["rgb_array"] and env.metadata["render_fps"] > 0
    env.reset(seed=0)
    img = env.render()
    assert isinstance(img, np.ndarray) and img.dtype == np.uint8 and img.shape == (DIM, DIM, 3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)  # with the render checks, for every declared mode
    assert not [w for w in caught if "render" in str(w.message).lower()], caught
    # Without a mode: Gymnasium's warning and None; an unknown mode: ValueError.
    plain = gym.make(env_id)
    plain.reset(seed=0)
    with pytest.warns(UserWarning, match="without specifying any render mode"):
        assert plain.unwrapped.render() is None
    with pytest.raises(ValueError, match="render_mode"):
        gym.make(env_id, render_mode="rgb_array_of_doom").unwrapped


def test_acrobot_fps_as_gymnasium():
    assert gym.make("elbow/Acrobot-v1").metadata == gym.make("Acrobot-v1").metadata | {
        "render_modes": ["rgb_array"]
    }


def test_acrobot_links_where_forward_kinematics_puts_them():
    env = gym.make("elbow/Acrobot-v1", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    radius = 2.2  # Gymnasium's bound, LINK_LENGTH_1 + LINK_LENGTH_2 + 0.2
    rng = np.random.default_rng(3)
    for _ in range(20):
        # Elbow bent by 0.6..2.4 rad either way: the links do not overlap.
        th = [rng.uniform(-pi, pi), rng.choice([-1, 1]) * rng.uniform(0.6, 2.4), 0.0, 0.0]
        env.state = th
        img = env.render()
        base, e, t = acrobot_points(th)
        # The mirror image of the arm through the base is clear of it (and of the goal line
        # at y = 1 m when kept below it).
        away = [(-x, -y) for x, y in along(e, t)]
        away = [p for p in away if abs(p[1] - 1.0) > 0.1 and np.hypot(*(np.subtract(p, t))) > 0.3
                and np.hypot(*(np.subtract(p, e))) > 0.3]
        link_check(img, base, e, t, radius, away)
        # The goal line: the tip must rise above y = 1 m.
        assert tuple(img[to_px((-2.0, 1.0), radius)]) != tuple(img[0, 0])


@pytest.mark.parametrize("env_id", ["elbow/Reach-v0", "elbow/WallPush-v0"])
def test_arm_task_links_target_and_wall(env_id):
    env = gym.make(env_id, render_mode="rgb_array", arm="spong").unwrapped  # l = 1, 2 m
    env.reset(seed=1)
    v = env._v
    l1, l2 = v.arm.lengths
    radius = 1.1 * (l1 + l2)
    rng = np.random.default_rng(5)
    for _ in range(10):
        q = [rng.uniform(-pi, pi), rng.choice([-1, 1]) * rng.uniform(0.6, 2.4)]
        v._state[0] = [q[0], q[1], 0.0, 0.0]
        img = env.render()
        e = (l1 * np.cos(q[0]), l1 * np.sin(q[0]))
        t = (e[0] + l2 * np.cos(q[0] + q[1]), e[1] + l2 * np.sin(q[0] + q[1]))
        away = [(-x, -y) for x, y in along(e, t)]
        if env_id.endswith("WallPush-v0"):
            wx = v.wall_x
            away = [p for p in away if abs(p[0] - wx) > 0.2]
            # The wall: a vertical line at x = wall_x, clear of the arm.
            ys = [y for y in np.linspace(-2.5, 2.5, 11)
                  if min(np.hypot(wx - x, y - yy) for x, yy in along((0, 0), e) + along(e, t)) > 0.2]
            assert ys and colours(img, [(wx, y) for y in ys], radius).isdisjoint({tuple(img[0, 0])})
        else:
            g = v._goal[0]
            away = [p for p in away if np.hypot(*(np.subtract(p, g))) > 0.2]
            near_arm = min(np.hypot(*(np.subtract(g, p))) for p in along((0, 0), e) + along(e, t))
            if near_arm > 0.2:  # the target marker's centre
                assert tuple(img[to_px(g, radius)]) != tuple(img[0, 0])
        away = [p for p in away if np.hypot(*np.subtract(p, t)) > 0.3 and np.hypot(*np.subtract(p, e)) > 0.3]
        link_check(img, (0.0, 0.0), e, t, radius, away)


@pytest.mark.parametrize("env_id", IDS)
def test_another_state_another_frame(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=2)
    a = env.render()
    np.testing.assert_array_equal(a, env.render())  # the same state, the same frame
    for _ in range(3):
        env.step(env.action_space.sample())
    assert (env.render() != a).any()


@pytest.mark.parametrize("env_id", IDS)
def test_rendering_does_not_change_the_trajectory(env_id):
    quiet, drawn = gym.make(env_id), gym.make(env_id, render_mode="rgb_array")
    o1, _ = quiet.reset(seed=7)
    o2, _ = drawn.reset(seed=7)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    space = quiet.action_space
    for _ in range(60):
        drawn.render()
        a = rng.integers(3) if isinstance(space, gym.spaces.Discrete) else rng.uniform(
            space.low, space.high)
        r1, r2 = quiet.step(a), drawn.step(a)
        for x, y in zip(r1[:4], r2[:4]):
            np.testing.assert_array_equal(x, y)
        drawn.render()


@pytest.mark.parametrize("env_id", IDS)
def test_vector_render_is_one_frame_per_env(env_id):
    n = 5
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                        render_mode="rgb_array")
    assert venv.render_mode == "rgb_array"
    venv.reset(seed=3)
    rng = np.random.default_rng(1)
    for _ in range(4):
        venv.step(venv.action_space.sample())
    frames = venv.render()
    assert isinstance(frames, tuple) and len(frames) == n
    assert all(f.shape == (DIM, DIM, 3) and f.dtype == np.uint8 for f in frames)
    # Frame i is what the single env draws in env i's state.
    single = gym.make(env_id, render_mode="rgb_array").unwrapped
    single.reset(seed=3)
    for i in range(n):
        if env_id == "elbow/Acrobot-v1":
            single.state = venv.unwrapped.state[i]
        else:
            single._v._state[0] = venv.unwrapped._state[i]
            single._v._goal[0] = venv.unwrapped._goal[i]
        np.testing.assert_array_equal(frames[i], single.render())
    assert len({f.tobytes() for f in frames}) == n  # different states, different frames
    del rng


def test_non_finite_state_draws_no_arm():
    env = gym.make("elbow/Reach-v0", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    bg = env.render()[0, 0]
    drawn = (env.render() != bg).any(axis=2).sum()
    env._v._state[0] = np.nan
    assert (env.render() != bg).any(axis=2).sum() < drawn


def test_render_arms_errors():
    q = np.zeros((1, 2))
    with pytest.raises(ValueError, match="render size"):
        render_arms((1.0, 1.0), (True, True), q, (0, 10), 2.0)
    with pytest.raises(ValueError, match="radius"):
        render_arms((1.0, 1.0), (True, True), q, (10, 10), float("nan"))
    with pytest.raises(ValueError, match="length"):
        render_arms((-1.0, 1.0), (True, True), q, (10, 10), 2.0)
    with pytest.raises(ValueError, match="targets"):
        render_arms((1.0, 1.0), (True, True), q, (10, 10), 2.0, targets=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="q must have shape"):
        render_arms((1.0, 1.0), (True, True), np.zeros((1, 3)), (10, 10), 2.0)
    assert elbow is not None
