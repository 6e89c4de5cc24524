"""Record a trace of Gymnasium's own Acrobot-v1, the oracle of crates/elbow/tests/gymnasium.rs.

Run once with the real package (the versions the fixture names):

    python3 -m venv /tmp/gymvenv && /tmp/gymvenv/bin/pip install gymnasium==1.4.0 numpy==2.4.6
    /tmp/gymvenv/bin/python validation/gymnasium/acrobot_trace.py > crates/elbow/tests/data/gymnasium_acrobot_trace.txt

Format (text, one record a line, `#` starts a comment): a `run <book_or_nips> <seed> <steps>`
line, then `reset θ1 θ2 θ̇1 θ̇2` (the state after `reset(seed=seed)`), then one
`step <action> θ1 θ2 θ̇1 θ̇2 <terminated> o0 .. o5` line per step: the state after the step
(float64) and the observation (float32), each number as Python's `repr`, the shortest
decimal that reads back to the same bits. Actions come from `numpy.random.default_rng(seed)`,
so the run explores all three torques; stepping goes on after a termination (the unwrapped
env allows it), so the trace also covers the states beyond the goal.
"""

from __future__ import annotations

import sys

import gymnasium
import numpy as np
from gymnasium.envs.classic_control.acrobot import AcrobotEnv


def run(book_or_nips: str, seed: int, steps: int) -> list[str]:
    env = AcrobotEnv()
    env.book_or_nips = book_or_nips
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    lines = [f"run {book_or_nips} {seed} {steps}",
             "reset " + " ".join(repr(float(x)) for x in env.state)]
    for _ in range(steps):
        a = int(rng.integers(0, 3))
        obs, _, terminated, _, _ = env.step(a)
        state = " ".join(repr(float(x)) for x in env.state)
        ob = " ".join(repr(float(np.float32(x))) for x in obs)
        lines.append(f"step {a} {state} {int(terminated)} {ob}")
    return lines


def main() -> None:
    out = [f"# Gymnasium {gymnasium.__version__}, NumPy {np.__version__}: "
           "validation/gymnasium/acrobot_trace.py"]
    out += run("book", 0, 200)
    out += run("nips", 7, 50)
    sys.stdout.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
