#!/usr/bin/env python3
"""elbow's exact dynamics derivatives against Pinocchio's analytic `computeABADerivatives`.

Run from the repository root in the peers' environment (`bash benches/peers/run_optim.sh`
makes it; by hand: `pip install -r requirements-peers.txt ./crates/elbow-py`):
    python validation/peers_derivatives.py [--elbow target/release/elbow] [--states 50]

For each arm (the default, the Spong acrobot, a lumpy arm with viscous friction, and DFKI's
acrobot as its URDF can hold it), it exports the URDF with `elbow export urdf`, loads it into
Pinocchio and compares at random states ∂q̈/∂q, ∂q̈/∂q̇ and ∂q̈/∂τ = M⁻¹ with elbow's
(`elbow.step_derivatives` with explicit Euler and dt = 1 s is `I + A`, `B` exactly: the rows
of q̈ hold P, V and M⁻¹ of derivatives::dynamics). Pinocchio's ABA has no joint friction, so
the viscous term enters as `τ − b q̇` and `−M⁻¹ diag(b)` in ∂q̈/∂q̇. Prints the largest
difference relative to each matrix's size and exits non-zero above 1e-12.
"""
import argparse
import json
import math
import pathlib
import random
import subprocess
import sys
import tempfile

import numpy as np
import pinocchio as pin

# validation/gymnasium (a folder of reference data) would shadow the real package for
# `import elbow`'s environment registration: drop this script's folder from the path.
sys.path = [p for p in sys.path if pathlib.Path(p or ".").resolve() != pathlib.Path(__file__).resolve().parent]
import elbow  # noqa: E402

LUMPY = """gravity = 9.81
friction = [0.3, 0.12]
[link1]
mass = 2.3
length = 0.9
com = 0.21
inertia = 0.031
[link2]
mass = 0.7
length = 1.4
com = 1.05
inertia = 0.46
"""


def run(binary, *args):
    return subprocess.run([binary, *args], check=True, capture_output=True, text=True).stdout


def dfki_as_exported(binary, tmp):
    """DFKI's acrobot with link 2's (negative) inertia about its COM raised to the 1e-12 its
    URDF writes, so that both sides hold the same model."""
    info = json.loads(run(binary, "info", "--arm", "dfki-acrobot", "--json"))
    l1, l2 = info["link1"], info["link2"]
    text = (f"gravity = {info['gravity']!r}\nactuated = [false, true]\ntorque_limit = [6.0, 6.0]\n"
            f"[link1]\nmass = {l1['mass']!r}\nlength = {l1['length']!r}\ncom = {l1['com']!r}\n"
            f"inertia = {l1['inertia']!r}\n"
            f"[link2]\nmass = {l2['mass']!r}\nlength = {l2['length']!r}\ncom = {l2['com']!r}\ninertia = 1e-12\n")
    p = tmp / "dfki-acrobot-urdf.toml"
    p.write_text(text)
    return p


def worst_difference(binary, arm_spec, tmp, states, rng):
    urdf = tmp / "arm.urdf"
    run(binary, "export", "urdf", "--arm", str(arm_spec), "--out", str(urdf))
    info = json.loads(run(binary, "info", "--arm", str(arm_spec), "--json"))
    arm = elbow.Arm.preset(arm_spec) if arm_spec in elbow.Arm.presets() else elbow.Arm.from_file(arm_spec)
    b = np.array(info["friction"])
    model = pin.buildModelFromUrdf(str(urdf))
    model.gravity.linear = np.array([0.0, 0.0, -info["gravity"]])
    data = model.createData()
    worst = 0.0
    for _ in range(states):
        q = np.array([rng.uniform(-math.pi, math.pi) for _ in range(2)])
        v = np.array([rng.uniform(-4, 4) for _ in range(2)])
        tau = np.array([rng.uniform(-5, 5) for _ in range(2)])
        a, bm = elbow.step_derivatives(arm, np.concatenate([q, v]), tau, 1.0, integrator="euler")
        a = a - np.eye(4)
        P, V, Minv = a[2:, :2], a[2:, 2:], bm[2:, :]
        qp = np.array([math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])])
        pin.computeABADerivatives(model, data, qp, v, tau - b * v)
        mi = np.triu(data.Minv) + np.triu(data.Minv, 1).T
        pp, vp = data.ddq_dq, data.ddq_dv - mi @ np.diag(b)
        for mine, theirs in ((P, pp), (V, vp), (Minv, mi)):
            worst = max(worst, float(np.max(np.abs(mine - theirs)) / max(1.0, np.max(np.abs(theirs)))))
    return worst


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elbow", default="target/release/elbow")
    ap.add_argument("--states", type=int, default=50)
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    opts = ap.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="elbow-peers-deriv-"))
    (tmp / "lumpy.toml").write_text(LUMPY)
    rng = random.Random(11)
    arms = ["default", "spong", str(tmp / "lumpy.toml"), str(dfki_as_exported(opts.elbow, tmp))]
    result = {pathlib.Path(a).stem: worst_difference(opts.elbow, a, tmp, opts.states, rng) for a in arms}
    ok = all(w <= 1e-12 for w in result.values())
    if opts.json:
        print(json.dumps({"max_relative_difference": result, "pass": ok}))
    else:
        for name, w in result.items():
            print(f"{name:>20}: max relative difference of dqdd/dq, dqdd/dqd, M^-1 vs Pinocchio {w:.2e}")
        print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
