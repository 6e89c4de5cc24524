#!/usr/bin/env python3
"""Independent symbolic derivation of the 2R elbow arm: checks of every formula that
docs/derivation.md states, the errata of the source notes, and reference vectors for the
Rust tests.

Run from the repository root:
    python3 validation/derive.py            # run every check, print the errata differences
    python3 validation/derive.py --write    # ... and rewrite validation/reference.json

The tests (validation/tests/test_derive.py) import this file and call `run_checks()`; they
never write reference.json.

Nothing here is copied from the Rust code: the equations of motion come from L = T - V built
from the positions of the centres of mass, through sympy's own differentiation
(Euler-Lagrange), for general parameters. Each check restates the document's formula as it
is printed there (typed in from the text, symbol by symbol) and compares it with what is
derived here.
"""
import argparse
import functools
import json
import pathlib
import random
import sys
from types import SimpleNamespace

import mpmath
import sympy as sp

cos, sin, atan2, pi, Matrix = sp.cos, sp.sin, sp.atan2, sp.pi, sp.Matrix
half = sp.Rational(1, 2)

# Parameters (general, positive) and plain state symbols.
m1, m2, l1, l2, lc1, lc2, I1, I2, g = sp.symbols("m1 m2 l1 l2 lc1 lc2 I1 I2 g", positive=True)
b1, b2 = sp.symbols("b1 b2", nonnegative=True)
q1, q2, qd1, qd2, qdd1, qdd2 = sp.symbols("q1 q2 qd1 qd2 qdd1 qdd2", real=True)
th1, th2, thd1, thd2, thdd1, thdd2 = sp.symbols("th1 th2 thd1 thd2 thdd1 thdd2", real=True)
tau1, tau2, Fx, Fy = sp.symbols("tau1 tau2 Fx Fy", real=True)
S = Matrix([[1, 0], [-1, 1]])  # q = S theta
UNIFORM = {lc1: l1 / 2, lc2: l2 / 2, I1: m1 * l1**2 / 12, I2: m2 * l2**2 / 12}
TO_ABS = {q1: th1, q2: th2 - th1, qd1: thd1, qd2: thd2 - thd1, qdd1: thdd1, qdd2: thdd2 - thdd1}
PARAMS = (m1, m2, l1, l2, lc1, lc2, I1, I2, g)


def exact(d):
    """A substitution with decimal numbers made exact rationals (so checks stay exact)."""
    return {k: sp.Rational(str(v)) for k, v in d.items()}


def is_zero(e, syms=None, tries=6):
    """True when `e` (scalar or matrix) is identically zero: symbolically if sympy can show
    it, else at `tries` random points to 30 digits (an analytic expression that vanishes at
    random points to that precision is zero)."""
    if isinstance(e, sp.MatrixBase):
        return all(is_zero(x, syms, tries) for x in e)
    e = sp.sympify(e)
    if e == 0:
        return True
    if not e.free_symbols:  # a number: evaluate it to 40 digits
        return abs(sp.N(e, 40)) < 1e-30
    if sp.simplify(sp.expand_trig(e)) == 0:
        return True
    rng = random.Random(7)
    free = sorted(e.free_symbols, key=str)
    for _ in range(tries):
        vals = {s: sp.Float(rng.uniform(0.3, 2.0), 40) for s in free}
        if abs(sp.N(e.subs(vals), 35)) > 1e-25:
            return False
    return True


@functools.lru_cache(maxsize=None)
def model():
    """The arm derived from scratch: positions, energies, Euler-Lagrange, Christoffel C."""
    t = sp.symbols("t")
    q1f, q2f = sp.Function("q1")(t), sp.Function("q2")(t)
    Q = Matrix([q1f, q2f])
    QD = Q.diff(t)
    QDD = QD.diff(t)
    pc1 = Matrix([lc1 * cos(q1f), lc1 * sin(q1f)])
    elbow = Matrix([l1 * cos(q1f), l1 * sin(q1f)])
    pc2 = elbow + Matrix([lc2 * cos(q1f + q2f), lc2 * sin(q1f + q2f)])
    tip = elbow + Matrix([l2 * cos(q1f + q2f), l2 * sin(q1f + q2f)])
    vc1, vc2 = pc1.diff(t), pc2.diff(t)
    w1, w2 = QD[0], QD[0] + QD[1]  # absolute angular rates of the links
    T = half * (m1 * vc1.dot(vc1) + I1 * w1**2 + m2 * vc2.dot(vc2) + I2 * w2**2)
    V = g * (m1 * pc1[1] + m2 * pc2[1])
    L = T - V
    eom_t = Matrix([sp.diff(L.diff(QD[i]), t) - L.diff(Q[i]) for i in range(2)])
    subs = [({QDD[0]: qdd1, QDD[1]: qdd2}), ({QD[0]: qd1, QD[1]: qd2}), ({q1f: q1, q2f: q2})]

    def plain(e):
        for s in subs:
            e = e.subs(s)
        return sp.simplify(e)

    eom = eom_t.applyfunc(plain)
    M = Matrix(2, 2, lambda i, j: sp.simplify(eom[i].diff([qdd1, qdd2][j])))
    Vp, Tp = plain(V), plain(T)
    G = Matrix([sp.simplify(Vp.diff(v)) for v in (q1, q2)])
    rest = (eom - M * Matrix([qdd1, qdd2])).applyfunc(sp.expand)
    Cqd = (rest - G).applyfunc(sp.simplify)
    qs, qds = [q1, q2], [qd1, qd2]
    Cmat = sp.zeros(2, 2)
    for i in range(2):
        for j in range(2):
            Cmat[i, j] = sp.simplify(sum(
                half * (M[i, j].diff(qs[k]) + M[i, k].diff(qs[j]) - M[j, k].diff(qs[i])) * qds[k]
                for k in range(2)))
    return SimpleNamespace(
        T=Tp, V=Vp, M=M, G=G, Cqd=Cqd, Cmat=Cmat, eom=eom,
        elbow=elbow.applyfunc(plain), tip=tip.applyfunc(plain), pc2=pc2.applyfunc(plain),
        J=tip.applyfunc(plain).jacobian([q1, q2]))


