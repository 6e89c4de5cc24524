"""``elbow/Acrobot-v1``: Gymnasium's ``Acrobot-v1`` with its dynamics in Rust.

The same task, parameters and floating-point results as
``gymnasium.envs.classic_control.acrobot.AcrobotEnv``: Sutton and Barto's "book" dynamics
(``book_or_nips="nips"`` for the paper's), one RK4 step of ``dt = 0.2`` s per action,
angles wrapped to [-pi, pi], rates clipped to ±4π and ±9π rad/s, observation
``(cos θ1, sin θ1, cos θ2, sin θ2, θ̇1, θ̇2)`` (float32), actions {0, 1, 2} = torque
{-1, 0, +1} N·m on joint 2, reward -1 per step until the tip rises one link length above the
base (then 0 and terminated), 500-step truncation (the registry's ``max_episode_steps``).
``reset`` draws the state from ``np_random.uniform(-0.1, 0.1, 4)`` exactly as Gymnasium does,
so the same seed gives the same episode. θ1 is measured from the hanging-down vertical.
"""

from __future__ import annotations

from math import pi
from typing import Any

import numpy as np
from gymnasium import Env, spaces
from gymnasium.envs.classic_control import utils
from gymnasium.vector import AutoresetMode
from gymnasium.vector.utils import batch_space

from elbow._elbow import AcrobotDynamics, render_arms
from elbow.envs._render import RENDER_MODES, SCREEN_DIM, check_render_mode, warn_no_render_mode
from elbow.envs._vector import BatchedVectorEnv

# The native int64 dtype: actions of exactly this dtype (and C order) need no conversion.
_NATIVE_INT64 = np.dtype(np.int64)


class _Settings:
    """Gymnasium's ``AcrobotEnv`` class attributes (the same names and values)."""

    LINK_LENGTH_1 = 1.0  # [m]
    LINK_LENGTH_2 = 1.0  # [m]
    LINK_MASS_1 = 1.0  # [kg]
    LINK_MASS_2 = 1.0  # [kg]
    LINK_COM_POS_1 = 0.5  # [m]
    LINK_COM_POS_2 = 0.5  # [m]
    LINK_MOI = 1.0  # [kg m^2] about each centre of mass
    MAX_VEL_1 = 4 * pi  # [rad/s]
    MAX_VEL_2 = 9 * pi  # [rad/s]
    AVAIL_TORQUE = [-1.0, 0.0, +1]  # [N m] per action
    GRAVITY = 9.8  # [m/s^2]

    def _dynamics(self, dt: float, book_or_nips: str, fast: bool = False) -> AcrobotDynamics:
        if book_or_nips not in ("book", "nips"):
            raise ValueError(f"book_or_nips must be 'book' or 'nips', got {book_or_nips!r}")
        return AcrobotDynamics(
            float(self.LINK_MASS_1),
            float(self.LINK_MASS_2),
            float(self.LINK_LENGTH_1),
            float(self.LINK_COM_POS_1),
            float(self.LINK_COM_POS_2),
            float(self.LINK_MOI),
            float(self.LINK_MOI),
            float(self.GRAVITY),
            float(self.MAX_VEL_1),
            float(self.MAX_VEL_2),
            float(dt),
            book_or_nips == "book",
            [float(t) for t in self.AVAIL_TORQUE],
            fast=bool(fast),
        )

    def _frames(self, states: np.ndarray) -> np.ndarray:
        """Frames ``(N, 500, 500, 3)`` uint8 of states ``(N, 4)``, drawn as Gymnasium's
        Acrobot draws them: the base at the centre, ``LINK_LENGTH_1 + LINK_LENGTH_2 + 0.2`` m
        to each edge, y up, a line at the goal height 1 m; joint 1 (passive) as a dashed ring."""
        th = np.asarray(states, dtype=np.float64).reshape(-1, 4)
        # Gymnasium's θ1 is from the downward vertical; elbow's q1 from +x.
        q = np.stack([th[:, 0] - pi / 2, th[:, 1]], axis=1)
        l1, l2 = float(self.LINK_LENGTH_1), float(self.LINK_LENGTH_2)
        return render_arms(
            (l1, l2), (False, True), q, (SCREEN_DIM, SCREEN_DIM), l1 + l2 + 0.2, goal_y=1.0
        )

    def _spaces(self) -> tuple[spaces.Box, spaces.Discrete]:
        high = np.array([1.0, 1.0, 1.0, 1.0, self.MAX_VEL_1, self.MAX_VEL_2], dtype=np.float32)
        return spaces.Box(low=-high, high=high, dtype=np.float32), spaces.Discrete(3)


