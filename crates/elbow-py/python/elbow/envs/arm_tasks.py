"""``elbow/Reach-v0`` and ``elbow/WallPush-v0``: continuous-torque tasks on a 2R arm.

Both take ``arm`` (an ``elbow.Arm``, a preset name, or None for the default two 1 kg, 1 m
rods), ``dt`` (s, one action), ``integrator`` (``"rk4"``, ``"semi_implicit_euler"``,
``"euler"``, ``"dopri45"``) and ``max_torque`` (N·m, the action bound; the arm's torque limits
also apply) through ``gymnasium.make(id, arm=..., dt=...)``. Actions are joint torques
``(τ1, τ2)`` in N·m, held over the step.

Reach: a target is drawn uniformly (by area) in the workspace annulus; observation
``(cos q1, sin q1, cos q2, sin q2, q̇1, q̇2, x*, y*, x* − x, y* − y)``; reward
``−|p − p*| − effort·Σ(τ/τmax)²`` (m). Episodes end by truncation only (200 steps).

WallPush (the source notes' case): a wall at ``x = wall_x`` (normal −x, penalty contact with
``wall_stiffness`` N/m and ``wall_damping`` N·s/m); the tip must reach it and push with the
commanded normal force ``F*`` (N, drawn in ``force_range``); observation
``(cos q1, sin q1, cos q2, sin q2, q̇1, q̇2, x − wall_x, y, Fx, Fy, F*)`` with ``F`` the force the
tip exerts on the wall; reward ``−|Fx − F*|/F* − gap − effort·Σ(τ/τmax)²`` where ``gap`` (m)
is the tip's distance from the wall when not touching. Truncation at 300 steps.

No env ever emits a value that is not finite from actions in its action space. An episode
is terminated with ``info["diverged"] = True`` (vector envs: ``infos["diverged"]`` and its
mask ``infos["_diverged"]``, one flag per env) when a joint rate exceeds ``max_rate`` (rad/s,
default 100: beyond it one step of ``dt`` turns a link by radians, and the fixed-step
integrators no longer follow the motion) or when the step fails or would leave the state
not finite; in that last case the env keeps the state from before the step (its observation
and reward are those of that state). One env's failure never raises for the others.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np
from gymnasium import Env, spaces
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from elbow._elbow import Arm, arm_env_step, check_integrator, check_wall, render_arms
from elbow.envs._render import RENDER_MODES, SCREEN_DIM, check_render_mode, warn_no_render_mode
from elbow.envs._vector import BatchedVectorEnv


# States beyond this (rad, rad/s) are lost: float32 observations would overflow.
_STATE_BOUND = 1e38


def _arm(arm: Arm | str | None) -> Arm:
    if arm is None:
        return Arm.preset("default")
    if isinstance(arm, str):
        return Arm.preset(arm)
    if isinstance(arm, Arm):
        return arm
    raise TypeError(f"arm must be an elbow.Arm, a preset name or None, got {type(arm).__name__}")


def real_float64(x, name: str) -> np.ndarray:
    """`x` as a float64 array, if it holds real numbers (NumPy dtype kinds float, integer,
    unsigned, bool, or objects that are all ``numbers.Real``), as the package's functions
    take them; torques given as complex numbers, strings, bytes or dates raise TypeError
    rather than being cast (which dropped imaginary parts and parsed strings)."""
    a = np.asarray(x)
    real = a.dtype.kind in "fiub" or (
        a.dtype.kind == "O" and all(isinstance(v, numbers.Real) for v in a.flat))
    if not real:
        raise TypeError(f"{name} must hold real numbers, got an array of dtype {a.dtype}")
    return a.astype(np.float64, copy=False)


class _Task:
    """The task's settings, spaces and per-row reset/reward, for n envs at once."""

    obs_dim = 0

    def _configure(
        self,
        arm: Arm | str | None,
        dt: float,
        integrator: str,
        max_torque: float | None,
        effort: float,
        max_rate: float = 100.0,
    ) -> None:
        self.arm = _arm(arm)
        dt = float(dt)
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"invalid setting dt = {dt}: time step must be finite and > 0 (s)")
        check_integrator(integrator)
        self.dt, self.integrator, self.effort = dt, integrator, float(effort)
        if not (np.isfinite(self.effort) and self.effort >= 0):
            raise ValueError(f"effort must be finite and >= 0, got {effort}")
        self.max_rate = float(max_rate)
        if not (self.max_rate > 0):  # inf allowed: no bound but the backstop
            raise ValueError(f"max_rate must be > 0 (rad/s), got {max_rate}")
        if max_torque is None:
            # The arm's limit, else twice the largest gravity load (at least 20 N m).
            lim, a = self.arm.torque_limit, self.arm
            load = a.gravity * (a.link1["mass"] + a.link2["mass"]) * a.reach
            max_torque = max(lim) if lim is not None else max(20.0, 2.0 * load)
        self.max_torque = float(max_torque)
        if not (np.isfinite(self.max_torque) and self.max_torque > 0):
            raise ValueError(f"max_torque must be finite and > 0 (N m), got {max_torque}")
        self.wall: tuple | None = None
        hv = np.full(self.obs_dim, np.inf, dtype=np.float32)
        self._single_obs_space = spaces.Box(-hv, hv, dtype=np.float32)
        self._single_act_space = spaces.Box(
            -self.max_torque, self.max_torque, shape=(2,), dtype=np.float32
        )

    def _effort(self, tau: np.ndarray) -> np.ndarray:
        return self.effort * np.sum((tau / self.max_torque) ** 2, axis=-1)

    def _base_obs(self, state: np.ndarray, obs: np.ndarray) -> None:
        obs[:, 0] = np.cos(state[:, 0])
        obs[:, 1] = np.sin(state[:, 0])
        obs[:, 2] = np.cos(state[:, 1])
        obs[:, 3] = np.sin(state[:, 1])
        obs[:, 4] = state[:, 2]
        obs[:, 5] = state[:, 3]


