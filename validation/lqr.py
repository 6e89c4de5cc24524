#!/usr/bin/env python3
"""Cross-check `elbow lqr` against SciPy's Riccati solvers (and Drake's LQR if pydrake is
installed).

    cargo build -p elbow-cli
    python3 validation/lqr.py [--elbow target/debug/elbow]

For each case (arm file, equilibrium, weights, optional control period) it builds the
linearisation here, independently of elbow's code: at an equilibrium with q̇ = 0 and
τ = g(q), q̈ = 0, so A = [[0, I], [−M⁻¹ ∂g/∂q, −M⁻¹ B_f]] and B = [0; M⁻¹] (columns of
passive joints dropped), with M and g written out from the arm's parameters. It then solves
the CARE with `scipy.linalg.solve_continuous_are` (or, with a period, discretises with the
zero-order hold by `scipy.linalg.expm` and solves the DARE with `solve_discrete_are`) and
compares K and S with `elbow lqr --json`: relative error max|Δ| / max|ref| below 1e-9.

With pydrake it also linearises Drake's own `AcrobotPlant` (default parameters: the Spong
links with 0.1 N m s/rad joint damping) about upright and compares Drake's
`LinearQuadraticRegulator` with elbow's LQR for the same acrobot. Exits non-zero on any
mismatch.
"""
import argparse
import json
import math
import pathlib
import subprocess
import sys
import tempfile

import numpy as np
import scipy.linalg as sla

TOLERANCE = 1e-9

SPONG = {"m": (1.0, 1.0), "l": (1.0, 2.0), "lc": (0.5, 1.0), "i": (0.083, 0.33)}
DEFAULT = {"m": (1.0, 1.0), "l": (1.0, 1.0), "lc": (0.5, 0.5), "i": (1.0 / 12, 1.0 / 12)}
LUMPY = {"m": (2.3, 0.7), "l": (0.9, 1.4), "lc": (0.21, 1.05), "i": (0.031, 0.46)}


def arm_toml(p, g=9.81, friction=(0.0, 0.0), actuated=(True, True)):
    act = ", ".join("true" if a else "false" for a in actuated)
    lines = [f"gravity = {g!r}", f"friction = [{friction[0]!r}, {friction[1]!r}]", f"actuated = [{act}]"]
    for k in range(2):
        lines += [
            f"[link{k + 1}]",
            f"mass = {p['m'][k]!r}",
            f"length = {p['l'][k]!r}",
            f"com = {p['lc'][k]!r}",
            f"inertia = {p['i'][k]!r}",
        ]
    return "\n".join(lines) + "\n"


def linearisation(p, g, friction, actuated, q):
    """A (4x4) and B (4 x actuated) at the equilibrium q, q̇ = 0, written out by hand."""
    (m1, m2), (l1, _), (lc1, lc2), (i1, i2) = p["m"], p["l"], p["lc"], p["i"]
    a = i1 + i2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2)
    b = m2 * l1 * lc2
    d = i2 + m2 * lc2**2
    c2 = math.cos(q[1])
    M = np.array([[a + 2 * b * c2, d + b * c2], [d + b * c2, d]])
    g1, g2 = g * (m1 * lc1 + m2 * l1), g * m2 * lc2
    s1, s12 = math.sin(q[0]), math.sin(q[0] + q[1])
    # g(q) = [g1 cos q1 + g2 cos(q1+q2), g2 cos(q1+q2)]; its Jacobian:
    dg = np.array([[-g1 * s1 - g2 * s12, -g2 * s12], [-g2 * s12, -g2 * s12]])
    Minv = np.linalg.inv(M)
    A = np.zeros((4, 4))
    A[0, 2] = A[1, 3] = 1.0
    A[2:, :2] = -Minv @ dg
    A[2:, 2:] = -Minv @ np.diag(friction)
    B = np.zeros((4, 2))
    B[2:, :] = Minv
    return A, B[:, [k for k in range(2) if actuated[k]]]


def zoh(A, B, dt):
    n, m = B.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n], blk[:n, n:] = A * dt, B * dt
    e = sla.expm(blk)
    return e[:n, :n], e[:n, n:]


def scipy_lqr(A, B, Q, R, dt):
    if dt is None:
        S = sla.solve_continuous_are(A, B, Q, R)
        K = np.linalg.solve(R, B.T @ S)
    else:
        Ad, Bd = zoh(A, B, dt)
        S = sla.solve_discrete_are(Ad, Bd, Q, R)
        K = np.linalg.solve(R + Bd.T @ S @ Bd, Bd.T @ S @ Ad)
    return K, S


def rel(x, ref):
    x, ref = np.asarray(x), np.asarray(ref)
    return float(np.max(np.abs(x - ref)) / np.max(np.abs(ref)))


