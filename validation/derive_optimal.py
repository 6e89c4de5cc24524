#!/usr/bin/env python3
"""Checks of docs/derivation.md §13 (exact derivatives of the dynamics and of one integrator
step, the iLQR / box-DDP backward pass, TVLQR), in the style of validation/derive.py, whose
helpers and model (derived from L = T - V) it uses. derive.py's run_checks() runs these too;
run alone from the repository root:

    python3 validation/derive_optimal.py

Nothing here is copied from the Rust code. The dynamics' Jacobian is sympy's derivative of
q̈ = M⁻¹ (τ − C q̇ − τ_g − F(q̇)); a step's Jacobian is checked against central differences
of the step itself in 40-digit arithmetic (mpmath), whose error (~h²) is far below double
precision; the backward pass against the exact minimiser of small linear-quadratic problems
(rational arithmetic) and the box QP against enumerating its active sets.
`validation/tests/test_derive_optimal.py` compares `elbow.step_derivatives` (the Rust closed
forms) with `step_jacobian()` below at sample points.
"""
import argparse
import functools
import itertools
import json
import pathlib
import random
import sys

import mpmath
import sympy as sp

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import derive  # noqa: E402
from derive import Matrix, cos, is_zero, need, sin  # noqa: E402

m1, m2, l1, l2, lc1, lc2, I1, I2, g = derive.PARAMS
b1, b2 = derive.b1, derive.b2
q1, q2, qd1, qd2 = derive.q1, derive.q2, derive.qd1, derive.qd2
tau1, tau2 = derive.tau1, derive.tau2
cf1, cf2, vc = sp.symbols("cf1 cf2 v_c", positive=True)  # Coulomb sizes (N m), speed (rad/s)

CHECKS = []


def check(section):
    def wrap(f):
        CHECKS.append((section, f))
        return f
    return wrap


def friction():
    """F(q̇) = B q̇ + c (2/π) atan(q̇ / v): viscous plus smoothed Coulomb (§12)."""
    return Matrix([b1 * qd1 + cf1 * 2 / sp.pi * sp.atan(qd1 / vc),
                   b2 * qd2 + cf2 * 2 / sp.pi * sp.atan(qd2 / vc)])


@functools.lru_cache(maxsize=None)
def dynamics():
    """(n, q̈, x, u): n = C q̇ + τ_g + F, q̈ = M⁻¹ (τ − n), x = (q1, q2, q̇1, q̇2), u = τ."""
    m = derive.model()
    n = m.Cqd + m.G + friction()
    qdd = m.M.adjugate() * (Matrix([tau1, tau2]) - n) / m.M.det()
    return m, n, qdd, [q1, q2, qd1, qd2], [tau1, tau2]


@check("§13 dynamics derivatives: dn/dq, dn/dqd, dM/dq2, dqdd/dx = M^-1 (-(dM/dx) qdd - dn/dx), dqdd/dtau = M^-1")
def _derivatives():
    m, n, qdd, xs, us = dynamics()
    b, G1, G2 = m2 * l1 * lc2, g * (m1 * lc1 + m2 * l1), g * m2 * lc2
    s1, s2, c2, s12 = sin(q1), sin(q2), cos(q2), sin(q1 + q2)
    h = b * s2
    slope = [b1 + 2 / sp.pi * cf1 / (vc * (1 + (qd1 / vc) ** 2)),
             b2 + 2 / sp.pi * cf2 / (vc * (1 + (qd2 / vc) ** 2))]
    # The document's columns, typed in from §13.
    doc = {
        q1: Matrix([-G1 * s1 - G2 * s12, -G2 * s12]),
        q2: Matrix([-b * c2 * (2 * qd1 * qd2 + qd2**2) - G2 * s12, b * c2 * qd1**2 - G2 * s12]),
        qd1: Matrix([-2 * h * qd2 + slope[0], 2 * h * qd1]),
        qd2: Matrix([-2 * h * (qd1 + qd2), slope[1]]),
    }
    for xj, col in doc.items():
        need(is_zero(n.diff(xj) - col), f"dn/d{xj}")
    need(is_zero(m.M.diff(q1)), "M has no q1")
    need(is_zero(m.M.diff(q2) + b * s2 * Matrix([[2, 1], [1, 0]])), "dM/dq2 = -b s2 [[2, 1], [1, 0]]")
    # dqdd/dx_j against sympy's own derivative of qdd, at a point of one arm (exact rationals).
    arm = derive.exact({m1: 1.3, m2: 0.8, l1: 0.9, l2: 1.1, lc1: 0.4, lc2: 0.6, I1: 0.07, I2: 0.09,
                        g: 9.81, b1: 0.2, b2: 0.1, cf1: 0.3, cf2: 0.15, vc: 0.5})
    at = derive.exact({q1: 0.3, q2: -0.8, qd1: 0.5, qd2: -1.2, tau1: 1.1, tau2: -0.4})
    pt = {**arm, **at}
    Minv, qdd_at = m.M.subs(pt).inv(), qdd.subs(pt)
    for xj in xs:
        formula = Minv * (-(m.M.diff(xj).subs(pt)) * qdd_at - n.diff(xj).subs(pt))
        need(is_zero(qdd.diff(xj).subs(pt) - formula), f"dqdd/d{xj}")
    need(is_zero(qdd.jacobian(us).subs(pt) - Minv), "dqdd/dtau = M^-1")