class _Reach(_Task):
    obs_dim = 10

    def _task_reset(self, rng: np.random.Generator, i: int) -> np.ndarray:
        """A random pose at rest, and a target uniform by area in 95% of the annulus."""
        q = rng.uniform(-np.pi, np.pi, size=2)
        r0, r1 = self.arm.inner_reach, 0.95 * self.arm.reach
        r = np.sqrt(rng.uniform(r0 * r0, r1 * r1))
        a = rng.uniform(-np.pi, np.pi)
        self._goal[i] = (r * np.cos(a), r * np.sin(a))
        return np.array([q[0], q[1], 0.0, 0.0])

    def _task_obs(self, state, tip, force, obs):
        self._base_obs(state, obs)
        obs[:, 6:8] = self._goal
        obs[:, 8:10] = self._goal - tip

    def _task_reward(self, tip, force, tau):
        return -np.hypot(*(self._goal - tip).T) - self._effort(tau)

    def _render_extras(self) -> dict[str, Any]:
        return {"targets": self._goal}


class _WallPush(_Task):
    obs_dim = 11

    def _configure_wall(self, wall_x, wall_stiffness, wall_damping, force_range):
        self.wall_x = float(wall_x)
        self.wall = ((self.wall_x, 0.0), (-1.0, 0.0), float(wall_stiffness), float(wall_damping), 0.0)
        check_wall(self.wall)
        lo, hi = (float(v) for v in force_range)
        if not (0 < lo <= hi and np.isfinite(hi)):
            raise ValueError(f"force_range must satisfy 0 < low <= high (N), got {force_range}")
        self.force_range = (lo, hi)
        if not (self.arm.inner_reach < self.wall_x < self.arm.reach):
            raise ValueError(
                f"wall_x = {self.wall_x} m must lie within the workspace "
                f"({self.arm.inner_reach}, {self.arm.reach}) m"
            )

    def _task_reset(self, rng: np.random.Generator, i: int) -> np.ndarray:
        """A random pose with the tip short of the wall, at rest; a random commanded force."""
        self._goal[i] = rng.uniform(*self.force_range)
        while True:
            q = rng.uniform(-np.pi, np.pi, size=2)
            l1, l2 = self.arm.lengths
            x = l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1])
            if x < self.wall_x:
                return np.array([q[0], q[1], 0.0, 0.0])

    def _task_obs(self, state, tip, force, obs):
        self._base_obs(state, obs)
        obs[:, 6] = tip[:, 0] - self.wall_x
        obs[:, 7] = tip[:, 1]
        obs[:, 8:10] = force
        obs[:, 10] = self._goal

    def _render_extras(self) -> dict[str, Any]:
        return {"wall": ((self.wall_x, 0.0), (-1.0, 0.0)), "wall_half_length": self.arm.reach}

    def _task_reward(self, tip, force, tau):
        gap = np.maximum(self.wall_x - tip[:, 0], 0.0)
        return -np.abs(force[:, 0] - self._goal) / self._goal - gap - self._effort(tau)


