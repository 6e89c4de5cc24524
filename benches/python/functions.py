"""elbow's multi-output array functions against plain NumPy, on 10^6 states.

    python benches/python/functions.py [--n N] [--repeats R] [--cpu] [--markdown]

Times ``elbow.forward_kinematics`` (two (n, 2) outputs), ``elbow.energy`` (two (n,)
outputs) and ``elbow.linearize`` ((n, 4, 4) and (n, 4, 2) outputs) against a plain NumPy
implementation of the same closed forms (below: whole-array expressions, outputs made with
``np.empty`` and filled column by column), and, for scale, the one-output
``elbow.mass_matrix`` and ``elbow.forward_dynamics`` against theirs. Every NumPy result is
checked against elbow's first (to 1e-12 relative), so both sides compute the same thing.

Inputs: ``n`` random states (q in [-pi, pi), qd in [-5, 5), tau in [-2, 2)) of the
``default`` arm preset, float64, C-contiguous. Each figure is the median of ``repeats``
calls after one warm-up call (wall time: elbow's functions use every core above
``elbow.PARALLEL_MIN`` states, NumPy's ufuncs one). With ``--cpu`` the figures are the
process's CPU time instead (all threads summed: on a machine shared with other jobs, run it
with ``RAYON_NUM_THREADS=1`` to compare one thread's work with NumPy's).
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

import elbow


class Coefficients:
    """The closed forms' constants of an arm of point links with inertia about the centre of
    mass and viscous friction only (the ``default`` preset): ``M11 = a + 2 b c2``,
    ``M12 = d + b c2``, ``M22 = d``, gravity ``[g1 c1 + g2 c12, g2 c12]``."""

    def __init__(self, arm: elbow.Arm):
        k1, k2 = arm.link1, arm.link2
        m1, lc1, i1, l1 = k1["mass"], k1["com"], k1["inertia"], k1["length"]
        m2, lc2, i2 = k2["mass"], k2["com"], k2["inertia"]
        self.l1, self.l2 = arm.lengths
        self.a = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2)
        self.b = m2 * l1 * lc2
        self.d = i2 + m2 * lc2 * lc2
        self.g1 = arm.gravity * (m1 * lc1 + m2 * l1)
        self.g2 = arm.gravity * m2 * lc2
        self.f1, self.f2 = arm.friction


def np_forward_kinematics(k: Coefficients, q):
    q1, q2 = q[:, 0], q[:, 1]
    q12 = q1 + q2
    elbow_, tip = np.empty_like(q), np.empty_like(q)
    elbow_[:, 0] = k.l1 * np.cos(q1)
    elbow_[:, 1] = k.l1 * np.sin(q1)
    tip[:, 0] = elbow_[:, 0] + k.l2 * np.cos(q12)
    tip[:, 1] = elbow_[:, 1] + k.l2 * np.sin(q12)
    return elbow_, tip


def np_energy(k: Coefficients, q, qd):
    q1, q2, w1, w2 = q[:, 0], q[:, 1], qd[:, 0], qd[:, 1]
    c2 = np.cos(q2)
    m11, m12 = k.a + 2 * k.b * c2, k.d + k.b * c2
    kinetic = 0.5 * (w1 * (m11 * w1 + m12 * w2) + w2 * (m12 * w1 + k.d * w2))
    potential = k.g1 * np.sin(q1) + k.g2 * np.sin(q1 + q2)
    return kinetic, potential


def np_mass_matrix(k: Coefficients, q):
    c2 = np.cos(q[:, 1])
    m = np.empty((len(q), 2, 2))
    m[:, 0, 0] = k.a + 2 * k.b * c2
    m[:, 0, 1] = m[:, 1, 0] = k.d + k.b * c2
    m[:, 1, 1] = k.d
    return m


def _inverse_and_rhs(k: Coefficients, q, qd, tau):
    """M⁻¹ entries and q̈ = M⁻¹ (τ − C q̇ − g − F q̇), with sin/cos of q2, sin q1, s12."""
    q1, q2, w1, w2 = q[:, 0], q[:, 1], qd[:, 0], qd[:, 1]
    s2, c2 = np.sin(q2), np.cos(q2)
    c1, c12 = np.cos(q1), np.cos(q1 + q2)
    m11, m12 = k.a + 2 * k.b * c2, k.d + k.b * c2
    det = m11 * k.d - m12 * m12
    i11, i12, i22 = k.d / det, -m12 / det, m11 / det
    h = k.b * s2
    r1 = tau[:, 0] + h * (2 * w1 * w2 + w2 * w2) - k.g1 * c1 - k.g2 * c12 - k.f1 * w1
    r2 = tau[:, 1] - h * w1 * w1 - k.g2 * c12 - k.f2 * w2
    return (i11, i12, i22), (i11 * r1 + i12 * r2, i12 * r1 + i22 * r2), (s2, c2, h)


def np_forward_dynamics(k: Coefficients, q, qd, tau):
    _, (a1, a2), _ = _inverse_and_rhs(k, q, qd, tau)
    out = np.empty_like(q)
    out[:, 0], out[:, 1] = a1, a2
    return out


def np_linearize(k: Coefficients, q, qd, tau):
    """A = ∂f/∂x (n, 4, 4) and B = ∂f/∂τ (n, 4, 2) of ẋ = (q̇, q̈): the lower rows are
    −M⁻¹ (∂(C q̇ + g + F q̇)/∂x + (∂M/∂q2) q̈ e2), B's lower rows M⁻¹."""
    (i11, i12, i22), (a1, a2), (s2, c2, h) = _inverse_and_rhs(k, q, qd, tau)
    q1, w1, w2 = q[:, 0], qd[:, 0], qd[:, 1]
    s1, s12 = np.sin(q1), np.sin(q1 + q[:, 1])
    g2s12 = k.g2 * s12
    cols = [  # ∂(bias)/∂x_j, j = q1, q2, w1, w2 (two rows each)
        (-k.g1 * s1 - g2s12, -g2s12),
        (-k.b * c2 * (2 * w1 * w2 + w2 * w2) - g2s12 - k.b * s2 * (2 * a1 + a2),
         k.b * c2 * w1 * w1 - g2s12 - k.b * s2 * a1),
        (-2 * h * w2 + k.f1, 2 * h * w1),
        (-2 * h * (w1 + w2), np.full_like(w1, k.f2)),
    ]
    n = len(q)
    a, b = np.zeros((n, 4, 4)), np.zeros((n, 4, 2))
    a[:, 0, 2] = a[:, 1, 3] = 1.0
    for j, (n1, n2) in enumerate(cols):
        a[:, 2, j] = -(i11 * n1 + i12 * n2)
        a[:, 3, j] = -(i12 * n1 + i22 * n2)
    b[:, 2, 0], b[:, 2, 1], b[:, 3, 0], b[:, 3, 1] = i11, i12, i12, i22
    return a, b


