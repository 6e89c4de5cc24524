#!/usr/bin/env python3
"""DFKI's published double-pendulum model in NumPy, in DFKI's own convention: an independent
implementation to check `elbow dynamics` on an arm with joint inertias, Coulomb friction and
rotors.

The equations are those of `double_pendulum/model/plant.py` (BSD-3, as restated in
../shared/data/realaigym-sim-v1/README.md); nothing is taken from elbow's code:

    M q'' + C(q, q') q' - G(q) + F(q') = tau
    M11 = I1 + I2 + m2 l1^2 + 2 m2 l1 r2 cos q2 + gr^2 Ir + Ir
    M12 = M21 = I2 + m2 l1 r2 cos q2 - gr Ir,       M22 = I2 + gr^2 Ir
    C = [[-2 m2 l1 r2 sin q2 q2', -m2 l1 r2 sin q2 q2'], [m2 l1 r2 sin q2 q1', 0]]
    G = [-m1 g r1 sin q1 - m2 g (l1 sin q1 + r2 sin(q1 + q2)), -m2 g r2 sin(q1 + q2)]
    F = b q' + cf atan(100 q')

with q1 from the downward vertical. In elbow's convention (q1 from +x) the same arm is
q1_elbow = q1_dfki - pi/2, with `joint_inertia = I`, `com = r`, `coulomb = cf pi/2`,
`coulomb_speed = 0.01`, `rotor_inertia = [Ir, Ir]`, `gear_ratio = [gr, -gr]`.

    python3 validation/dfki_model.py PARAMS.yml Q1 Q2 QD1 QD2 [T1 T2]   # elbow's angles in
prints `{"mass_matrix", "coriolis", "gravity", "friction", "qdd"}` in elbow's sign convention
(gravity = -G, coriolis = C q'), to compare with `elbow dynamics --json`;
    python3 validation/dfki_model.py PARAMS.yml --arm-toml
prints the elbow arm file of the same arm.
"""
import json
import pathlib
import sys

import numpy as np

KEYS = ("m1", "m2", "l1", "l2", "r1", "r2", "I1", "I2", "b1", "b2", "cf1", "cf2", "Ir", "gr", "g")


def load(path):
    """DFKI's model_parameters.yml (flat `key: number` lines) as a dict of floats."""
    p = {}
    for line in pathlib.Path(path).read_text().splitlines():
        key, _, value = line.partition(":")
        if value.strip():
            p[key.strip()] = float(value)
    missing = [k for k in KEYS if k not in p]
    if missing:
        raise SystemExit(f"{path}: missing {', '.join(missing)}")
    return p


def mass_matrix(p, q):
    c2 = np.cos(q[1])
    m11 = p["I1"] + p["I2"] + p["m2"] * p["l1"] ** 2 + 2 * p["m2"] * p["l1"] * p["r2"] * c2 + p["gr"] ** 2 * p["Ir"] + p["Ir"]
    m12 = p["I2"] + p["m2"] * p["l1"] * p["r2"] * c2 - p["gr"] * p["Ir"]
    m22 = p["I2"] + p["gr"] ** 2 * p["Ir"]
    return np.array([[m11, m12], [m12, m22]])


def coriolis_matrix(p, q, qd):
    h = p["m2"] * p["l1"] * p["r2"] * np.sin(q[1])
    return np.array([[-2 * h * qd[1], -h * qd[1]], [h * qd[0], 0.0]])


def gravity_vector(p, q):
    """DFKI's G (it enters as -G)."""
    s1, s12 = np.sin(q[0]), np.sin(q[0] + q[1])
    return np.array([-p["m1"] * p["g"] * p["r1"] * s1 - p["m2"] * p["g"] * (p["l1"] * s1 + p["r2"] * s12),
                     -p["m2"] * p["g"] * p["r2"] * s12])


def friction(p, qd):
    return np.array([p["b1"] * qd[0] + p["cf1"] * np.arctan(100 * qd[0]),
                     p["b2"] * qd[1] + p["cf2"] * np.arctan(100 * qd[1])])


def forward_dynamics(p, q, qd, tau):
    rhs = tau - coriolis_matrix(p, q, qd) @ qd + gravity_vector(p, q) - friction(p, qd)
    return np.linalg.solve(mass_matrix(p, q), rhs)


def elbow_terms(p, q_elbow, qd, tau=(0.0, 0.0)):
    """The terms `elbow dynamics --json` prints, from DFKI's equations at q_dfki."""
    q = np.array([q_elbow[0] + np.pi / 2, q_elbow[1]])
    qd, tau = np.asarray(qd, float), np.asarray(tau, float)
    return {
        "mass_matrix": mass_matrix(p, q).tolist(),
        "coriolis": (coriolis_matrix(p, q, qd) @ qd).tolist(),
        "gravity": (-gravity_vector(p, q)).tolist(),
        "friction": friction(p, qd).tolist(),
        "qdd": forward_dynamics(p, q, qd, tau).tolist(),
    }


def arm_toml(p):
    """The elbow arm file of DFKI's arm (every number with all its digits)."""
    r = repr
    return "\n".join([
        f"gravity = {r(p['g'])}",
        f"friction = [{r(p['b1'])}, {r(p['b2'])}]",
        f"coulomb = [{r(p['cf1'] * np.pi / 2)}, {r(p['cf2'] * np.pi / 2)}]",
        "coulomb_speed = 0.01",
        f"rotor_inertia = [{r(p['Ir'])}, {r(p['Ir'])}]",
        f"gear_ratio = [{r(p['gr'])}, {r(-p['gr'])}]",
        "[link1]", f"mass = {r(p['m1'])}", f"length = {r(p['l1'])}", f"com = {r(p['r1'])}", f"joint_inertia = {r(p['I1'])}",
        "[link2]", f"mass = {r(p['m2'])}", f"length = {r(p['l2'])}", f"com = {r(p['r2'])}", f"joint_inertia = {r(p['I2'])}",
    ]) + "\n"


def main(argv):
    if len(argv) >= 1 and argv[1:2] == ["--arm-toml"]:
        print(arm_toml(load(argv[0])), end="")
        return 0
    if len(argv) not in (5, 7):
        print(__doc__, file=sys.stderr)
        return 2
    p = load(argv[0])
    x = [float(v) for v in argv[1:]]
    tau = x[4:6] if len(x) == 6 else (0.0, 0.0)
    print(json.dumps(elbow_terms(p, x[0:2], x[2:4], tau)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