def fast_functions(params):
    """Plain-float callables of one arm, straight from T and V of the centres of mass (no
    simplification, so they build in well under a second): M(q), tau_g(q), dT/dq(q, qd),
    C(q, qd) qd = Mdot qd - dT/dq, qdd(q, qd, tau), T(q, qd), V(q). `params` maps the names
    m1 m2 l1 l2 lc1 lc2 I1 I2 g (and optionally b1 b2) to numbers."""
    vals = {s: params[str(s)] for s in PARAMS}
    fr = (params.get("b1", 0.0), params.get("b2", 0.0))
    c1_, s1_, c12_, s12_ = cos(q1), sin(q1), cos(q1 + q2), sin(q1 + q2)
    w1, w2 = qd1, qd1 + qd2
    vc1 = Matrix([-lc1 * s1_ * w1, lc1 * c1_ * w1])
    vc2 = Matrix([-l1 * s1_ * w1 - lc2 * s12_ * w2, l1 * c1_ * w1 + lc2 * c12_ * w2])
    T = half * (m1 * vc1.dot(vc1) + I1 * w1**2 + m2 * vc2.dot(vc2) + I2 * w2**2)
    V = g * (m1 * lc1 * s1_ + m2 * (l1 * s1_ + lc2 * s12_))
    T, V = T.subs(vals), V.subs(vals)
    qd = Matrix([qd1, qd2])
    M = sp.hessian(T, (qd1, qd2))
    dTdq = Matrix([T.diff(q1), T.diff(q2)])
    Cqd = (M.diff(q1) * qd1 + M.diff(q2) * qd2) * qd - dTdq
    G = Matrix([V.diff(q1), V.diff(q2)])
    f_M = sp.lambdify((q1, q2), M.tolist(), "math")
    f_G = sp.lambdify((q1, q2), list(G), "math")
    f_dT = sp.lambdify((q1, q2, qd1, qd2), list(dTdq), "math")
    f_C = sp.lambdify((q1, q2, qd1, qd2), list(Cqd), "math")
    f_T = sp.lambdify((q1, q2, qd1, qd2), T, "math")
    f_V = sp.lambdify((q1, q2), V, "math")

    def mat(q):
        a = f_M(q[0], q[1])
        return [[float(a[0][0]), float(a[0][1])], [float(a[1][0]), float(a[1][1])]]

    def vec(a):
        return [float(a[0]), float(a[1])]

    def qdd(q, v, tau=(0.0, 0.0)):
        Mq = mat(q)
        c, gq = vec(f_C(q[0], q[1], v[0], v[1])), vec(f_G(q[0], q[1]))
        r = [tau[i] - c[i] - gq[i] - fr[i] * v[i] for i in range(2)]
        return solve2(Mq, r)

    return SimpleNamespace(
        M=mat, G=lambda q: vec(f_G(q[0], q[1])), dTdq=lambda q, v: vec(f_dT(q[0], q[1], v[0], v[1])),
        Cqd=lambda q, v: vec(f_C(q[0], q[1], v[0], v[1])), qdd=qdd, friction=fr,
        T=lambda q, v: float(f_T(q[0], q[1], v[0], v[1])), V=lambda q: float(f_V(q[0], q[1])))


def solve2(a, r):
    """x with a x = r for a 2x2 matrix (Cramer's rule)."""
    det = a[0][0] * a[1][1] - a[0][1] * a[1][0]
    return [(r[0] * a[1][1] - a[0][1] * r[1]) / det, (a[0][0] * r[1] - a[1][0] * r[0]) / det]


DEFAULT_ARM = dict(m1=1.0, m2=1.0, l1=1.0, l2=1.0, lc1=0.5, lc2=0.5, I1=1 / 12, I2=1 / 12, g=9.81)


CHECKS = []


def check(section):
    def wrap(f):
        CHECKS.append((section, f))
        return f
    return wrap


def need(cond, what):
    if not cond:
        raise AssertionError(what)