ARMS = {
    # elbow's default arm (uniform rods), and one with friction (viscous and Coulomb).
    "default": dict(m1=1.0, m2=1.0, l1=1.0, l2=1.0, lc1=0.5, lc2=0.5, I1=1 / 12, I2=1 / 12, g=9.81),
    "friction": dict(m1=1.3, m2=0.8, l1=0.9, l2=1.1, lc1=0.4, lc2=0.6, I1=0.07, I2=0.09, g=9.81,
                     b1=0.2, b2=0.1, cf1=0.3, cf2=0.15, v_c=0.5),
}


@functools.lru_cache(maxsize=None)
def rate_functions(arm):
    """f(x, u) = (q̇, q̈) and its Jacobians A = ∂f/∂x, B = ∂f/∂u of one arm of ARMS, as
    mpmath callables from sympy's expressions."""
    m, n, qdd, xs, us = dynamics()
    p = {s: 0 for s in (b1, b2, cf1, cf2)}
    p[vc] = 1
    p.update({s: sp.Rational(str(ARMS[arm][str(s)])) for s in
              (*derive.PARAMS, b1, b2, cf1, cf2, vc) if str(s) in ARMS[arm]})
    f = Matrix([qd1, qd2, qdd[0], qdd[1]]).subs(p)
    args = (*xs, *us)
    return (sp.lambdify(args, list(f), "mpmath"),
            sp.lambdify(args, f.jacobian(xs).tolist(), "mpmath"),
            sp.lambdify(args, f.jacobian(us).tolist(), "mpmath"))


def _rk4_value(fn, x, u, dt):
    k1 = mpmath.matrix(fn(*x, *u))
    k2 = mpmath.matrix(fn(*(x + dt / 2 * k1), *u))
    k3 = mpmath.matrix(fn(*(x + dt / 2 * k2), *u))
    k4 = mpmath.matrix(fn(*(x + dt * k3), *u))
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def step_value(arm, x, u, dt, integrator="rk4"):
    """x⁺ of one explicit step (euler or rk4) at 40 digits, torque held over the step."""
    fn, _, _ = rate_functions(arm)
    with mpmath.workdps(40):
        x, u, dt = mpmath.matrix(x), list(map(mpmath.mpf, u)), mpmath.mpf(dt)
        if integrator == "euler":
            return x + dt * mpmath.matrix(fn(*x, *u))
        return _rk4_value(fn, x, u, dt)


def step_jacobian(arm, x, u, dt, integrator="rk4"):
    """∂x⁺/∂x (4×4) and ∂x⁺/∂u (4×2) by the document's chain rule through the stages, at 40
    digits: K_i^x = A_i S_i^x, S_1^x = I, S_{i+1}^x = I + c_i dt K_i^x (c = ½, ½, 1), and
    ∂x⁺/∂x = I + dt/6 (K_1 + 2 K_2 + 2 K_3 + K_4); for u, K_i^u = A_i S_i^u + B_i with S_1^u = 0."""
    fn, fa, fb = rate_functions(arm)
    with mpmath.workdps(40):
        x, u, dt = mpmath.matrix(x), list(map(mpmath.mpf, u)), mpmath.mpf(dt)
        eye = mpmath.eye(4)
        if integrator == "euler":
            return eye + dt * mpmath.matrix(fa(*x, *u)), dt * mpmath.matrix(fb(*x, *u))
        y, sx, su = x, eye, mpmath.zeros(4, 2)
        kx_sum, ku_sum = mpmath.zeros(4, 4), mpmath.zeros(4, 2)
        for c, w in ((0.5, 1), (0.5, 2), (1, 2), (None, 1)):
            a, b = mpmath.matrix(fa(*y, *u)), mpmath.matrix(fb(*y, *u))
            kx, ku = a * sx, a * su + b
            kx_sum, ku_sum = kx_sum + w * kx, ku_sum + w * ku
            if c is not None:
                y = x + c * dt * mpmath.matrix(fn(*y, *u))
                sx, su = eye + c * dt * kx, c * dt * ku
        return eye + dt / 6 * kx_sum, dt / 6 * ku_sum