class _ArmVector(BatchedVectorEnv):
    """The vectorised arm task: every env steps in one call of ``arm_env_step``."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def _init_arrays(self, num_envs, autoreset_mode, copy, max_episode_steps, render_mode):
        self.render_mode = check_render_mode(render_mode)
        self._setup(num_envs, autoreset_mode, copy)
        self.metadata["render_fps"] = 1.0 / self.dt  # real time: one frame per step
        self.max_episode_steps = self._check_episode_steps(max_episode_steps)
        n = self.num_envs
        self.single_observation_space = self._single_obs_space
        self.single_action_space = self._single_act_space
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        self._state = np.zeros((n, 4))
        self._tip = np.zeros((n, 2))
        self._force = np.zeros((n, 2))
        self._obs = np.zeros((n, self.obs_dim), dtype=np.float32)
        self._goal = np.zeros((n, 2)) if isinstance(self, _Reach) else np.ones(n)

    def _reset_rows(self, idx, options):
        for i in idx:
            if self._rngs[i] is None:
                self._seed(np.array([i]), None)
            self._state[i] = self._task_reset(self._rngs[i], i)
        tip = np.zeros((len(idx), 2))
        force = np.zeros((len(idx), 2))
        st = np.ascontiguousarray(self._state[idx])
        # Zero-length step is not allowed; compute tip and contact force at the reset state.
        l1, l2 = self.arm.lengths
        tip[:, 0] = l1 * np.cos(st[:, 0]) + l2 * np.cos(st[:, 0] + st[:, 1])
        tip[:, 1] = l1 * np.sin(st[:, 0]) + l2 * np.sin(st[:, 0] + st[:, 1])
        self._tip[idx], self._force[idx] = tip, force
        obs = np.zeros((len(idx), self.obs_dim), dtype=np.float32)
        saved = self._goal
        self._goal = saved[idx]
        try:
            self._task_obs(st, tip, force, obs)
        finally:
            self._goal = saved
        self._obs[idx] = obs

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One ``(500, 500, 3)`` uint8 frame per env (``render_mode="rgb_array"``): the arm,
        centred on its base with 1.1 reach to each edge, and the target (Reach) or the wall
        (WallPush); drawn in one call, in parallel. An env whose state is not finite shows no
        arm."""
        if self.render_mode is None:
            warn_no_render_mode(self)
            return None
        frames = render_arms(
            self.arm.lengths, (True, True), self._state[:, :2], (SCREEN_DIM, SCREEN_DIM),
            1.1 * self.arm.reach, **self._render_extras(),
        )
        return tuple(frames)

    def _check_actions(self, actions):
        a = real_float64(actions, "actions")
        if a.shape != (self.num_envs, 2):
            raise ValueError(f"actions must have shape ({self.num_envs}, 2), got {a.shape}")
        return np.ascontiguousarray(np.clip(a, -self.max_torque, self.max_torque))

    def _advance(self, tau, skip):
        old = self._state.copy()
        failed = arm_env_step(
            self.arm, self.integrator, self.dt, self._state, tau, self._tip, self._force, self.wall
        )
        # A failed step, or one that left the state not finite (or beyond float32, the
        # observation's type), is undone: the env keeps the state it had (and its tip, with
        # no contact force), and its episode ends.
        lost = ~(np.abs(self._state) < _STATE_BOUND).all(axis=1)
        lost |= ~(np.abs(self._force) < _STATE_BOUND).all(axis=1)
        lost[failed] = True
        if lost.any():
            self._state[lost] = old[lost]
            self._tip[lost] = self._tips(old[lost])
            self._force[lost] = 0.0
        self._state[skip] = old[skip]  # rows being reset keep their state (then reset)
        with np.errstate(invalid="ignore"):
            runaway = np.abs(self._state[:, 2:]).max(axis=1) > self.max_rate
        self._task_obs(self._state, self._tip, self._force, self._obs)
        r = self._task_reward(self._tip, self._force, tau)
        live = ~skip
        self._rewards[live] = r[live]
        diverged = (lost | runaway) & live
        self._terminations[live] = diverged[live]
        self._steps[live] += 1
        self._truncations[live] = self._steps[live] >= self.max_episode_steps
        if diverged.any():
            return {"diverged": diverged, "_diverged": diverged.copy()}
        return None

    def _tips(self, states):
        """Tip positions (m) of rows ``states`` (k, 4)."""
        l1, l2 = self.arm.lengths
        q1, q12 = states[:, 0], states[:, 0] + states[:, 1]
        return np.stack([l1 * np.cos(q1) + l2 * np.cos(q12), l1 * np.sin(q1) + l2 * np.sin(q12)], 1)