def rot(a):
    return Matrix([[cos(a), -sin(a), 0, 0], [sin(a), cos(a), 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


def trans_x(a):
    return Matrix([[1, 0, 0, a], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])


c1, s1, c2, s2 = cos(q1), sin(q1), cos(q2), sin(q2)
c12, s12 = cos(q1 + q2), sin(q1 + q2)


@check("§1 forward kinematics, both angle conventions, DH frames")
def _section1(m):
    need(is_zero(m.elbow - Matrix([l1 * c1, l1 * s1])), "elbow O1")
    need(is_zero(m.tip - Matrix([l1 * c1 + l2 * c12, l1 * s1 + l2 * s12])), "tip E, relative")
    E_abs = Matrix([l1 * cos(th1) + l2 * cos(th2), l1 * sin(th1) + l2 * sin(th2)])
    need(is_zero(m.tip.subs(TO_ABS) - E_abs), "tip E, absolute")
    # Standard DH, A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), rows (l1,0,0,q1), (l2,0,0,q2):
    # frame 1 sits at the elbow, frame 2 at the tip.
    A1, A2 = rot(q1) * trans_x(l1), rot(q2) * trans_x(l2)
    need(is_zero((A1)[:2, 3] - m.elbow), "standard DH: frame 1 at the elbow")
    need(is_zero((A1 * A2)[:2, 3] - m.tip), "standard DH: frame 2 at the tip")
    # Modified (Craig) DH, T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i), rows
    # (a_{i-1}, alpha_{i-1}, d_i, theta_i) = (0,0,0,q1), (l1,0,0,q2): frame 1 at O with angle
    # q1, frame 2 at the elbow with angle q1 + q2 (the frames the document describes).
    T1, T2 = rot(q1), trans_x(l1) * rot(q2)
    need(is_zero((T1)[:2, 3]), "Craig DH: frame 1 at the base")
    need(is_zero((T1 * T2)[:2, 3] - m.elbow), "Craig DH: frame 2 at the elbow")
    need(is_zero((T1 * T2)[:2, :2] - Matrix([[c12, -s12], [s12, c12]])), "Craig DH: frame 2 angle")
    need(is_zero((T1 * T2 * trans_x(l2))[:2, 3] - m.tip), "Craig DH: tool frame at the tip")


@check("§2 Jacobian, absolute Jacobian, singularities, manipulability, J-dot, DLS")
def _section2(m):
    J = m.J
    need(is_zero(J - Matrix([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])), "J")
    need(is_zero(J.det() - l1 * l2 * s2), "det J = l1 l2 sin q2")
    J_abs = Matrix([[-l1 * sin(th1), -l2 * sin(th2)], [l1 * cos(th1), l2 * cos(th2)]])
    E_abs = m.tip.subs(TO_ABS)
    need(is_zero(E_abs.jacobian([th1, th2]) - J_abs), "J_abs = dE/dtheta")
    need(is_zero(J.subs(TO_ABS) * S - J_abs), "J_abs = J S")
    need(is_zero((J * J.T).det() - J.det() ** 2), "det(J J^T) = det(J)^2")
    w = l1 * l2 * sp.Abs(s2)
    need(all(is_zero(sp.diff(l1 * l2 * s2, q2).subs(q2, a)) for a in (pi / 2, -pi / 2))
         and sp.Abs(s2).subs(q2, pi / 2) == 1, "w largest (= l1 l2) at q2 = +-pi/2")
    need(is_zero((m.tip.dot(m.tip)).subs(q2, pi / 2) - (l1**2 + l2**2)), "max w on r^2 = l1^2 + l2^2")
    need(w.subs(q2, 0) == 0 and w.subs(q2, pi) == 0, "w = 0 stretched and folded")
    # Acceleration: E'' = J q'' + J' q', with the document's J-dot (omega2 = qd1 + qd2).
    t = sp.symbols("t")
    f1, f2 = sp.Function("a")(t), sp.Function("b")(t)
    Et = m.tip.subs({q1: f1, q2: f2})
    Ett = Et.diff(t, 2)
    om2 = qd1 + qd2
    Jdot = Matrix([[-l1 * c1 * qd1 - l2 * c12 * om2, -l2 * c12 * om2],
                   [-l1 * s1 * qd1 - l2 * s12 * om2, -l2 * s12 * om2]])
    back = {f1.diff(t, 2): qdd1, f2.diff(t, 2): qdd2}
    back2 = {f1.diff(t): qd1, f2.diff(t): qd2}
    back3 = {f1: q1, f2: q2}
    Ett = Ett.subs(back).subs(back2).subs(back3)
    need(is_zero(Ett - (J * Matrix([qdd1, qdd2]) + Jdot * Matrix([qd1, qd2]))), "E'' = J q'' + J' q'")
    # Damped least squares: J^T (J J^T + lam^2 I)^-1 = (J^T J + lam^2 I)^-1 J^T, -> J^-1 as lam -> 0.
    lam = sp.symbols("lam", positive=True)
    Jn = J.subs(exact({l1: 1.3, l2: 0.7, q1: 0.4, q2: 1.1}))
    dls = Jn.T * (Jn * Jn.T + lam**2 * sp.eye(2)).inv()
    need(is_zero(dls - (Jn.T * Jn + lam**2 * sp.eye(2)).inv() * Jn.T), "DLS identity")
    need(is_zero(sp.limit(dls[0, 0], lam, 0) - Jn.inv()[0, 0]), "DLS -> J^-1")


def ik_doc(x, y, L1, L2, sign):
    """The document's IK (section 3) in floats: sign = +1 elbow down, -1 elbow up."""
    r2 = x * x + y * y
    c = (r2 - L1**2 - L2**2) / (2 * L1 * L2)
    s2sq = ((L1 + L2) ** 2 - r2) * (r2 - (L1 - L2) ** 2) / (2 * L1 * L2) ** 2
    q2v = mpmath.atan2(sign * mpmath.sqrt(max(s2sq, 0)), c)
    q1v = mpmath.atan2(y, x) - mpmath.atan2(L2 * mpmath.sin(q2v), L1 + L2 * mpmath.cos(q2v))
    return q1v, q2v


@check("§3 inverse kinematics: cosine rule, factored sine, beta - gamma, branches, interior angle")
def _section3(m):
    r2 = m.tip.dot(m.tip)
    need(is_zero(r2 - (l1**2 + l2**2 + 2 * l1 * l2 * c2)), "r^2 = l1^2 + l2^2 + 2 l1 l2 cos q2")
    need(is_zero(l1**2 + l2**2 - 2 * l1 * l2 * cos(pi - q2) - r2), "law of cosines, interior pi - q2")
    cq2 = (r2 - l1**2 - l2**2) / (2 * l1 * l2)
    need(is_zero(cq2 - c2), "cos q2 formula")
    R2 = sp.symbols("R2", positive=True)
    fact = ((l1 + l2) ** 2 - R2) * (R2 - (l1 - l2) ** 2) / (2 * l1 * l2) ** 2
    need(is_zero(fact - (1 - ((R2 - l1**2 - l2**2) / (2 * l1 * l2)) ** 2)), "factored sin^2 q2")
    # The elbow's side: cross(E, O1) = -l1 l2 sin q2.
    E, O1 = m.tip, m.elbow
    need(is_zero(E[0] * O1[1] - E[1] * O1[0] + l1 * l2 * s2), "cross(E, O1) = -l1 l2 sin q2")
    # The interior angle at the elbow is pi - |q2| on both branches.
    for q2v in (sp.Rational(7, 10), -sp.Rational(7, 10), sp.Rational(29, 10), -sp.Rational(29, 10)):
        a, b = Matrix([-l1 * c1, -l1 * s1]), E - O1  # elbow -> base, elbow -> tip
        ang = sp.acos((a.dot(b) / (l1 * l2)).subs({q2: q2v, q1: sp.Rational(3, 10)}))
        need(abs(sp.N(ang - (pi - abs(q2v)), 30)) < 1e-25, "interior angle pi - |q2|")
    # FK(IK) = target on both branches, all quadrants, l1 > l2 and l1 < l2; branch signs;
    # the notes' theta = +acos(...) is the elbow-down solution (q2 in (0, pi)).
    mpmath.mp.dps = 30
    rng = random.Random(3)
    f_tip = sp.lambdify((l1, l2, q1, q2), m.tip, "mpmath")
    for L1, L2 in ((1.0, 0.7), (0.6, 1.1), (1.0, 1.0)):
        for _ in range(40):
            rr = rng.uniform(abs(L1 - L2) + 1e-3, L1 + L2 - 1e-3)
            a = rng.uniform(-3.1, 3.1)
            x, y = rr * mpmath.cos(a), rr * mpmath.sin(a)
            for sign in (1, -1):
                q1v, q2v = ik_doc(x, y, L1, L2, sign)
                e = f_tip(L1, L2, q1v, q2v)
                need(abs(e[0] - x) + abs(e[1] - y) < 1e-12, "FK(IK) = target")
                need((q2v > 0) == (sign > 0), "branch sign")
                cross = x * (L1 * mpmath.cos(q1v)) * 0 + (e[0] * L1 * mpmath.sin(q1v) - e[1] * L1 * mpmath.cos(q1v))
                need((cross > 0) == (sign < 0), "elbow up iff the elbow is left of O->E")
            notes = mpmath.acos((x * x + y * y - L1**2 - L2**2) / (2 * L1 * L2))
            need(abs(notes - ik_doc(x, y, L1, L2, 1)[1]) < 1e-12, "notes' theta = elbow down")


@check("§4 statics: tau = J^T F as moments about O and O1, absolute generalised forces")
def _section4(m):
    F = Matrix([Fx, Fy])
    tau = m.J.T * F
    E, O1 = m.tip, m.elbow
    need(is_zero(tau[0] - (E[0] * Fy - E[1] * Fx)), "tau1 = moment of F about O")
    need(is_zero(tau[1] - ((E[0] - O1[0]) * Fy - (E[1] - O1[1]) * Fx)), "tau2 = moment of F about O1")
    need(is_zero(tau - Matrix([-(l1 * s1 + l2 * s12) * Fx + (l1 * c1 + l2 * c12) * Fy,
                               -l2 * s12 * Fx + l2 * c12 * Fy])), "written-out tau")
    J_abs = Matrix([[-l1 * sin(th1), -l2 * sin(th2)], [l1 * cos(th1), l2 * cos(th2)]])
    need(is_zero(J_abs.T * F - (S.T * tau).subs(TO_ABS)), "J_abs^T F = S^T tau = [tau1 - tau2, tau2]")
    notes = Matrix([[-l1 * sin(th1), l2 * cos(th1)], [-l2 * sin(th2), l2 * cos(th2)]])
    need(is_zero(J_abs.T - notes - Matrix([[0, (l1 - l2) * cos(th1)], [0, 0]])), "E4 difference")
    # E5/E6: the notes' T1, T2 (with the wall's reaction N = -F) are minus the absolute
    # generalised forces; the correct shoulder torque needs link 2's reaction.
    Nx, Ny = -Fx, -Fy
    T1n, T2n = Ny * l1 * cos(th1) - Nx * l1 * sin(th1), Ny * l2 * cos(th2) - Nx * l2 * sin(th2)
    Qabs = J_abs.T * F
    need(is_zero(T1n + Qabs[0]) and is_zero(T2n + Qabs[1]), "notes' T = -J_abs^T F (E5 with E6)")
    # Virtual work: tau . dq = F . J dq for all dq.
    dq = Matrix(sp.symbols("dq1 dq2"))
    need(is_zero(tau.dot(dq) - F.dot(m.J * dq)), "virtual work")
    # E11: holding the uniform arm level needs the generalised forces
    # tau1 - tau2 = (m1/2 + m2) g l1 > 0 and tau2 = m2 g l2 / 2 > 0, so tau1 = both summed.
    hold = m.G.subs(UNIFORM).subs({q1: 0, q2: 0})
    need(is_zero(hold[0] - hold[1] - (m1 / 2 + m2) * g * l1), "holding level: tau1 - tau2 = (m1/2 + m2) g l1")
    need(is_zero(hold[1] - m2 * g * l2 / 2), "holding level: tau2 = m2 g l2 / 2")


@check("§5 Lagrange in absolute angles: Q = S^T (tau - B S thetadot)")
def _section5(m):
    # Euler-Lagrange in theta from L(theta) = L(q = S theta) equals S^T times the relative
    # equations; friction B qd with qd = S thetadot gives Q = S^T (tau - B S thetadot).
    B = sp.diag(b1, b2)
    eom_rel = m.eom - (Matrix([tau1, tau2]) - B * Matrix([qd1, qd2]))
    thd = Matrix([thd1, thd2])
    Q = S.T * (Matrix([tau1, tau2]) - B * S * thd)
    # Lagrangian directly in theta.
    t = sp.symbols("t")
    a, b = sp.Function("a")(t), sp.Function("b")(t)
    Lth = (m.T - m.V).subs({qd1: a.diff(t), qd2: b.diff(t) - a.diff(t)}).subs({q1: a, q2: b - a})
    el = Matrix([sp.diff(Lth.diff(v.diff(t)), t) - Lth.diff(v) for v in (a, b)])
    el = el.subs({a.diff(t, 2): thdd1, b.diff(t, 2): thdd2}).subs({a.diff(t): thd1, b.diff(t): thd2}).subs({a: th1, b: th2})
    need(is_zero(el - Q - (S.T * eom_rel).subs(TO_ABS)), "EL in theta = S^T (EL in q), Q = S^T(tau - B S thd)")
    need(is_zero(S.T * Matrix([tau1, tau2]) - Matrix([tau1 - tau2, tau2])), "S^T tau")


@check("§6 M, C qd, g, Christoffel C, h, det M, skew symmetry, absolute form, uniform rods")
def _section6(m):
    h = m2 * l1 * lc2 * s2
    Mdoc = Matrix([[I1 + I2 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2), I2 + m2 * (lc2**2 + l1 * lc2 * c2)],
                   [I2 + m2 * (lc2**2 + l1 * lc2 * c2), I2 + m2 * lc2**2]])
    need(is_zero(m.M - Mdoc), "M")
    need(is_zero(m.Cqd - Matrix([-h * (2 * qd1 * qd2 + qd2**2), h * qd1**2])), "C qd")
    need(is_zero(m.G - Matrix([g * (m1 * lc1 + m2 * l1) * c1 + g * m2 * lc2 * c12, g * m2 * lc2 * c12])), "tau_g")
    need(is_zero(m.V - g * (m1 * lc1 * s1 + m2 * (l1 * s1 + lc2 * s12))), "V")
    need(is_zero(m.T - half * (Matrix([qd1, qd2]).T * m.M * Matrix([qd1, qd2]))[0]), "T = 1/2 qd^T M qd")
    # |v_c2|^2 with omega2 = qd1 + qd2.
    om2 = qd1 + qd2
    vc2 = m.pc2.jacobian([q1, q2]) * Matrix([qd1, qd2])
    need(is_zero(vc2.dot(vc2) - (l1**2 * qd1**2 + lc2**2 * om2**2 + 2 * l1 * lc2 * qd1 * om2 * c2)), "|v_c2|^2")
    need(is_zero(m.M[0, 0].diff(q2) + 2 * m2 * l1 * lc2 * s2) and is_zero(m.M[0, 1].diff(q2) + h), "dM/dq2")
    # The step-by-step lines: dT/dq2, d/dt of the momenta.
    need(is_zero(m.T.diff(q2) + h * (qd1**2 + qd1 * qd2)), "dT/dq2 = -h (qd1^2 + qd1 qd2)")
    Cdoc = h * Matrix([[-qd2, -(qd1 + qd2)], [qd1, 0]])
    need(is_zero(m.Cmat - Cdoc), "Christoffel C")
    Mdot = m.M.diff(q1) * qd1 + m.M.diff(q2) * qd2
    need(is_zero(Mdot - 2 * Cdoc + (Mdot - 2 * Cdoc).T), "Mdot - 2C skew")
    detdoc = (I1 + m1 * lc1**2 + m2 * l1**2) * (I2 + m2 * lc2**2) - (m2 * l1 * lc2 * c2) ** 2
    need(is_zero(m.M.det() - detdoc), "det M")
    need(is_zero(detdoc - (I1 + m1 * lc1**2) * (I2 + m2 * lc2**2) - m2 * lc2**2 * m2 * l1**2 * s2**2 - m2 * l1**2 * I2),
         "det M = (I1 + m1 lc1^2)(I2 + m2 lc2^2) + m2 l1^2 (I2 + m2 lc2^2 s2^2) > 0")
    # Absolute angles: M_abs = S^T M S and the document's matrix form.
    M_abs = Matrix([[I1 + m1 * lc1**2 + m2 * l1**2, m2 * l1 * lc2 * cos(th2 - th1)],
                    [m2 * l1 * lc2 * cos(th2 - th1), I2 + m2 * lc2**2]])
    need(is_zero((S.T * m.M * S).subs(TO_ABS) - M_abs), "M_abs = S^T M S")
    rest_abs = Matrix([-m2 * l1 * lc2 * sin(th2 - th1) * thd2**2, m2 * l1 * lc2 * sin(th2 - th1) * thd1**2])
    g_abs = Matrix([g * (m1 * lc1 + m2 * l1) * cos(th1), g * m2 * lc2 * cos(th2)])
    lhs = M_abs * Matrix([thdd1, thdd2]) + rest_abs + g_abs
    need(is_zero(lhs - (S.T * m.eom).subs(TO_ABS)), "absolute form = S^T (relative form)")
    eom_abs = (S.T * m.eom).subs(UNIFORM).subs(TO_ABS)
    doc1 = ((m1 / 3 + m2) * l1**2 * thdd1 + m2 * l1 * l2 / 2 * cos(th2 - th1) * thdd2
            - m2 * l1 * l2 / 2 * sin(th2 - th1) * thd2**2 + (m1 / 2 + m2) * g * l1 * cos(th1))
    doc2 = (m2 * l2**2 / 3 * thdd2 + m2 * l1 * l2 / 2 * cos(th2 - th1) * thdd1
            + m2 * l1 * l2 / 2 * sin(th2 - th1) * thd1**2 + m2 * g * l2 / 2 * cos(th2))
    need(is_zero(eom_abs[0] - doc1) and is_zero(eom_abs[1] - doc2), "uniform-rod absolute equations")
    # Poses: level V = 0; straight up V = g (m1 lc1 + m2 (l1 + lc2)), tau_g = 0.
    need(m.V.subs({q1: 0, q2: 0}) == 0, "V level")
    need(is_zero(m.V.subs({q1: pi / 2, q2: 0}) - g * (m1 * lc1 + m2 * (l1 + lc2))), "V up")
    need(is_zero(m.G.subs({q1: pi / 2, q2: 0})), "tau_g up")


@check("§7 spring law: tau with E0 = O, energy conservation needs B = 0 and K symmetric, rest pose")
def _section7(m):
    k = sp.symbols("k", positive=True)
    tau_s = m.J.T * (-k * m.tip)
    need(is_zero(tau_s[0]) and is_zero(tau_s[1] - k * l1 * l2 * s2), "tau1 = 0, tau2 = k l1 l2 sin q2")
    # Power: d/dt [T + 1/2 e^T K e] along the closed loop M qdd + C qd + tau_g + B qd = J^T(-K e) + tau_g.
    k11, k12, k21, k22, x0, y0 = sp.symbols("k11 k12 k21 k22 x0 y0", real=True)
    K = Matrix([[k11, k12], [k21, k22]])
    B = sp.diag(b1, b2)
    e = m.tip - Matrix([x0, y0])
    qd = Matrix([qd1, qd2])
    edot = m.J * qd
    # dT/dt = qd^T (tau - tau_g - B qd) (power balance of the arm, from Mdot - 2C skew).
    d11, d12, d22 = sp.symbols("d11 d12 d22", real=True)
    D = Matrix([[d11, d12], [d12, d22]])
    tau = m.J.T * (-K * e - D * edot) + m.G
    dT = (qd.T * (tau - m.G - B * qd))[0]
    dU = (half * (edot.T * K * e + e.T * K * edot))[0]
    rate = sp.expand(dT + dU)
    skew = (half * (edot.T * (K.T - K) * e))[0]
    loss = (qd.T * (B + m.J.T * D * m.J) * qd)[0]
    need(is_zero(rate - (skew - loss)), "d/dt (T + U) = 1/2 edot^T (K^T - K) e - qd^T (B + J^T D J) qd")
    need(not is_zero(skew.subs({k12: 1, k21: 0})), "an asymmetric K pumps energy")
    # With E0 at the base, K = k I: U = 1/2 k |E|^2 = 1/2 k (l1^2 + l2^2 + 2 l1 l2 c2) is least
    # at q2 = pi (folded, |E| = |l1 - l2|), where tau = 0: the damped arm settles folded.
    U0 = half * k * m.tip.dot(m.tip)
    need(is_zero(U0 - half * k * (l1**2 + l2**2 + 2 * l1 * l2 * c2)), "U with E0 = O")
    need(is_zero(tau_s.subs(q2, pi)), "folded: no spring torque")
    # E13 with E4 and E6: the notes' J_abs^T (+k E) is minus the correct S^T tau.
    J_abs = Matrix([[-l1 * sin(th1), -l2 * sin(th2)], [l1 * cos(th1), l2 * cos(th2)]])
    E_abs = m.tip.subs(TO_ABS)
    need(is_zero(J_abs.T * (k * E_abs) + (S.T * tau_s).subs(TO_ABS)), "E13: the notes command -Q")


@check("§8 linearisation, the four equilibria, their unstable-mode counts, lc2 = 0 lines")
def _section8(m):
    B = sp.diag(b1, b2)
    qd = Matrix([qd1, qd2])
    tau = Matrix([tau1, tau2])
    # The document's dqdd/dx_j = M^-1 (-(dM/dx_j) qdd - dn/dx_j) against differentiating
    # qdd = M^-1 (tau - n) directly, for one arm (exact rationals) at one state.
    arm = exact({m1: 1.3, m2: 0.8, l1: 0.9, l2: 1.1, lc1: 0.4, lc2: 0.6, I1: 0.07, I2: 0.09, g: 9.81,
                 b1: 0.2, b2: 0.1})
    at = exact({q1: 0.3, q2: -0.8, qd1: 0.5, qd2: -1.2, tau1: 1.1, tau2: -0.4})
    Ma = m.M.subs(arm)
    n = (m.Cqd + m.G + B * qd).subs(arm)
    qdd = Ma.adjugate() * (tau - n) / Ma.det()
    Minv_at = Ma.subs(at).inv()
    qdd_at = qdd.subs(at)
    for xj in (q1, q2, qd1, qd2):
        direct = qdd.diff(xj).subs(at)
        doc = Minv_at * (-(Ma.diff(xj).subs(at)) * qdd_at - n.diff(xj).subs(at))
        need(is_zero(direct - doc), "dqdd/dx_j")
    need(is_zero(qdd.jacobian([tau1, tau2]).subs(at) - Minv_at), "dqdd/dtau = M^-1")
    # Equilibria: tau_g = 0 with G1 = g (m1 lc1 + m2 l1) > 0, G2 = g m2 lc2 > 0.
    G1, G2 = g * (m1 * lc1 + m2 * l1), g * m2 * lc2
    sols = [(-pi / 2, 0), (-pi / 2, pi), (pi / 2, pi), (pi / 2, 0)]
    names = ["both down", "link 1 down, link 2 up", "link 1 up, link 2 down", "both up"]
    expect_unstable = [0, 1, 1, 2]
    Kg = m.G.jacobian([q1, q2])
    for (a, b), nm, nu in zip(sols, names, expect_unstable):
        need(is_zero(m.G.subs({q1: a, q2: b})), f"tau_g = 0 at {nm}")
        Kq = Kg.subs({q1: a, q2: b})
        need(is_zero(Kq.det() - {0: G1 * G2, 1: -G1 * G2, 2: G1 * G2}[nu]), f"det dtau_g/dq at {nm}")
        tr = sp.simplify(Kq.trace())
        # Negative eigenvalues of the symmetric 2x2: none if det > 0 and tr > 0; one if
        # det < 0; two if det > 0 and tr < 0.
        if nu == 0:
            need(is_zero(tr - (G1 + 2 * G2)), "trace")
            need(is_zero(Kq - Matrix([[G1 + G2, G2], [G2, G2]])), "hanging stiffness")
        if nu == 2:
            need(is_zero(tr + (G1 + 2 * G2)), "trace up")
    # cos q1 = 0 and cos(q1 + q2) = 0 are the only solutions (G1, G2 > 0).
    s = sp.solve([m.G[1] / (g * m2 * lc2), (m.G[0] - m.G[1]) / G1], [q1, q2], dict=True)
    need(len(s) >= 2, "solve tau_g = 0")
    for d in s:
        need(is_zero(cos(d[q1])) and is_zero(cos(d[q1] + d[q2])), "every root has cos q1 = cos(q1+q2) = 0")
    # lc2 = 0: tau_g = [G1 c1, 0]: every q2 with q1 = +-pi/2 is an equilibrium (two lines).
    need(is_zero(m.G.subs(lc2, 0).subs(q1, pi / 2)), "lc2 = 0: lines of equilibria")


@check("§9 the tip's inertia Lambda = (J M^-1 J^T)^-1 = J^-T M J^-1, det Lambda -> oo")
def _section9(m):
    pt = exact({m1: 1.3, m2: 0.8, l1: 0.9, l2: 1.1, lc1: 0.4, lc2: 0.6, I1: 0.07, I2: 0.09, q1: 0.3, q2: 0.9})
    J, M = m.J.subs(pt), m.M.subs(pt)
    lam1 = (J * M.inv() * J.T).inv()
    lam2 = J.T.inv() * M * J.inv()
    need(is_zero(lam1 - lam2), "Lambda identity")
    need(is_zero(lam1.det() * (J.det()) ** 2 - M.det()), "det Lambda = det M / det J^2")
    need(is_zero(m.J.det() ** 2 - (l1 * l2 * s2) ** 2), "det J^2 = (l1 l2 sin q2)^2 -> 0")


@check("§10 Legendre identity dH/dq|p = -dT/dq|qd + dV/dq; symplectic Euler (implicit p, explicit q)")
def _section10(m):
    p1s, p2s = sp.symbols("p1 p2", real=True)
    p = Matrix([p1s, p2s])
    Minv = m.M.inv()
    H = (half * p.T * Minv * p)[0] + m.V
    v = Minv * p  # qd as a function of (q, p)
    dTdq_at_v = m.T.diff(q2).subs({qd1: v[0], qd2: v[1]}, simultaneous=True)
    need(is_zero(H.diff(q1) - m.V.diff(q1)), "dH/dq1 = dV/dq1 (M has no q1)")
    need(is_zero(H.diff(q2) - (-dTdq_at_v + m.V.diff(q2))), "Legendre: dH/dq = -dT/dq + dV/dq")
    need(is_zero(H.diff(p1s) - v[0]) and is_zero(H.diff(p2s) - v[1]), "dH/dp = M^-1 p")


@check("§11 underactuated arms: collocated PFL makes qdd_a = y, dE/dt = qd^T (tau - B qd), no gravity = uncontrollable")
def _section11(m):
    B = sp.diag(b1, b2)
    qd = Matrix([qd1, qd2])
    n = m.Cqd + m.G + B * qd
    y, ke, Et = sp.symbols("y k_e Etilde", real=True)
    for a in (0, 1):  # the actuated joint: 1 = acrobot (elbow driven), 0 = pendubot
        p = 1 - a
        # The document's torque, as printed: tau_a = (M_aa - M_ap^2/M_pp) y + n_a - (M_ap/M_pp) n_p.
        Maa, Map, Mpp = m.M[a, a], m.M[a, p], m.M[p, p]
        tau_a = (Maa - Map**2 / Mpp) * y + n[a] - Map / Mpp * n[p]
        tau = sp.zeros(2, 1)
        tau[a] = tau_a
        qdd = m.M.adjugate() * (tau - n) / m.M.det()
        need(is_zero(qdd[a] - y), f"PFL: qdd_{a + 1} = y with joint {p + 1} passive")
        # Adding the pumping torque u_e to tau_a adds M^-1_aa u_e to qdd_a, not zero: the
        # pumping disturbs the PFL, which is why the law is tuned, not exact.
        tau_e = tau.copy()
        tau_e[a] += ke
        qdd_e = m.M.adjugate() * (tau_e - n) / m.M.det()
        need(is_zero(qdd_e[a] - y - m.M.inv()[a, a] * ke), "u_e enters through M^-1_aa")
    # Passivity: along the motion dE/dt = qd^T tau - qd^T B qd, so with tau_p = 0 only the
    # actuated joint moves energy: dE/dt = qd_a tau_a - qd^T B qd.
    E = m.T + m.V
    qdd = m.M.inv() * (Matrix([tau1, tau2]) - n)
    dE = sum(E.diff(v) * d for v, d in zip((q1, q2, qd1, qd2), (qd1, qd2, qdd[0], qdd[1])))
    need(is_zero(dE - (qd.T * Matrix([tau1, tau2]))[0] + (qd.T * B * qd)[0]), "dE/dt = qd^T tau - qd^T B qd")
    # With u_e = -k_e (E - E_eq) qd_a alone on a frictionless arm, d/dt (E - E_eq)^2 / 2 =
    # -k_e (E - E_eq)^2 qd_a^2 <= 0: the energy error never grows.
    need(is_zero(Et * (qd1 * (-ke * Et * qd1)) + ke * Et**2 * qd1**2), "energy Lyapunov rate")
    # Linearised at rest anywhere with g = 0 and one passive joint: A = [[0, I], [0, -M^-1 B]],
    # B_u = [0; M^-1 e_a]; the controllability matrix has rank 2 < 4 (no gain can balance).
    at = exact({m1: 1.0, m2: 1.0, l1: 1.0, l2: 2.0, lc1: 0.5, lc2: 1.0, I1: 0.083, I2: 0.33,
                b1: 0.1, b2: 0.1, q1: 0.7, q2: -0.4})
    Mi = m.M.subs(at).inv()
    A = sp.zeros(4, 4)
    A[0:2, 2:4] = sp.eye(2)
    A[2:4, 2:4] = -Mi * B.subs(at)
    for a in (0, 1):
        Bu = sp.zeros(4, 1)
        Bu[2:4, 0] = Mi[:, a]
        ctrb = Bu.row_join(A * Bu).row_join(A**2 * Bu).row_join(A**3 * Bu)
        # Friction couples the passive joint's rate in (rank 3); without it, rank 2. Either
        # way a mode at s = 0 (where the arm rests) is out of reach.
        need(ctrb.rank() == 3, "g = 0 with a passive joint and friction: rank 3")
        A0 = A.copy()
        A0[2:4, 2:4] = sp.zeros(2, 2)
        c0 = Bu.row_join(A0 * Bu).row_join(A0**2 * Bu).row_join(A0**3 * Bu)
        need(c0.rank() == 2, "g = 0 with a passive joint, frictionless: rank 2")
    # With gravity, at upright, the acrobot (a = 2) is controllable: rank 4.
    up = dict(at)
    up.update({q1: pi / 2, q2: 0, g: sp.Rational(981, 100)})
    Mu = m.M.subs(up).inv()
    Kg = m.G.jacobian([q1, q2]).subs(up)
    Au = sp.zeros(4, 4)
    Au[0:2, 2:4] = sp.eye(2)
    Au[2:4, 0:2] = -Mu * Kg
    Au[2:4, 2:4] = -Mu * B.subs(up)
    Bu = sp.zeros(4, 1)
    Bu[2:4, 0] = Mu[:, 1]
    ctrb = Bu.row_join(Au * Bu).row_join(Au**2 * Bu).row_join(Au**3 * Bu)
    need(ctrb.rank() == 4, "acrobot at upright with gravity: controllable")


def run_checks(verbose=False):
    """Run every check; raise AssertionError naming the first formula that fails. Returns the
    sections checked."""
    m = model()
    done = []
    for section, f in CHECKS:
        f(m)
        done.append(section)
        if verbose:
            print("  ok", section)
    import derive_arm_model  # §12 lives in its own file (it imports this one)
    import derive_optimal  # §13 too
    return done + derive_arm_model.run_checks(verbose) + derive_optimal.run_checks(verbose)


# ------------------------------------------------------------------------------------------
# Errata of the source notes (uniform rods, absolute angles th1, th2).
def notes_equations():
    notes1 = (sp.Rational(1, 3) * m1 * l1**2 * thdd1 + m2 * l2**2 * thdd1
              + m2 * l1 * l2 / 2 * thdd2 * cos(th2 - th1)
              - m2 * l1 * l2 / 2 * thd2 * (thd2 - thd1) * sin(th2 - th1)
              - m1 * g * l1 / 2 * cos(th1) - m2 * g * l1 * cos(th1))
    notes2 = (sp.Rational(1, 3) * m2 * l2**2 * thdd2 + sp.Rational(1, 4) * m2 * l2**2 * thdd2
              + m2 * l1 * l2 / 2 * thdd1 * cos(th2 - th1)
              - m2 * l1 * l2 / 2 * thd1 * (thd2 - thd1) * sin(th2 - th1)
              - m2 * g * l2 / 2 * cos(th2))
    vc2sq = (l1 * thd1) ** 2 + (l2 / 2 * thd2) ** 2 + 2 * l1 * thd1 * l2 / 2 * thd2 * cos(th2 - th1)
    Tnotes = (half * sp.Rational(1, 3) * m1 * l1**2 * thd1**2
              + half * sp.Rational(1, 3) * m2 * l2**2 * thd2**2 + half * m2 * vc2sq)
    return notes1, notes2, Tnotes


@check("errata: the notes' kinetic energy and equations of motion against the derivation")
def _errata(m):
    notes1, notes2, Tnotes = notes_equations()
    eom_abs = (S.T * m.eom).subs(UNIFORM).subs(TO_ABS)
    Tabs = m.T.subs(UNIFORM).subs(TO_ABS)
    need(is_zero(Tnotes - Tabs - m2 * l2**2 * thd2**2 / 8), "E7: T_notes - T = m2 l2^2 thd2^2 / 8")
    d1 = sp.expand(eom_abs[0] - notes1)
    # E8 (l1^2 vs l2^2), E9 (theta-dot products), E11 (gravity sign) in joint 1.
    need(is_zero(d1.coeff(thdd1) - m2 * (l1**2 - l2**2)), "E8")
    need(is_zero(d1.coeff(g) - (m1 + 2 * m2) * l1 * cos(th1)), "E11 joint 1: twice the gravity term")
    d2 = sp.expand(eom_abs[1] - notes2)
    need(is_zero(d2.coeff(thdd2) + m2 * l2**2 / 4), "E10")
    need(is_zero(d2.coeff(g) - m2 * l2 * cos(th2)), "E11 joint 2")
    need(is_zero(d1.subs({thdd1: 0, thdd2: 0, g: 0}) - m2 * l1 * l2 / 2 * thd1 * thd2 * sin(th1 - th2)), "E9 joint 1")
    need(is_zero(d2.subs({thdd1: 0, thdd2: 0, g: 0}) + m2 * l1 * l2 / 2 * thd1 * thd2 * sin(th1 - th2)), "E9 joint 2")


def rk4_worst_energy_change(accel, energy, x0, dt=1e-3, steps=2000):
    """RK4 from x0 = [a1, a2, rate1, rate2]: the largest |energy(x) - energy(x0)| seen."""
    def f(x):
        a = accel(*x)
        return [x[2], x[3], a[0], a[1]]

    x, e0, worst = list(x0), energy(*x0), 0.0
    for _ in range(steps):
        k1 = f(x)
        k2 = f([x[i] + dt / 2 * k1[i] for i in range(4)])
        k3 = f([x[i] + dt / 2 * k2[i] for i in range(4)])
        k4 = f([x[i] + dt * k3[i] for i in range(4)])
        x = [x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(4)]
        worst = max(worst, abs(energy(*x) - e0))
    return worst


def errata_energy():
    """Integrate the notes' equations (tau = 0) from rest at theta = (0.3, 1.0), default arm,
    RK4 dt = 1e-3 for 2 s, and the corrected ones: the worst change of each one's T + V (J)."""
    notes1, notes2, Tnotes = notes_equations()
    vals = {m1: 1.0, m2: 1.0, l1: 1.0, l2: 1.0, g: 9.81}
    acc = sp.solve([e.subs(vals) for e in (notes1, notes2)], [thdd1, thdd2], dict=True)[0]
    fa = sp.lambdify((th1, th2, thd1, thd2), [acc[thdd1], acc[thdd2]], "math")
    Vabs = g * (m1 * l1 / 2 * sin(th1) + m2 * (l1 * sin(th1) + l2 / 2 * sin(th2)))
    fe = sp.lambdify((th1, th2, thd1, thd2), (Tnotes + Vabs).subs(vals), "math")
    notes = rk4_worst_energy_change(fa, fe, [0.3, 1.0, 0.0, 0.0])
    f = fast_functions(DEFAULT_ARM)  # relative angles: q = (0.3, 1.0 - 0.3)
    true = rk4_worst_energy_change(lambda a, b, c, d: f.qdd([a, b], [c, d]),
                                   lambda a, b, c, d: f.T([a, b], [c, d]) + f.V([a, b]),
                                   [0.3, 0.7, 0.0, 0.0])
    return notes, true


def print_errata():
    m = model()
    notes1, notes2, Tnotes = notes_equations()
    eom_abs = (S.T * m.eom).subs(UNIFORM).subs(TO_ABS)
    print("Errata (correct minus notes), uniform rods, absolute angles:")
    print("  joint 1:", sp.simplify(sp.expand(sp.expand_trig(eom_abs[0] - notes1))))
    print("  joint 2:", sp.simplify(sp.expand(sp.expand_trig(eom_abs[1] - notes2))))
    print("  kinetic energy, notes minus correct:", sp.simplify(Tnotes - m.T.subs(UNIFORM).subs(TO_ABS)))
    J_abs = m.J.subs(TO_ABS).applyfunc(sp.simplify) * S
    notes_statics = Matrix([[-l1 * sin(th1), l2 * cos(th1)], [-l2 * sin(th2), l2 * cos(th2)]])
    print("  statics matrix, J_abs^T minus notes:", (J_abs.T - notes_statics).applyfunc(sp.simplify))


# ------------------------------------------------------------------------------------------
# Reference vectors for the Rust tests (crates/elbow/tests/reference.rs).
PARAM_SETS = {
    "uniform_rods": dict(m1=1.0, m2=1.0, l1=1.0, l2=1.0, lc1=0.5, lc2=0.5, I1=1 / 12, I2=1 / 12, g=9.81),
    # Far from uniform rods: centres of mass off mid-length, inertias not m l^2 / 12.
    "lumpy": dict(m1=2.3, m2=0.7, l1=0.9, l2=1.4, lc1=0.21, lc2=1.05, I1=0.031, I2=0.46, g=9.81),
    "spong": dict(m1=1.0, m2=1.0, l1=1.0, l2=2.0, lc1=0.5, lc2=1.0, I1=0.083, I2=0.33, g=9.81),
}


def reference():
    m = model()
    syms = PARAMS + (q1, q2, qd1, qd2)
    fn = {k: sp.lambdify(syms, v, "mpmath") for k, v in dict(
        M=m.M, C=m.Cqd, Cm=m.Cmat, G=m.G, K=m.T, V=m.V, tip=m.tip, J=m.J).items()}
    mpmath.mp.dps = 40
    rng = random.Random(20260813)
    out = {"generator": "validation/derive.py (sympy %s, Euler-Lagrange from L = K - V)" % sp.__version__,
           "convention": "relative q2; coriolis is C(q,qd) qd; qdd = M^-1 (tau - C qd - g)", "sets": []}
    fl = lambda a: [[float(a[i, j]) for j in range(a.cols)] for i in range(a.rows)]
    vec = lambda a: [float(a[i]) for i in range(a.rows)]
    for name, p in PARAM_SETS.items():
        cases = []
        for _ in range(25):
            q = [rng.uniform(-3.14, 3.14), rng.uniform(-3.14, 3.14)]
            qd = [rng.uniform(-5, 5), rng.uniform(-5, 5)]
            tau = [rng.uniform(-20, 20), rng.uniform(-20, 20)]
            args = [mpmath.mpf(v) for v in (p["m1"], p["m2"], p["l1"], p["l2"], p["lc1"], p["lc2"], p["I1"], p["I2"], p["g"])]
            args += [mpmath.mpf(v) for v in q + qd]
            Mn, Cn, Gn = (mpmath.matrix(fn[k](*args)) for k in ("M", "C", "G"))
            qdd = mpmath.lu_solve(Mn, mpmath.matrix([tau[0], tau[1]]) - Cn - Gn)
            cases.append(dict(
                q=q, qd=qd, tau=tau,
                mass_matrix=fl(Mn), coriolis=vec(Cn), coriolis_matrix=fl(mpmath.matrix(fn["Cm"](*args))),
                gravity=vec(Gn), qdd=vec(qdd),
                kinetic=float(fn["K"](*args)), potential=float(fn["V"](*args)),
                tip=vec(mpmath.matrix(fn["tip"](*args))), jacobian=fl(mpmath.matrix(fn["J"](*args))),
            ))
        out["sets"].append(dict(name=name, params=p, cases=cases))
    return out


REFERENCE = pathlib.Path(__file__).with_name("reference.json")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write", action="store_true", help="rewrite validation/reference.json")
    ap.add_argument("--energy", action="store_true",
                    help="print the errata's energy comparison as JSON (notes vs corrected)")
    a = ap.parse_args(argv)
    if a.energy:
        notes, true = errata_energy()
        print(json.dumps({"notes_J": float("%.3g" % notes), "corrected_J": float("%.3g" % true)}))
        return 0
    m = model()
    print("M =", m.M)
    print("C qd =", m.Cqd.T)
    print("tau_g =", m.G.T)
    print("Checks of docs/derivation.md:")
    run_checks(verbose=True)
    print_errata()
    if a.write:
        REFERENCE.write_text(json.dumps(reference(), indent=1) + "\n")
        print("wrote", REFERENCE)
    return 0


if __name__ == "__main__":
    sys.exit(main())