@check("§13 step derivatives: the chain rule through RK4's stages and Euler's, against 40-digit differences")
def _steps():
    rng = random.Random(13)
    with mpmath.workdps(40):
        h = mpmath.mpf("1e-15")
        for arm, integrator in itertools.product(ARMS, ("rk4", "euler")):
            x = [rng.uniform(-2, 2) for _ in range(2)] + [rng.uniform(-3, 3) for _ in range(2)]
            u = [rng.uniform(-2, 2) for _ in range(2)]
            a, b = step_jacobian(arm, x, u, 0.05, integrator)
            for j in range(6):
                e = [0] * 6
                e[j] = h
                plus = step_value(arm, [x[i] + e[i] for i in range(4)], [u[i] + e[4 + i] for i in range(2)], 0.05, integrator)
                minus = step_value(arm, [x[i] - e[i] for i in range(4)], [u[i] - e[4 + i] for i in range(2)], 0.05, integrator)
                col = (plus - minus) / (2 * h)
                exact = a[:, j] if j < 4 else b[:, j - 4]
                need(mpmath.norm(col - exact) < mpmath.mpf("1e-25"), f"{integrator} {arm} column {j}")


def rational_matrix(rng, rows, cols, scale=3):
    return Matrix(rows, cols, lambda i, j: sp.Rational(rng.randint(-4 * scale, 4 * scale), 4))


def box_qp(quu, qu, lo, hi):
    """argmin ½ dᵀ Quu d + Quᵀ d over lo ≤ d ≤ hi, exactly, by enumerating the active sets
    (each coordinate free, at lo or at hi) and keeping the best feasible stationary point."""
    best = None
    for mode in itertools.product(("free", "lo", "hi"), repeat=2):
        fixed = {i: (lo if s == "lo" else hi)[i] for i, s in enumerate(mode) if s != "free"}
        free = [i for i in range(2) if i not in fixed]
        d = sp.zeros(2, 1)
        for i, v in fixed.items():
            d[i] = v
        if free:
            A = quu.extract(free, free)
            r = Matrix([qu[i] + sum(quu[i, j] * d[j] for j in fixed) for i in free])
            sol = -A.inv() * r
            for k, i in enumerate(free):
                d[i] = sol[k]
        if all(lo[i] <= d[i] <= hi[i] for i in range(2)):
            val = (d.T * quu * d / 2 + qu.T * d)[0]
            if best is None or val < best[0]:
                best = (val, d)
    return best[1]


