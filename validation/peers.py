#!/usr/bin/env python3
"""Cross-check elbow's dynamics against Pinocchio (URDF) and MuJoCo (MJCF).

Run from the repository root after `cargo build --release`:
    pip install pin mujoco
    python3 validation/peers.py [--elbow target/release/elbow]

For each arm (the default, the Spong acrobot, and a lumpy arm with friction), it exports the
URDF and MJCF with `elbow export`, loads them into Pinocchio and MuJoCo, and compares the
mass matrix, the bias forces C(q,qd) qd + g(q) and the forward-dynamics accelerations with
`elbow dynamics --json` at random states. Exits non-zero on any mismatch.
"""
import argparse
import json
import math
import pathlib
import random
import subprocess
import sys
import tempfile

import mujoco
import numpy as np
import pinocchio as pin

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


def elbow(binary, *args):
    out = subprocess.run([binary, *args], check=True, capture_output=True, text=True)
    return out.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elbow", default="target/release/elbow")
    ap.add_argument("--states", type=int, default=25)
    opts = ap.parse_args()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="elbow-peers-"))
    lumpy = tmp / "lumpy.toml"
    lumpy.write_text(LUMPY)
    rng = random.Random(7)
    worst = {"pinocchio": 0.0, "mujoco": 0.0}
    for arm in ["default", "spong", str(lumpy)]:
        urdf, mjcf = tmp / "arm.urdf", tmp / "arm.xml"
        elbow(opts.elbow, "export", "urdf", "--arm", arm, "--out", str(urdf))
        elbow(opts.elbow, "export", "mjcf", "--arm", arm, "--out", str(mjcf))
        info = json.loads(elbow(opts.elbow, "info", "--arm", arm, "--json"))
        friction = np.array(info["friction"])
        pm = pin.buildModelFromUrdf(str(urdf))
        pm.gravity.linear = np.array([0.0, 0.0, -info["gravity"]])
        pd = pm.createData()
        mm = mujoco.MjModel.from_xml_path(str(mjcf))
        md = mujoco.MjData(mm)
        for _ in range(opts.states):
            q = np.array([rng.uniform(-math.pi, math.pi) for _ in range(2)])
            v = np.array([rng.uniform(-4, 4) for _ in range(2)])
            tau = np.array([rng.uniform(-10, 10) for _ in range(2)])
            ref = json.loads(elbow(opts.elbow, "dynamics", *(repr(float(x)) for x in q), *(repr(float(x)) for x in v),
                                   "--tau", *(repr(float(x)) for x in tau), "--arm", arm, "--json"))
            M = np.array(ref["mass_matrix"])
            bias = np.array(ref["coriolis"]) + np.array(ref["gravity"])
            qdd = np.array(ref["qdd"])
            scale = lambda x: max(1.0, float(np.max(np.abs(x))))

            # Pinocchio: continuous joints are parametrised by (cos, sin).
            qp = np.array([math.cos(q[0]), math.sin(q[0]), math.cos(q[1]), math.sin(q[1])])
            Mp = pin.crba(pm, pd, qp)
            Mp = np.triu(Mp) + np.triu(Mp, 1).T
            bp = pin.nonLinearEffects(pm, pd, qp, v)
            # Pinocchio's ABA has no joint damping: add the viscous friction to the torque side.
            ap_ = pin.aba(pm, pd, qp, v, tau - friction * v)
            err_p = max(np.max(np.abs(Mp - M)) / scale(M), np.max(np.abs(bp - bias)) / scale(bias),
                        np.max(np.abs(ap_ - qdd)) / scale(qdd))

            md.qpos[:] = q
            md.qvel[:] = v
            md.ctrl[:] = tau
            mujoco.mj_forward(mm, md)
            Mm = np.zeros((2, 2))
            try:  # MuJoCo >= 4: mj_fullM(m, d, dst); earlier: mj_fullM(m, dst, d.qM)
                mujoco.mj_fullM(mm, md, Mm)
            except TypeError:
                mujoco.mj_fullM(mm, Mm, md.qM)
            err_m = max(np.max(np.abs(Mm - M)) / scale(M), np.max(np.abs(md.qfrc_bias - bias)) / scale(bias),
                        np.max(np.abs(md.qacc - qdd)) / scale(qdd))
            worst["pinocchio"] = max(worst["pinocchio"], err_p)
            worst["mujoco"] = max(worst["mujoco"], err_m)
        print(f"{pathlib.Path(arm).name:>12}: max relative difference  pinocchio {worst['pinocchio']:.2e}  mujoco {worst['mujoco']:.2e}")
    # The exported ixx (1e-6 I) and MuJoCo's own arithmetic leave differences far below 1e-9.
    ok = worst["pinocchio"] < 1e-9 and worst["mujoco"] < 1e-9
    print("PASS" if ok else "FAIL")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
