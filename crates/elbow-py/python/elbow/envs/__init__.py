"""Gymnasium environments of elbow, registered on ``import elbow``.

- ``elbow/Acrobot-v1``: Gymnasium's ``Acrobot-v1``, the same floating-point results, in Rust.
- ``elbow/Reach-v0``: continuous joint torques (N·m) to bring the tip to a random target.
- ``elbow/WallPush-v0``: reach a wall and hold a commanded contact force (N) on it.

Each has a vectorised version through ``gymnasium.make_vec(id, num_envs=N,
vectorization_mode="vector_entry_point")`` that steps all N envs in one Rust call.
"""

from __future__ import annotations

IDS = ("elbow/Acrobot-v1", "elbow/Reach-v0", "elbow/WallPush-v0")


def register() -> None:
    """Register the environments with Gymnasium (idempotent)."""
    from gymnasium.envs.registration import register as gym_register
    from gymnasium.envs.registration import registry

    if IDS[0] in registry:
        return
    gym_register(
        id="elbow/Acrobot-v1",
        entry_point="elbow.envs.acrobot:AcrobotEnv",
        vector_entry_point="elbow.envs.acrobot:AcrobotVectorEnv",
        max_episode_steps=500,
        reward_threshold=-100.0,
    )
    gym_register(
        id="elbow/Reach-v0",
        entry_point="elbow.envs.arm_tasks:ReachEnv",
        vector_entry_point="elbow.envs.arm_tasks:ReachVectorEnv",
        max_episode_steps=200,
    )
    gym_register(
        id="elbow/WallPush-v0",
        entry_point="elbow.envs.arm_tasks:WallPushEnv",
        vector_entry_point="elbow.envs.arm_tasks:WallPushVectorEnv",
        max_episode_steps=300,
    )