def backward_pass(As, Bs, Q, R, Qf, x_ref, u_ref, lo=None, hi=None):
    """The document's backward pass for J = Σ (xᵀ Q x + uᵀ R u) + x_Nᵀ Qf x_N (ℓ_x = 2 Q x, ℓ_xx
    = 2 Q, ...) about (x_ref, u_ref), μ = 0: the feed-forward steps, gains, the predicted
    change ΔV and V_xx at every knot. With bounds the step is the box QP's and the gain
    -Quu_ff⁻¹ Qux_f on the free rows, 0 on the clamped ones."""
    N = len(As)
    Vx, Vxx = 2 * Qf * x_ref[N], 2 * Qf
    ks, Ks, dV, Vxxs = [None] * N, [None] * N, 0, [None] * (N + 1)
    Vxxs[N] = Vxx
    for k in reversed(range(N)):
        A, B = As[k], Bs[k]
        Qx = 2 * Q * x_ref[k] + A.T * Vx
        Qu = 2 * R * u_ref[k] + B.T * Vx
        Qxx = 2 * Q + A.T * Vxx * A
        Quu = 2 * R + B.T * Vxx * B
        Qux = B.T * Vxx * A
        if lo is None:
            d, K = -Quu.inv() * Qu, -Quu.inv() * Qux
        else:
            d = box_qp(Quu, Qu, [lo[i] - u_ref[k][i] for i in range(2)], [hi[i] - u_ref[k][i] for i in range(2)])
            free = [i for i in range(2) if lo[i] - u_ref[k][i] < d[i] < hi[i] - u_ref[k][i]]
            K = sp.zeros(2, 4)
            if free:
                Kf = -Quu.extract(free, free).inv() * Qux.extract(free, list(range(4)))
                for r, i in enumerate(free):
                    K[i, :] = Kf[r, :]
        Vx = Qx + K.T * Quu * d + K.T * Qu + Qux.T * d
        Vxx = Qxx + K.T * Quu * K + K.T * Qux + Qux.T * K
        dV += (d.T * Qu)[0] + (d.T * Quu * d)[0] / 2
        ks[k], Ks[k], Vxxs[k] = d, K, Vxx
    return ks, Ks, dV, Vxxs


def lq_problem(seed, N=3):
    rng = random.Random(seed)
    As = [sp.eye(4) + rational_matrix(rng, 4, 4, 1) / 4 for _ in range(N)]
    Bs = [rational_matrix(rng, 4, 2, 1) / 2 for _ in range(N)]
    Q = sp.diag(*[sp.Rational(rng.randint(1, 8), 4) for _ in range(4)])
    R = sp.diag(*[sp.Rational(rng.randint(1, 8), 8) for _ in range(2)])
    Qf = sp.diag(*[sp.Rational(rng.randint(4, 16), 2) for _ in range(4)])
    x0 = rational_matrix(rng, 4, 1, 1)
    return As, Bs, Q, R, Qf, x0


def rollout(As, Bs, x0, us):
    xs = [x0]
    for A, B, u in zip(As, Bs, us):
        xs.append(A * xs[-1] + B * u)
    return xs


def cost(Q, R, Qf, xs, us):
    return sum((x.T * Q * x + u.T * R * u)[0] for x, u in zip(xs, us)) + (xs[-1].T * Qf * xs[-1])[0]


@check("§13 backward pass: on linear dynamics one DDP step is the exact optimum, dV its decrease, Vxx = 2 P (TVLQR's Riccati)")
def _backward_pass():
    As, Bs, Q, R, Qf, x0 = lq_problem(5)
    N = len(As)
    u_ref = [Matrix([sp.Rational(1, 2), -1])] * N
    x_ref = rollout(As, Bs, x0, u_ref)
    ks, Ks, dV, Vxxs = backward_pass(As, Bs, Q, R, Qf, x_ref, u_ref)
    # The forward pass with α = 1: u_k = ū_k + k_k + K_k (x_k − x̄_k).
    us, xs = [], [x0]
    for k in range(N):
        us.append(u_ref[k] + ks[k] + Ks[k] * (xs[k] - x_ref[k]))
        xs.append(As[k] * xs[k] + Bs[k] * us[k])
    # The exact minimiser of J over the stacked torques: ∇J = 0, a linear system.
    syms = sp.symbols(f"w0:{2 * N}")
    ws = [Matrix(syms[2 * k:2 * k + 2]) for k in range(N)]
    J = sp.expand(cost(Q, R, Qf, rollout(As, Bs, x0, ws), ws))
    best = sp.solve([J.diff(s) for s in syms], syms, dict=True)[0]
    for k in range(N):
        need(is_zero(us[k] - ws[k].subs(best)), f"DDP torque {k} is the optimum")
    J_ref, J_opt = cost(Q, R, Qf, x_ref, u_ref), J.subs(best)
    need(is_zero(J_ref + dV - J_opt), "predicted change dV = J* - J(ū)")
    # TVLQR: P_N = Qf, K_k = (R + Bᵀ P B)⁻¹ Bᵀ P A, P_k = Q + Aᵀ P (A − B K); V_xx = 2 P and
    # the same gains (with the sign τ = τ_k − K_k δx).
    P = Qf
    need(is_zero(Vxxs[N] - 2 * P), "P_N = Qf")
    for k in reversed(range(N)):
        A, B = As[k], Bs[k]
        K = (R + B.T * P * B).inv() * B.T * P * A
        P = Q + A.T * P * (A - B * K)
        need(is_zero(Ks[k] + K), f"TVLQR gain {k}")
        need(is_zero(Vxxs[k] - 2 * P), f"Riccati P_{k}")
    need(is_zero((x0.T * P * x0)[0] - cost(Q, R, Qf, *reversed(_regulate(As, Bs, Q, R, Qf, x0)))),
         "x0ᵀ P_0 x0 is the regulator's cost")


