"""What the vectorised environments share: seeding and autoreset as Gymnasium defines them."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv


def autoreset_mode(mode: AutoresetMode | str) -> AutoresetMode:
    """An ``AutoresetMode`` from itself or its name (``"NextStep"``/``"next_step"``/...)."""
    if isinstance(mode, AutoresetMode):
        return mode
    if isinstance(mode, str):
        key = mode.replace("_", "").replace("-", "").lower()
        for m in AutoresetMode:
            if key in (m.value.replace("_", "").lower(), m.name.replace("_", "").lower()):
                return m
    raise ValueError(
        f"autoreset_mode must be an AutoresetMode or one of "
        f"{[m.value for m in AutoresetMode]}, got {mode!r}"
    )


class BatchedVectorEnv(VectorEnv):
    """A VectorEnv whose N envs live in preallocated arrays and step in one call.

    Subclasses set ``single_observation_space``/``single_action_space`` and the arrays
    ``_obs``, ``_rewards``, ``_terminations``, ``_truncations``, ``_steps``, and implement
    ``_advance(actions, skip)`` (step every row not in ``skip``) and ``_reset_rows(idx, rngs,
    options)`` (reset rows ``idx`` with their generators, writing their observations).

    Seeding as Gymnasium's ``SyncVectorEnv``: ``reset(seed=s)`` seeds env i with ``s + i``
    (or a list of seeds); each env keeps its own ``np.random.Generator`` (``np_random``).
    Autoreset: ``NEXT_STEP`` (default), ``SAME_STEP`` (final observation in
    ``info["final_obs"]``) or ``DISABLED``. ``step`` before the first ``reset`` raises
    Gymnasium's ``ResetNeeded``. ``_advance`` may return a dict of per-env infos (arrays of
    length N, each with its ``_key`` mask), merged into ``step``'s infos.
    """

    def _check_episode_steps(self, max_episode_steps: Any) -> int:
        """``max_episode_steps`` as a positive int (ValueError otherwise)."""
        if isinstance(max_episode_steps, (bool, np.bool_)) or not isinstance(
            max_episode_steps, (int, np.integer)
        ) or max_episode_steps < 1:
            raise ValueError(
                f"max_episode_steps must be a positive integer, got {max_episode_steps!r}"
            )
        return int(max_episode_steps)

    def _setup(self, num_envs: int, mode: AutoresetMode | str, copy: bool) -> None:
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        self.num_envs = int(num_envs)
        self.autoreset_mode = autoreset_mode(mode)
        self.metadata = dict(self.metadata, autoreset_mode=self.autoreset_mode)
        self.copy = copy
        n = self.num_envs
        self._rewards = np.zeros(n, dtype=np.float64)
        self._terminations = np.zeros(n, dtype=np.bool_)
        self._truncations = np.zeros(n, dtype=np.bool_)
        self._autoreset_envs = np.zeros(n, dtype=np.bool_)
        self._no_skip = np.zeros(n, dtype=np.bool_)
        self._steps = np.zeros(n, dtype=np.int64)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._needs_reset = True

    @property
    def np_randoms(self) -> list[np.random.Generator | None]:
        """Each env's random generator (None until its first reset)."""
        return list(self._rngs)

    def _seed(self, idx: np.ndarray, seed: int | list[int | None] | None) -> None:
        n = self.num_envs
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(
                    f"If seeds are passed as a list the length must match num_envs={n} "
                    f"but got length={len(seeds)}."
                )
        for i in idx:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])

    def _new_rng(self, i: int) -> np.random.Generator:
        """Env ``i``'s generator, made from fresh entropy: its first reset had no seed."""
        self._rngs[i], _ = seeding.np_random(None)
        return self._rngs[i]

    def reset(
        self,
        *,
        seed: int | list[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        options = dict(options) if options else {}
        mask = options.pop("reset_mask", None)
        if mask is None:
            idx = np.arange(self.num_envs)
        else:
            if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_:
                raise TypeError("`options['reset_mask']` must be a numpy array of dtype bool")
            if mask.shape != (self.num_envs,):
                raise ValueError(
                    f"`options['reset_mask']` must have shape `({self.num_envs},)`, got {mask.shape}"
                )
            if not mask.any():
                raise ValueError("`options['reset_mask']` must contain at least one True value")
            idx = np.flatnonzero(mask)
        self._seed(idx, seed)
        self._reset_rows(idx, options or None)
        self._rewards[idx] = 0.0
        self._terminations[idx] = False
        self._truncations[idx] = False
        self._autoreset_envs[idx] = False
        self._steps[idx] = 0
        self._needs_reset = False
        return (self._obs.copy() if self.copy else self._obs), {}

    def _check_actions(self, actions: Any) -> np.ndarray:
        raise NotImplementedError

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self._needs_reset:
            raise ResetNeeded("Cannot call `step` before calling `reset` on the vector env")
        a = self._check_actions(actions)
        infos: dict[str, Any] = {}
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            skip = self._autoreset_envs
            if extra := self._advance(a, skip):
                infos.update(extra)
            idx = np.flatnonzero(skip)
            if idx.size:
                self._reset_rows(idx, None)
                self._rewards[idx] = 0.0
                self._terminations[idx] = False
                self._truncations[idx] = False
                self._steps[idx] = 0
            np.logical_or(self._terminations, self._truncations, out=self._autoreset_envs)
        elif self.autoreset_mode == AutoresetMode.SAME_STEP:
            if extra := self._advance(a, self._no_skip):
                infos.update(extra)
            idx = np.flatnonzero(self._terminations | self._truncations)
            if idx.size:
                final = self._obs[idx].copy()
                for j, i in enumerate(idx):
                    infos = self._add_info(infos, {"final_obs": final[j], "final_info": {}}, i)
                self._reset_rows(idx, None)
                self._steps[idx] = 0
        else:  # DISABLED: the caller resets with options={"reset_mask": ...}
            if self._autoreset_envs.any():
                raise RuntimeError(
                    "autoreset is disabled and some envs are done: reset them with "
                    "reset(options={'reset_mask': mask}) first"
                )
            if extra := self._advance(a, self._no_skip):
                infos.update(extra)
            np.logical_or(self._terminations, self._truncations, out=self._autoreset_envs)
        return (
            self._obs.copy() if self.copy else self._obs,
            self._rewards.copy(),
            self._terminations.copy(),
            self._truncations.copy(),
            infos,
        )
