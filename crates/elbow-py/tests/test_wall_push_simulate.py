"""elbow/WallPush-v0 steps through the simulator: its trajectory is `elbow simulate`'s.

The env takes each step as a one-step run of the library's Simulation with the wall as its
environment (penalty contact, located touch-down and lift-off events); `elbow.simulate` runs
the same scenario through the command's scenario parser. Released from rest, the arm falls
into the wall, bounces and presses on it, so the trajectory crosses the surface several
times; the two must agree to 1e-12 (the step is a power of two, so both clocks are exact
and only the event instants, measured from different origins, round differently).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import elbow  # noqa: F401  (registers the environments)

DT = 2.0**-8  # s
STEPS = 256
Q0 = (1.2, -0.3)  # rad: tip at x = 0.98 m, short of the wall at 1.2 m; it falls towards it

SCENARIO = f"""
name = "wall-push-env"
description = "elbow/WallPush-v0 with zero torque, as a scenario"
duration = {STEPS * DT!r}
dt = {DT!r}
integrator = "rk4"

[initial]
q = [{Q0[0]!r}, {Q0[1]!r}]
qd = [0.0, 0.0]

[controller]
kind = "none"

[wall]
point = [1.2, 0.0]
normal = [-1.0, 0.0]
stiffness = 1e4
damping = 200.0
"""


def test_wall_push_trajectory_equals_elbow_simulate():
    arm = elbow.Arm.preset("default")
    env = gym.make("elbow/WallPush-v0", arm=arm, dt=DT, wall_x=1.2, wall_stiffness=1e4,
                   wall_damping=200.0, max_episode_steps=10 * STEPS).unwrapped
    env.reset(seed=0)
    env._v._state[0] = (Q0[0], Q0[1], 0.0, 0.0)
    states, forces = [env.state], [np.zeros(2)]
    for _ in range(STEPS):
        env.step(np.zeros(2))
        states.append(env.state)
        forces.append(env._v._force[0].copy())
    states, forces = np.array(states), np.array(forces)

    run = elbow.simulate(SCENARIO, arm=arm)
    assert run.status == "completed"
    c = run.columns
    want = np.stack([c["q1"], c["q2"], c["qd1"], c["qd2"]], axis=1)
    assert want.shape == states.shape
    np.testing.assert_array_equal(c["t"], DT * np.arange(STEPS + 1))
    # The run touches the wall, leaves it and touches again (events in both directions).
    touching = c["fx"] != 0
    assert touching.any() and (~touching[1:] & touching[:-1]).any()
    scale = 1.0 + np.abs(want).max()
    assert np.abs(states - want).max() <= 1e-12 * scale, np.abs(states - want).max()
    fwant = np.stack([c["fx"], c["fy"]], axis=1)
    assert np.abs(forces - fwant).max() <= 1e-12 * (1.0 + np.abs(fwant).max())