def _regulate(As, Bs, Q, R, Qf, x0):
    """The exact optimal torques and states from x0 (for TVLQR's cost-to-go)."""
    N = len(As)
    syms = sp.symbols(f"r0:{2 * N}")
    ws = [Matrix(syms[2 * k:2 * k + 2]) for k in range(N)]
    J = sp.expand(cost(Q, R, Qf, rollout(As, Bs, x0, ws), ws))
    best = sp.solve([J.diff(s) for s in syms], syms, dict=True)[0]
    us = [w.subs(best) for w in ws]
    return us, rollout(As, Bs, x0, us)


@check("§13 box-DDP: the 2-D box QP's step, and clamped torques get no feedback (the gain is the step's derivative)")
def _box():
    rng = random.Random(11)
    found_clamped = False
    for trial in range(20):
        L = rational_matrix(rng, 2, 2, 1)
        quu = L * L.T + sp.eye(2) / 2
        qu = rational_matrix(rng, 2, 1, 2)
        qux = rational_matrix(rng, 2, 4, 1)
        lo, hi = [sp.Rational(-1, 2), sp.Rational(-1)], [sp.Rational(1, 2), sp.Rational(1)]
        d = box_qp(quu, qu, lo, hi)
        # KKT: the gradient vanishes on free coordinates and points out of the box on clamped ones.
        grad = quu * d + qu
        free = []
        for i in range(2):
            if lo[i] < d[i] < hi[i]:
                need(grad[i] == 0, "free coordinate stationary")
                free.append(i)
            else:
                need(grad[i] >= 0 if d[i] == lo[i] else grad[i] <= 0, "clamped coordinate: gradient points out")
        if len(free) != 1 or any(grad[i] == 0 for i in range(2) if i not in free):
            continue  # want one clamped torque with strict complementarity
        found_clamped = True
        K = sp.zeros(2, 4)
        Kf = -quu.extract(free, free).inv() * qux.extract(free, list(range(4)))
        K[free[0], :] = Kf
        # The box QP's solution as the linear term moves by Qux δx: the derivative is K.
        eps = sp.Rational(1, 10**6)
        for j in range(4):
            dx = sp.zeros(4, 1)
            dx[j] = eps
            d2 = box_qp(quu, qu + qux * dx, lo, hi)
            need(is_zero((d2 - d) / eps - K[:, j]), "gain = derivative of the box QP's step")
    need(found_clamped, "a case with one clamped torque was tried")


def run_checks(verbose=False):
    """Run every §13 check; raise AssertionError naming the first formula that fails."""
    done = []
    for section, f in CHECKS:
        f()
        done.append(section)
        if verbose:
            print("  ok", section)
    return done


def main(argv=None):
    """`derive_optimal.py` runs the checks; `derive_optimal.py step rk4|euler Q1 Q2 QD1 QD2
    [--tau T1 T2] [--dt DT] [--arm default|friction]` prints one step's Jacobians (the
    chain rule at 40 digits) as JSON, to 6 significant digits."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd")
    st = sub.add_parser("step")
    st.add_argument("integrator", choices=["rk4", "euler"])
    st.add_argument("state", type=float, nargs=4)
    st.add_argument("--tau", type=float, nargs=2, default=[0.0, 0.0])
    st.add_argument("--dt", type=float, default=0.01)
    st.add_argument("--arm", choices=sorted(ARMS), default="default")
    a = ap.parse_args(argv)
    if a.cmd != "step":
        run_checks(verbose=True)
        return 0
    A, B = step_jacobian(a.arm, a.state, a.tau, a.dt, a.integrator)
    six = lambda m: [[float(mpmath.nstr(m[i, j], 6)) for j in range(m.cols)] for i in range(m.rows)]
    print(json.dumps({"A": six(A), "B": six(B)}, separators=(",", ":")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
