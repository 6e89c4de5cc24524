#!/usr/bin/env python3
"""The integrators of docs/derivation.md section 10, written out from their equations, on
the arm derived by validation/derive.py (T and V of the centres of mass, no Rust code).

    python3 validation/integrators.py step METHOD Q1 Q2 QD1 QD2 [--dt DT]
        one step from (q, qd) with tau = 0, default arm, printing the intermediate values
        (METHOD: euler, velocity (the textbook semi-implicit Euler), momentum (elbow's
        symplectic Euler on momenta), rk4)
    python3 validation/integrators.py energy METHOD Q1 Q2 [--dt DT] [--duration S]
        a free swing released from rest at q: the energy error (T + V)(t) - (T + V)(0) (J), its range
        over the first and the last 10 s and its mean over the last 10 s

Output: one JSON object on one line; numbers rounded to 6 significant digits (step) or
3 (energy), the digits docs/derivation.md prints.
"""
import argparse
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import derive  # noqa: E402

solve2 = derive.solve2


def sig(x, n):
    return float(f"{x:.{n}g}")


def rounded(obj, n):
    if isinstance(obj, float):
        return sig(obj, n)
    if isinstance(obj, (list, tuple)):
        return [rounded(v, n) for v in obj]
    if isinstance(obj, dict):
        return {k: rounded(v, n) for k, v in obj.items()}
    return obj


def euler(f, q, v, dt, log):
    a = f.qdd(q, v)
    log.update(qdd=a)
    return [q[i] + dt * v[i] for i in range(2)], [v[i] + dt * a[i] for i in range(2)]


def velocity(f, q, v, dt, log):
    """The textbook semi-implicit Euler: qd <- qd + dt qdd(q, qd); q <- q + dt qd (new qd)."""
    a = f.qdd(q, v)
    v1 = [v[i] + dt * a[i] for i in range(2)]
    log.update(qdd=a)
    return [q[i] + dt * v1[i] for i in range(2)], v1


def momentum(f, q, v, dt, log, tau=(0.0, 0.0)):
    """Symplectic Euler of H(q, p), implicit in p, explicit in q:
    p+ = p - dt dH/dq(q, p+) = p + dt (tau - B w - tau_g(q) + dT/dq(q, w)), w = M(q)^-1 p+,
    q+ = q + dt w, qd+ = M(q+)^-1 p+.  Solved for w by fixed-point iteration on
    M w = p + dt (...)(w), which contracts for small dt."""
    Mq = f.M(q)
    p = [Mq[0][0] * v[0] + Mq[0][1] * v[1], Mq[1][0] * v[0] + Mq[1][1] * v[1]]
    gq = f.G(q)
    B = f.friction
    w = list(v)
    for it in range(100):
        dT = f.dTdq(q, w)
        pp = [p[i] + dt * (tau[i] - B[i] * w[i] - gq[i] + dT[i]) for i in range(2)]
        w_new = solve2(Mq, pp)
        done = max(abs(w_new[i] - w[i]) for i in range(2)) <= 1e-15 * (1 + max(map(abs, w_new)))
        w = w_new
        if done:
            break
    dT = f.dTdq(q, w)
    pp = [p[i] + dt * (tau[i] - B[i] * w[i] - gq[i] + dT[i]) for i in range(2)]
    q1 = [q[i] + dt * w[i] for i in range(2)]
    log.update(p=p, p_next=pp, v=w, dTdq=dT)
    return q1, solve2(f.M(q1), pp)


def rk4(f, q, v, dt, log):
    def d(x):
        a = f.qdd(x[:2], x[2:])
        return [x[2], x[3], a[0], a[1]]

    x = list(q) + list(v)
    k1 = d(x)
    k2 = d([x[i] + dt / 2 * k1[i] for i in range(4)])
    k3 = d([x[i] + dt / 2 * k2[i] for i in range(4)])
    k4 = d([x[i] + dt * k3[i] for i in range(4)])
    log.update(k1=k1, k2=k2, k3=k3, k4=k4)
    y = [x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(4)]
    return y[:2], y[2:]


METHODS = {"euler": euler, "velocity": velocity, "momentum": momentum, "rk4": rk4}


def energy_run(method, q0, dt, duration, f=None):
    f = f or derive.fast_functions(derive.DEFAULT_ARM)
    step = METHODS[method]
    q, v = list(q0), [0.0, 0.0]
    e0 = f.T(q, v) + f.V(q)
    n = int(round(duration / dt))
    window = int(round(10.0 / dt))
    first, last, total = [0.0, 0.0], [float("inf"), float("-inf")], 0.0
    for k in range(1, n + 1):
        q, v = step(f, q, v, dt, {})
        de = f.T(q, v) + f.V(q) - e0
        if k <= window:
            first = [min(first[0], de), max(first[1], de)]
        if k > n - window:
            last = [min(last[0], de), max(last[1], de)]
            total += de
    # After ~1e5 steps of a chaotic double pendulum the digits of the last window depend on
    # the last ulp of every step (libm, operation order): only its trend is a claim. Both
    # tests are printed for both methods, so the document can contrast them.
    return {
        "energy0": e0,
        "first_10s": first,
        "last_10s_within_0.3J": max(abs(last[0]), abs(last[1])) < 0.3,
        "last_10s_below_-5J": last[1] < -5.0,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("step")
    s.add_argument("method", choices=METHODS)
    s.add_argument("state", type=float, nargs=4)
    s.add_argument("--dt", type=float, default=0.01)
    e = sub.add_parser("energy")
    e.add_argument("method", choices=METHODS)
    e.add_argument("q", type=float, nargs=2)
    e.add_argument("--dt", type=float, default=1e-3)
    e.add_argument("--duration", type=float, default=100.0)
    a = ap.parse_args(argv)
    f = derive.fast_functions(derive.DEFAULT_ARM)
    if a.cmd == "step":
        log = {}
        q, v = METHODS[a.method](f, a.state[:2], a.state[2:], a.dt, log)
        print(json.dumps(rounded(dict(log, q=q, qd=v), 6)))
    else:
        print(json.dumps(rounded(energy_run(a.method, a.q, a.dt, a.duration, f), 3)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
