#!/usr/bin/env python3
"""Drake's acrobot with Drake's Spong swing-up controller, side by side with elbow's.

    pip install drake numpy
    cargo build --release -p elbow-cli
    python3 validation/drake_acrobot.py [--elbow target/release/elbow] [--duration 10]

Both start from Drake's `run_swing_up.cc` state (θ1 = 0.1 from hanging, θ2 = −0.1,
θ̇2 = 0.02; in elbow q1 = θ1 − π/2), with Drake's default parameters (the `spong` links with
0.1 N m s/rad joint damping), the 20 N m elbow limit, Drake's gains (k_e = 5, k_p = 50,
k_d = 5, LQR Q = diag(10, 10, 1, 1), R = 1, hand-over at xᵀSx < 1e3), and tight integrator
tolerances on both sides (Drake: RK45 with accuracy 1e-12; elbow: dopri45 with
rtol = atol = 1e-12). It prints the largest state difference over the first seconds, while
the motion is not yet chaotic and before the hand-over to the LQR (elbow decides that switch
once per step, Drake at every integrator stage, so the paths part there), and the time at
which each balances (within 1e-2 rad of upright and still from then on). Exits non-zero if the early difference exceeds 1e-6 or
either fails to balance.
"""
import argparse
import csv
import json
import math
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

THETA0 = (0.1, -0.1, 0.0, 0.02)
SCENARIO = """name = "drake-acrobot"
duration = {duration!r}
dt = {dt!r}
integrator = "dopri45"
rtol = 1e-12
atol = 1e-12
[arm]
gravity = 9.81
friction = [0.1, 0.1]
torque_limit = [20.0, 20.0]
actuated = [false, true]
[arm.link1]
mass = 1.0
length = 1.0
com = 0.5
inertia = 0.083
[arm.link2]
mass = 1.0
length = 2.0
com = 1.0
inertia = 0.33
[initial]
q = [{q1!r}, {q2!r}]
qd = [{qd1!r}, {qd2!r}]
[controller]
kind = "swing_up"
"""


def drake_run(duration, dt):
    from pydrake.examples import AcrobotPlant, AcrobotSpongController
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import LogVectorOutput

    builder = DiagramBuilder()
    plant = builder.AddSystem(AcrobotPlant())
    ctl = builder.AddSystem(AcrobotSpongController())
    builder.Connect(plant.get_output_port(0), ctl.get_input_port(0))
    builder.Connect(ctl.get_output_port(0), plant.get_input_port(0))
    log = LogVectorOutput(plant.get_output_port(0), builder, publish_period=dt)
    diagram = builder.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    ctx.SetContinuousState(list(THETA0))
    integ = sim.get_mutable_integrator()
    integ.set_target_accuracy(1e-12)
    sim.Initialize()
    sim.AdvanceTo(duration)
    data = log.FindLog(ctx)
    t = data.sample_times()
    x = data.data().T.copy()
    x[:, 0] -= math.pi / 2  # θ1 from hanging → q1 from +x
    return t, x


def elbow_run(binary, duration, dt):
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="elbow-drake-"))
    sc = tmp / "drake-acrobot.toml"
    q1 = THETA0[0] - math.pi / 2
    sc.write_text(SCENARIO.format(duration=duration, dt=dt, q1=q1, q2=THETA0[1], qd1=THETA0[2], qd2=THETA0[3]))
    done = subprocess.run(
        [binary, "simulate", str(sc), "--out", str(tmp / "out"), "--no-plots", "--quiet", "--json"],
        check=True,
        capture_output=True,
    )
    summary = json.loads(done.stdout)
    with open(tmp / "out" / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["t"]) for r in rows])
    x = np.array([[float(r[k]) for k in ("q1", "q2", "qd1", "qd2")] for r in rows])
    return t, x, summary


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def balanced_from(t, x, tol=1e-2):
    """The first time after which the arm stays within tol rad of upright and nearly still."""
    err = np.maximum(np.abs(wrap(x[:, 0] - math.pi / 2)), np.abs(wrap(x[:, 1])))
    still = np.maximum(np.abs(x[:, 2]), np.abs(x[:, 3])) < 0.1
    good = (err < tol) & still
    if not good[-1]:
        return None
    bad = np.nonzero(~good)[0]
    return float(t[bad[-1] + 1]) if len(bad) else float(t[0])


def compare(binary, duration=10.0, early_s=1.0, dt=1e-3):
    """(largest state difference up to early_s, [(s, difference up to s)], balanced-from Drake,
    elbow). Elbow's is its summary's `balance.held_from`, checked here against the same rule
    applied to its CSV."""
    td, xd = drake_run(duration, dt)
    te, xe, summary = elbow_run(binary, duration, dt)
    held = summary["balance"]["held_from"]
    assert held == balanced_from(te, xe), f"summary says {held}, the CSV {balanced_from(te, xe)}"
    n = min(len(td), len(te))
    assert np.allclose(td[:n], te[:n], atol=1e-9), "sample times differ"
    diff = np.max(np.abs(xd[:n] - xe[:n]), axis=1)
    early = float(diff[td[:n] <= early_s].max())
    upto = [(s, float(diff[td[:n] <= s].max())) for s in (0.5, 1.0, 2.0, 3.0, 5.0, duration)]
    return early, upto, balanced_from(td, xd), held


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elbow", default="target/release/elbow")
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--early", type=float, default=1.0, help="seconds compared to 1e-6")
    opts = ap.parse_args()
    early, upto, tb_d, tb_e = compare(opts.elbow, opts.duration, opts.early)
    print(f"largest state difference over the first {opts.early} s: {early:.2e}")
    for s, d in upto:
        print(f"  up to {s:>4} s: {d:.2e}")
    print(f"balanced from: drake {tb_d} s, elbow {tb_e} s")
    ok = early < 1e-6 and tb_d is not None and tb_e is not None
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