def _reset_obs(s: np.ndarray) -> np.ndarray:
    """``AcrobotEnv._get_ob`` of a freshly reset (float32) state, with NumPy's float32 trig
    as Gymnasium computes it."""
    return np.array(
        [np.cos(s[0]), np.sin(s[0]), np.cos(s[1]), np.sin(s[1]), s[2], s[3]], dtype=np.float32
    )


def _reset_obs_rows(s: np.ndarray) -> np.ndarray:
    """``_reset_obs`` of each row of ``s`` (k, 4) float32 at once: the same float32 values
    (NumPy's float32 ``sin``/``cos`` loops give each element the same result whatever the
    array's length or layout; tested against ``_reset_obs`` row by row)."""
    out = np.empty((s.shape[0], 6), dtype=np.float32)
    np.cos(s[:, :2], out=out[:, 0:4:2])  # cos θ1, cos θ2
    np.sin(s[:, :2], out=out[:, 1:4:2])  # sin θ1, sin θ2
    out[:, 4:] = s[:, 2:]
    return out


class AcrobotEnv(_Settings, Env):
    """One acrobot, Gymnasium's ``Acrobot-v1`` task (see the module docstring).

    ``dt`` (s) and ``book_or_nips`` may be given to the constructor (``gymnasium.make(...,
    dt=0.1)``) or set on the unwrapped env, as Gymnasium's documentation shows.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 15}

    def __init__(
        self, render_mode: str | None = None, book_or_nips: str = "book", dt: float = 0.2
    ):
        self.render_mode = check_render_mode(render_mode)
        self._dt = float(dt)
        self._book_or_nips = book_or_nips
        self._dyn = self._dynamics(self._dt, book_or_nips)
        self.observation_space, self.action_space = self._spaces()
        self._s: list[float] | None = None

    @property
    def dt(self) -> float:
        """Time step of one action (s)."""
        return self._dt

    @dt.setter
    def dt(self, value: float) -> None:
        self._dyn = self._dynamics(value, self._book_or_nips)
        self._dt = float(value)

    @property
    def book_or_nips(self) -> str:
        """``"book"`` (Sutton and Barto's equations, the default) or ``"nips"``."""
        return self._book_or_nips

    @book_or_nips.setter
    def book_or_nips(self, value: str) -> None:
        self._dyn = self._dynamics(self._dt, value)
        self._book_or_nips = value

    @property
    def state(self) -> np.ndarray | None:
        """``(θ1, θ2, θ̇1, θ̇2)`` (rad, rad/s), float64, or None before the first reset."""
        return None if self._s is None else np.array(self._s, dtype=np.float64)

    @state.setter
    def state(self, value: Any) -> None:
        self._s = None if value is None else [float(v) for v in np.asarray(value).reshape(4)]

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        low, high = utils.maybe_parse_reset_bounds(options, -0.1, 0.1)
        s = self.np_random.uniform(low=low, high=high, size=(4,)).astype(np.float32)
        self._s = s.tolist()
        return _reset_obs(s), {}

    def step(self, a):
        if self._s is None:
            raise RuntimeError("Call reset before using AcrobotEnv object.")
        ob, self._s, terminated = self._dyn.step(self._s, a)
        return ob, (0.0 if terminated else -1.0), terminated, False, {}

    def render(self) -> np.ndarray | None:
        """The current state as an ``(500, 500, 3)`` uint8 RGB image (``render_mode=
        "rgb_array"``), or None before the first reset (as Gymnasium's Acrobot)."""
        if self.render_mode is None:
            warn_no_render_mode(self)
            return None
        if self._s is None:
            return None
        return self._frames(np.array([self._s]))[0]


class AcrobotVectorEnv(_Settings, BatchedVectorEnv):
    """``num_envs`` acrobots stepped together in one Rust call (GIL released, two threads
    above 1024 envs), writing into preallocated arrays.

    Equal, env by env, to ``SyncVectorEnv`` over ``gymnasium.make("Acrobot-v1")`` with the
    same seeds and actions. ``autoreset_mode``: ``AutoresetMode.NEXT_STEP`` (default),
    ``SAME_STEP`` or ``DISABLED`` (or their names). ``copy=False`` returns the internal
    observation array itself (overwritten by the next step).

    ``fast=True`` trades the last bits for speed: the same equations with the library's
    vectorised ``sin_cos`` (within an ulp or two of libm's) and ``x*x`` for ``x**2``, several
    envs per SIMD instruction. Observations then agree with Gymnasium's to float32 rounding
    until chaotic motion amplifies the difference; episodes are no longer bit-identical.
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 15}

    def __init__(
        self,
        num_envs: int = 1,
        max_episode_steps: int = 500,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        book_or_nips: str = "book",
        dt: float = 0.2,
        copy: bool = True,
        fast: bool = False,
        render_mode: str | None = None,
    ):
        self.render_mode = check_render_mode(render_mode)
        self._setup(num_envs, autoreset_mode, copy)
        self.book_or_nips = book_or_nips
        self.dt = float(dt)
        self.fast = bool(fast)
        self._dyn = self._dynamics(self.dt, book_or_nips, self.fast)
        self.max_episode_steps = self._check_episode_steps(max_episode_steps)
        self.single_observation_space, self.single_action_space = self._spaces()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        n = self.num_envs
        self._state = np.zeros((n, 4), dtype=np.float64)
        self._obs = np.zeros((n, 6), dtype=np.float32)

    def _reset_rows(self, idx: np.ndarray, options: dict | None) -> None:
        low, high = utils.maybe_parse_reset_bounds(options, -0.1, 0.1)
        rngs = self._rngs
        # Each env draws from its own generator, as Gymnasium's reset does. One or two rows
        # are quickest one by one; more at once (a loop cost ~4 µs per row, this ~1.5 µs).
        if len(idx) <= 2:
            for i in idx:
                s = (rngs[i] or self._new_rng(i)).uniform(low=low, high=high, size=(4,))
                s = s.astype(np.float32)
                self._state[i] = s
                self._obs[i] = _reset_obs(s)
            return
        s = np.array(
            [(rngs[i] or self._new_rng(i)).uniform(low=low, high=high, size=(4,)) for i in idx],
            dtype=np.float32,
        ).reshape(len(idx), 4)
        self._state[idx] = s
        self._obs[idx] = _reset_obs_rows(s)

    def _check_actions(self, actions: Any) -> np.ndarray:
        a = np.asarray(actions)
        if a.shape != (self.num_envs,):
            raise ValueError(f"actions must have shape ({self.num_envs},), got {a.shape}")
        # The step reads one C-contiguous native int64 array. The common case (already
        # one) is told by identity and a flag, which costs far less per step than a
        # conversion call that would return the same array.
        if a.dtype is _NATIVE_INT64 and a.flags.c_contiguous:
            return a
        if a.dtype != np.int64:
            if not np.issubdtype(a.dtype, np.integer):
                raise ValueError(f"actions must be integers 0, 1 or 2, got dtype {a.dtype}")
            a = a.astype(np.int64)
        # Any strides or byte order.
        return np.ascontiguousarray(a, dtype=np.int64)

    def _advance(self, a: np.ndarray, skip: np.ndarray) -> None:
        self._dyn.vec_step(
            self._state,
            a,
            skip,
            self._obs,
            self._rewards,
            self._terminations,
            self._truncations,
            self._steps,
            self.max_episode_steps,
        )

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One ``(500, 500, 3)`` uint8 frame per env (``render_mode="rgb_array"``), as
        ``SyncVectorEnv.render`` returns its envs' frames; drawn in one call, in parallel."""
        if self.render_mode is None:
            warn_no_render_mode(self)
            return None
        return tuple(self._frames(self._state))

    @property
    def state(self) -> np.ndarray:
        """The envs' states ``(N, 4)``: θ1, θ2, θ̇1, θ̇2 (rad, rad/s). A view: writable."""
        return self._state
