"""Env steps per second: Gymnasium's Acrobot-v1, EnvPool's, and elbow's, in one run.

    python benches/python/envs.py [--seconds S] [--markdown]

Times, on this machine and in this one process:
- Gymnasium ``Acrobot-v1``: one env (``gymnasium.make``, with its wrappers), and
  ``SyncVectorEnv`` over 16 of them;
- EnvPool ``Acrobot-v1`` (when ``import envpool`` works) at 16, 256 and 4096 envs, sync mode;
- ``elbow/Acrobot-v1`` vectorised (``gymnasium.make_vec(..., vectorization_mode=
  "vector_entry_point")``) at 1, 16, 256 and 4096 envs (bit-identical to Gymnasium), with
  ``fast=True`` at 256 and 4096, and its single env's ``step()`` (µs), made and unwrapped;
- ``elbow.forward_dynamics`` on 1e6 states against the library's own batch loop;
- ``render()`` with ``render_mode="rgb_array"`` (500×500 frames): elbow's single env, its
  vector env of 16 (16 frames per call), and Gymnasium's Acrobot (pygame) when installed.

Every configuration steps random actions, resets as its API requires, and runs for at least
``--seconds`` of wall time after a warm-up. Steps per second count env steps (a vector step
of N envs is N). Ratios are against the best Gymnasium and the best EnvPool number.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np

import elbow


def rate(step, n_envs: int, seconds: float) -> float:
    """Env steps per second of `step()` (one call = n_envs env steps)."""
    for _ in range(3):
        step()
    k, t0 = 0, time.perf_counter()
    while True:
        for _ in range(16):
            step()
        k += 16
        dt = time.perf_counter() - t0
        if dt >= seconds:
            return k * n_envs / dt


def gym_single(seconds: float) -> float:
    env = gym.make("Acrobot-v1")
    env.reset(seed=0)
    acts = np.random.default_rng(0).integers(3, size=4096)
    i = [0]

    def step():
        i[0] = (i[0] + 1) % 4096
        _, _, te, tr, _ = env.step(int(acts[i[0]]))
        if te or tr:
            env.reset()

    return rate(step, 1, seconds)


def vec_rate(env, n: int, seconds: float) -> float:
    env.reset(seed=0)
    acts = np.random.default_rng(0).integers(3, size=(64, n))
    i = [0]

    def step():
        i[0] = (i[0] + 1) % 64
        env.step(acts[i[0]])

    return rate(step, n, seconds)


def envpool_rate(n: int, seconds: float) -> float | None:
    try:
        import envpool
    except ImportError:
        return None
    env = envpool.make_gymnasium("Acrobot-v1", num_envs=n, batch_size=n, seed=0)
    env.reset()
    acts = np.random.default_rng(0).integers(3, size=(64, n)).astype(np.int32)
    i = [0]

    def step():
        i[0] = (i[0] + 1) % 64
        env.step(acts[i[0]])

    return rate(step, n, seconds)


def single_step_us(env, seconds: float) -> float:
    env.reset(seed=0)

    def step():
        _, _, te, tr, _ = env.step(1)
        if te or tr:
            env.reset()

    return 1e6 / rate(step, 1, seconds)


def render_ms(env, seconds: float) -> float:
    """Milliseconds per ``render()`` call, in a state a few random steps after a reset."""
    env.reset(seed=0)
    for _ in range(5):
        env.step(env.action_space.sample())
    return 1e3 / rate(env.render, 1, seconds)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="wall time per configuration")
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    a = ap.parse_args()
    s = a.seconds
    rows: list[tuple[str, int, float]] = []
    rows.append(("Gymnasium Acrobot-v1 (make)", 1, gym_single(s)))
    rows.append(("Gymnasium SyncVectorEnv", 16,
                 vec_rate(gym.make_vec("Acrobot-v1", num_envs=16, vectorization_mode="sync"),
                          16, s)))
    for n in (16, 256, 4096):
        r = envpool_rate(n, s)
        if r is not None:
            rows.append(("EnvPool Acrobot-v1", n, r))
    for n in (1, 16, 256, 4096):
        env = gym.make_vec("elbow/Acrobot-v1", num_envs=n, vectorization_mode="vector_entry_point")
        rows.append(("elbow/Acrobot-v1 vector", n, vec_rate(env, n, s)))
    for n in (256, 4096):
        env = gym.make_vec("elbow/Acrobot-v1", num_envs=n, vectorization_mode="vector_entry_point",
                           fast=True)
        rows.append(("elbow/Acrobot-v1 vector fast=True", n, vec_rate(env, n, s)))
    best_gym = max(r for name, _, r in rows if name.startswith("Gymnasium"))
    pools = [r for name, _, r in rows if name.startswith("EnvPool")]
    best_pool = max(pools) if pools else None
    made = single_step_us(gym.make("elbow/Acrobot-v1"), s)
    bare = single_step_us(gym.make("elbow/Acrobot-v1").unwrapped, s)
    gym_bare = single_step_us(gym.make("Acrobot-v1").unwrapped, s)

    # The Python layer's cost on 1e6 states: elbow.forward_dynamics against the batch loop.
    arm = elbow.Arm()
    n = 1_000_000
    rng = np.random.default_rng(0)
    q, qd, tau = (rng.uniform(-3, 3, (n, 2)) for _ in range(3))
    elbow.forward_dynamics(arm, q, qd, tau)
    t = []
    for _ in range(7):
        t0 = time.perf_counter()
        elbow.forward_dynamics(arm, q, qd, tau)
        t.append(time.perf_counter() - t0)
    py_fd = sorted(t)[3]
    rust_fd = elbow._elbow._bench_batch_forward_dynamics(arm, n, 7)

    renders = [("elbow/Acrobot-v1", render_ms(gym.make("elbow/Acrobot-v1", render_mode="rgb_array"), s)),
               ("elbow/WallPush-v0", render_ms(gym.make("elbow/WallPush-v0", render_mode="rgb_array"), s)),
               ("elbow/Acrobot-v1 vector, 16 frames", render_ms(gym.make_vec(
                   "elbow/Acrobot-v1", num_envs=16, vectorization_mode="vector_entry_point",
                   render_mode="rgb_array"), s))]
    try:
        import pygame  # noqa: F401

        renders.append(("Gymnasium Acrobot-v1 (pygame)",
                        render_ms(gym.make("Acrobot-v1", render_mode="rgb_array"), s)))
    except ImportError:
        pass

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"# {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"load average {load:.1f}, {s:g} s per configuration")
    if a.markdown:
        print("| configuration | envs | env steps/s | × best Gymnasium | × best EnvPool |")
        print("|---|---:|---:|---:|---:|")
    else:
        print(f"{'configuration':<34} {'envs':>5} {'env steps/s':>14} {'x Gym':>8} {'x EnvPool':>10}")
    for name, n_envs, r in rows:
        xp = f"{r / best_pool:.2f}" if best_pool else "-"
        if a.markdown:
            print(f"| {name} | {n_envs} | {r:,.0f} | {r / best_gym:.1f} | {xp} |")
        else:
            print(f"{name:<34} {n_envs:>5} {r:>14,.0f} {r / best_gym:>8.1f} {xp:>10}")
    print()
    print(f"single env step(): elbow made {made:.2f} µs, elbow unwrapped {bare:.2f} µs, "
          f"Gymnasium unwrapped {gym_bare:.2f} µs")
    print(f"forward_dynamics on 1e6 states: Python call {py_fd * 1e3:.2f} ms, "
          f"Rust batch loop (1 thread) {rust_fd * 1e3:.2f} ms, ratio {py_fd / rust_fd:.2f}")
    print("render() rgb_array 500x500: " + ", ".join(f"{k} {v:.2f} ms" for k, v in renders))
    if best_pool is None:
        print("EnvPool: not installed (pip install envpool)")


if __name__ == "__main__":
    main()