def elbow_lqr(binary, arm_file, at, q, r, dt):
    args = [binary, "lqr", "--arm", str(arm_file), "--json", "--at", f"{at[0]!r},{at[1]!r}"]
    args += ["--q", *map(repr, q), "--r", *map(repr, r)]
    if dt is not None:
        args += ["--dt", repr(dt)]
    out = subprocess.run(args, check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


UP = (math.pi / 2, 0.0)
CASES = [
    # name, params, gravity, friction, actuated, at, q weights, r weights, dt
    ("spong full upright", SPONG, 9.81, (0.0, 0.0), (True, True), UP, (10, 10, 1, 1), (1.0,), None),
    ("drake acrobot", SPONG, 9.81, (0.1, 0.1), (False, True), UP, (10, 10, 1, 1), (1.0,), None),
    ("drake acrobot dt=0.01", SPONG, 9.81, (0.1, 0.1), (False, True), UP, (10, 10, 1, 1), (1.0,), 0.01),
    ("pendubot", SPONG, 9.81, (0.0, 0.0), (True, False), UP, (1, 2, 3, 4), (0.5,), None),
    ("pendubot dt=0.05", SPONG, 9.81, (0.0, 0.0), (True, False), UP, (1, 2, 3, 4), (0.5,), 0.05),
    ("lumpy full at (0.3, 0.2)", LUMPY, 9.81, (0.3, 0.12), (True, True), (0.3, 0.2), (5, 1, 0.5, 2), (0.7, 3.0), None),
    ("lumpy full dt=0.02", LUMPY, 9.81, (0.3, 0.12), (True, True), (0.3, 0.2), (5, 1, 0.5, 2), (0.7, 3.0), 0.02),
    ("acrobot other equilibrium", SPONG, 9.81, (0.1, 0.1), (False, True), (math.pi / 2, math.pi), (10, 10, 1, 1), (1.0,), None),
    # issue 18, item 9: damped arms, expensive torque, lc2 = 0
    ("acrobot friction [0, 5]", SPONG, 9.81, (0.0, 5.0), (False, True), UP, (10, 10, 1, 1), (1.0,), None),
    ("pendubot friction [10, 10]", SPONG, 9.81, (10.0, 10.0), (True, False), UP, (10, 10, 1, 1), (1.0,), None),
    ("swing-up arm, elbow damping 10", SPONG, 9.81, (0.1, 10.0), (False, True), UP, (10, 10, 1, 1), (1.0,), None),
    ("acrobot lc2 = 0", dict(SPONG, lc=(0.5, 0.0)), 9.81, (0.0, 0.0), (False, True), UP, (10, 10, 1, 1), (1.0,), None),
    ("default arm r = 1e6", DEFAULT, 9.81, (0.0, 0.0), (True, True), UP, (10, 10, 1, 1), (1e6,), None),
]
# SciPy's own relative residual for r = 1e6 is 4e-9 (elbow's 6e-15): agreement to 1e-7 there.
LOOSER = {"default arm r = 1e6": 1e-7}


def scipy_cases(binary):
    """[(name, rel_K, rel_S)] for every case."""
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="elbow-lqr-"))
    rows = []
    for k, (name, p, g, fr, act, at, q, r, dt) in enumerate(CASES):
        f = tmp / f"arm{k}.toml"
        f.write_text(arm_toml(p, g, fr, act))
        got = elbow_lqr(binary, f, at, q, r, dt)
        A, B = linearisation(p, g, fr, act, at)
        nact = B.shape[1]
        R = np.diag(r * nact if len(r) == 1 else r)
        K, S = scipy_lqr(A, B, np.diag(q), R, dt)
        rows.append((name, rel(got["K"], K), rel(got["S"], S)))
    return rows


def drake_case(binary):
    """(rel_K, rel_S) of elbow against Drake's LQR on Drake's acrobot, or None without pydrake."""
    try:
        from pydrake.examples import AcrobotPlant
        from pydrake.systems.controllers import LinearQuadraticRegulator
        from pydrake.systems.primitives import Linearize
    except ImportError:
        return None
    plant = AcrobotPlant()
    ctx = plant.CreateDefaultContext()
    plant.get_input_port(0).FixValue(ctx, [0.0])
    ctx.SetContinuousState([math.pi, 0.0, 0.0, 0.0])
    lin = Linearize(plant, ctx)
    Q, R = np.diag([10.0, 10.0, 1.0, 1.0]), np.eye(1)
    K, S = LinearQuadraticRegulator(lin.A(), lin.B(), Q, R)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="elbow-lqr-drake-"))
    f = tmp / "drake-acrobot.toml"
    f.write_text(arm_toml(SPONG, 9.81, (0.1, 0.1), (False, True)))
    got = elbow_lqr(binary, f, UP, (10, 10, 1, 1), (1.0,), None)
    return rel(got["K"], K), rel(got["S"], S)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--elbow", default="target/debug/elbow")
    opts = ap.parse_args()
    bad = False
    for name, rk, rs in scipy_cases(opts.elbow):
        tol = LOOSER.get(name, TOLERANCE)
        ok = rk < tol and rs < tol
        bad |= not ok
        print(f"{'ok ' if ok else 'BAD'} scipy  {name:<28} K {rk:.1e}  S {rs:.1e}")
    d = drake_case(opts.elbow)
    if d is None:
        print("-- drake  pydrake not installed (pip install drake): skipped")
    else:
        ok = d[0] < TOLERANCE and d[1] < TOLERANCE
        bad |= not ok
        print(f"{'ok ' if ok else 'BAD'} drake  {'AcrobotPlant upright':<28} K {d[0]:.1e}  S {d[1]:.1e}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