class _ArmSingle(Env):
    """One env of a task: a vector env of one, unwrapped to Gymnasium's single-env API."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}
    _vector_cls: type = _ArmVector

    def __init__(self, render_mode: str | None = None, **kwargs: Any):
        self._v = self._vector_cls(
            num_envs=1, max_episode_steps=2**62, autoreset_mode=AutoresetMode.DISABLED,
            render_mode=render_mode, **kwargs,
        )
        self.render_mode = self._v.render_mode
        self.metadata = dict(self.metadata, render_fps=self._v.metadata["render_fps"])
        self.observation_space = self._v.single_observation_space
        self.action_space = self._v.single_action_space

    @property
    def arm(self) -> Arm:
        """The arm."""
        return self._v.arm

    @property
    def state(self) -> np.ndarray:
        """``(q1, q2, q̇1, q̇2)`` (rad, rad/s)."""
        return self._v._state[0].copy()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._v._rngs[0] = self.np_random
        obs, _ = self._v.reset(options=options)
        return obs[0], {}

    def step(self, action):
        a = real_float64(action, "action").reshape(1, 2)
        self._v._autoreset_envs[:] = False
        obs, r, term, trunc, infos = self._v.step(a)
        info = {"diverged": True} if "diverged" in infos else {}
        return obs[0], float(r[0]), bool(term[0]), False, info

    def render(self) -> np.ndarray | None:
        """The current state as a ``(500, 500, 3)`` uint8 RGB image (``render_mode=
        "rgb_array"``); see the vector env's ``render``."""
        if self.render_mode is None:
            warn_no_render_mode(self)
            return None
        return self._v.render()[0]


class ReachVectorEnv(_Reach, _ArmVector):
    """``num_envs`` reaching tasks stepped together (see the module docstring)."""

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int = 200,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        arm: Arm | str | None = None,
        dt: float = 0.02,
        integrator: str = "rk4",
        max_torque: float | None = None,
        effort: float = 1e-3,
        copy: bool = True,
        render_mode: str | None = None,
        max_rate: float = 100.0,
    ):
        self._configure(arm, dt, integrator, max_torque, effort, max_rate)
        self._init_arrays(num_envs, autoreset_mode, copy, max_episode_steps, render_mode)


class WallPushVectorEnv(_WallPush, _ArmVector):
    """``num_envs`` wall-pushing tasks stepped together (see the module docstring)."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 100}  # 1 / default dt

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int = 300,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        arm: Arm | str | None = None,
        dt: float = 0.01,
        integrator: str = "rk4",
        max_torque: float | None = None,
        effort: float = 1e-3,
        wall_x: float = 1.2,
        wall_stiffness: float = 1e4,
        wall_damping: float = 200.0,
        force_range: tuple[float, float] = (5.0, 20.0),
        copy: bool = True,
        render_mode: str | None = None,
        max_rate: float = 100.0,
    ):
        self._configure(arm, dt, integrator, max_torque, effort, max_rate)
        self._configure_wall(wall_x, wall_stiffness, wall_damping, force_range)
        self._init_arrays(num_envs, autoreset_mode, copy, max_episode_steps, render_mode)


class ReachEnv(_ArmSingle):
    """One reaching task (``gymnasium.make("elbow/Reach-v0", arm=..., dt=...)``)."""

    _vector_cls = ReachVectorEnv


class WallPushEnv(_ArmSingle):
    """One wall-pushing task (``gymnasium.make("elbow/WallPush-v0", arm=..., dt=...)``)."""

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 100}  # 1 / default dt

    _vector_cls = WallPushVectorEnv