def median_ms(f, repeats: int, clock=time.perf_counter) -> float:
    f()  # warm-up (page faults of the first outputs, thread pool start)
    times = []
    for _ in range(repeats):
        t0 = clock()
        f()
        times.append(clock() - t0)
    return 1e3 * statistics.median(times)


def check(got, want, name: str) -> None:
    for g, w in zip(got if isinstance(got, tuple) else (got,),
                    want if isinstance(want, tuple) else (want,), strict=True):
        scale = np.maximum(np.abs(w), 1.0)
        err = float(np.max(np.abs(np.asarray(g) - w) / scale))
        if err > 1e-12:
            raise SystemExit(f"{name}: NumPy and elbow differ by {err:.3g} (relative)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10**6)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--cpu", action="store_true", help="CPU time of the process, not wall time")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    arm = elbow.Arm.preset("default")
    k = Coefficients(arm)
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, (args.n, 2))
    qd = rng.uniform(-5, 5, (args.n, 2))
    tau = rng.uniform(-2, 2, (args.n, 2))
    cases = [
        ("forward_kinematics", lambda: elbow.forward_kinematics(arm, q),
         lambda: np_forward_kinematics(k, q)),
        ("energy", lambda: elbow.energy(arm, q, qd), lambda: np_energy(k, q, qd)),
        ("linearize", lambda: elbow.linearize(arm, q, qd, tau),
         lambda: np_linearize(k, q, qd, tau)),
        ("mass_matrix", lambda: elbow.mass_matrix(arm, q), lambda: np_mass_matrix(k, q)),
        ("forward_dynamics", lambda: elbow.forward_dynamics(arm, q, qd, tau),
         lambda: np_forward_dynamics(k, q, qd, tau)),
    ]
    rows = []
    for name, ours, theirs in cases:
        check(ours(), theirs(), name)
        clock = time.process_time if args.cpu else time.perf_counter
        t_ours, t_np = median_ms(ours, args.repeats, clock), median_ms(theirs, args.repeats, clock)
        rows.append((name, t_ours, t_np))
    load = os.getloadavg()[0]
    threads = os.environ.get("RAYON_NUM_THREADS", "all")
    head = (f"n = {args.n}, median of {args.repeats}, {'CPU' if args.cpu else 'wall'} time, "
            f"elbow threads: {threads}; NumPy {np.__version__}, Python "
            f"{platform.python_version()}, {os.cpu_count()} cores, load average {load:.1f}")
    if args.markdown:
        print(head + "\n")
        print("| function | elbow (ms) | NumPy (ms) | NumPy / elbow |")
        print("|---|---:|---:|---:|")
        for name, a, b in rows:
            print(f"| `{name}` | {a:.1f} | {b:.1f} | {b / a:.2f} |")
    else:
        print(head)
        for name, a, b in rows:
            print(f"{name:20s} elbow {a:8.1f} ms   NumPy {b:8.1f} ms   ({b / a:.2f}x)")


if __name__ == "__main__":
    main()
