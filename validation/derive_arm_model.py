#!/usr/bin/env python3
"""Symbolic checks of docs/derivation.md §12 (identified arms: inertias about the joints,
smoothed Coulomb friction, rotors behind gearboxes), in the style of validation/derive.py,
whose helpers (is_zero, need, the model derived from L = T - V) it uses. derive.py's
run_checks() runs these too; run alone from the repository root:

    python3 validation/derive_arm_model.py

Nothing here is copied from the Rust code: the rotors' kinetic energy is built from the
rotors' own angles and differentiated by sympy; each formula the document prints is typed
in from the text and compared with what is derived.
"""
import functools
import pathlib
import sys

import sympy as sp

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import derive  # noqa: E402
from derive import Matrix, cos, half, is_zero, need, pi  # noqa: E402

m1, m2, l1, lc1, lc2, I1, I2, g = derive.m1, derive.m2, derive.l1, derive.lc1, derive.lc2, derive.I1, derive.I2, derive.g
q1, q2, qd1, qd2, qdd1, qdd2 = derive.q1, derive.q2, derive.qd1, derive.qd2, derive.qdd1, derive.qdd2
tau1, tau2 = derive.tau1, derive.tau2
J1, J2 = sp.symbols("J1 J2", real=True)  # about the joints; not assumed >= m lc^2
Ir1, Ir2 = sp.symbols("Ir1 Ir2", nonnegative=True)
n1, n2 = sp.symbols("n1 n2", real=True)  # gear ratios, signed
c, v, x = sp.symbols("c v x", positive=True)
c2 = cos(q2)

CHECKS = []


def check(section):
    def wrap(f):
        CHECKS.append((section, f))
        return f
    return wrap


def rotor_energy():
    """The rotors' kinetic energy from their angles: rotor 1 sits on the base and turns at
    n1 times joint 1's angle, phi1 = n1 q1; rotor 2 sits on link 1 (absolute angle q1) and
    turns at n2 times joint 2's angle relative to link 1, phi2 = q1 + n2 q2."""
    t = sp.symbols("t")
    a, b = sp.Function("a")(t), sp.Function("b")(t)
    phi1, phi2 = n1 * a, a + n2 * b
    T = half * Ir1 * phi1.diff(t) ** 2 + half * Ir2 * phi2.diff(t) ** 2
    return T.subs({a.diff(t): qd1, b.diff(t): qd2}).subs({a: q1, b: q2})


@functools.lru_cache(maxsize=None)
def full_model():
    """M, the equations of motion and the energy of the arm with rotors and joint inertias:
    derive.py's model with I = J - m lc^2, plus the rotors' energy, through Euler-Lagrange."""
    m = derive.model()
    to_joint = {I1: J1 - m1 * lc1**2, I2: J2 - m2 * lc2**2}
    Tr = rotor_energy()
    T = sp.expand(m.T.subs(to_joint) + Tr)
    qs, qds, qdds = (q1, q2), (qd1, qd2), (qdd1, qdd2)
    # d/dt dL/dqd_i - dL/dq_i with the chain rule along (qd, qdd).
    L = T - m.V
    eom = Matrix([
        sum(L.diff(qds[i]).diff(qs[k]) * qds[k] + L.diff(qds[i]).diff(qds[k]) * qdds[k] for k in range(2))
        - L.diff(qs[i]) for i in range(2)])
    M = sp.hessian(T, qds).applyfunc(sp.simplify)
    return m, Tr, T, M, eom.applyfunc(sp.expand)


@check("§12 joint inertias: M in J1, J2; rotors: M += [[n1^2 Ir1 + Ir2, n2 Ir2], [n2 Ir2, n2^2 Ir2]], C unchanged")
def _joint_inertias_and_rotors():
    m, Tr, T, M, eom = full_model()
    # The document's M with joint inertias and rotors, as printed.
    doc = Matrix([
        [J1 + J2 + m2 * l1**2 + 2 * m2 * l1 * lc2 * c2 + n1**2 * Ir1 + Ir2, J2 + m2 * l1 * lc2 * c2 + n2 * Ir2],
        [J2 + m2 * l1 * lc2 * c2 + n2 * Ir2, J2 + n2**2 * Ir2]])
    need(is_zero(M - doc), "M with joint inertias and rotors")
    # The rotors' energy alone: T_r = 1/2 Ir1 (n1 qd1)^2 + 1/2 Ir2 (qd1 + n2 qd2)^2.
    need(is_zero(Tr - (half * Ir1 * (n1 * qd1) ** 2 + half * Ir2 * (qd1 + n2 * qd2) ** 2)), "T_r")
    # The rotor terms are constant: the velocity terms C qd and gravity are the rigid arm's.
    qd, qdd = Matrix([qd1, qd2]), Matrix([qdd1, qdd2])
    rigid = (m.Cqd + m.G).subs({I1: J1 - m1 * lc1**2, I2: J2 - m2 * lc2**2})
    need(is_zero(eom - M * qdd - rigid), "eom = M qdd + C qd + tau_g (rigid C, tau_g)")
    # DFKI's hardware: Ir = [Ir, Ir], n = [gr, -gr] adds gr^2 Ir + Ir, -gr Ir, gr^2 Ir.
    Ir, gr = sp.symbols("Ir gr", positive=True)
    dfki = (M - M.subs({Ir1: 0, Ir2: 0})).subs({Ir1: Ir, Ir2: Ir, n1: gr, n2: -gr})
    need(is_zero(dfki - Matrix([[gr**2 * Ir + Ir, -gr * Ir], [-gr * Ir, gr**2 * Ir]])), "DFKI's rotor terms")
    # A rotor's kinetic energy is >= 0, so the rotor block is positive semi-definite.
    R = M - M.subs({Ir1: 0, Ir2: 0})
    need(is_zero(R - Ir1 * n1**2 * Matrix([[1, 0], [0, 0]]) - Ir2 * Matrix([[1, n2], [n2, n2**2]])), "rotor block = sum of Ir w w^T")


@check("§12 positive definite for every q iff M22 > 0 and p1 d > (b + |r|)^2; det M = p1 d - (b c2 + r)^2")
def _positive_definite():
    _, _, _, M, _ = full_model()
    b = m2 * l1 * lc2
    d = J2 + n2**2 * Ir2
    r = n2 * (1 - n2) * Ir2
    p1 = J1 + m2 * l1**2 + n1**2 * Ir1 + (1 - n2) ** 2 * Ir2
    need(is_zero(M[1, 1] - d), "M22 = d")
    need(is_zero(M.det() - (p1 * d - (b * c2 + r) ** 2)), "det M = p1 d - (b c2 + r)^2")
    # det M as a function of u = cos q2 is concave (second derivative -2 b^2), so its minimum
    # over [-1, 1] is at an end: at u = 1 when r >= 0, where (b u + r)^2 = (b + |r|)^2.
    u = sp.symbols("u", real=True)
    det_u = p1 * d - (b * u + r) ** 2
    need(is_zero(det_u.diff(u, 2) + 2 * b**2), "concave in cos q2")
    need(is_zero(det_u.subs(u, 1) - (p1 * d - (b + r) ** 2)), "u = 1 end")
    need(is_zero(det_u.subs(u, -1) - (p1 * d - (b - r) ** 2)), "u = -1 end")
    # The absolute-angle form: M_abs = S^T M S = [[p1, b cos + r], [b cos + r, d]].
    Mabs = derive.S.T * M * derive.S
    need(is_zero(Mabs - Matrix([[p1, b * c2 + r], [b * c2 + r, d]])), "M_abs with rotors")
    # A dynamically valid arm that is not a rigid body: J1 = 0.1, J2 = 0.1 < m2 lc2^2 = 0.128.
    arm = derive.exact({m2: 0.8, l1: 0.5, lc2: 0.4, J1: 0.1, J2: 0.1, Ir1: 0, Ir2: 0, n1: 1, n2: 1})
    need(sp.nsimplify(det_u.subs(arm).subs(u, 1)) > 0 and (J2 - m2 * lc2**2).subs(arm) < 0, "valid, I_c2 < 0")
    arm[J1] = 0
    # With J1 = 0 the determinant at q2 = 0 is m2 l1^2 (J2 - m2 lc2^2) < 0 (the Rust test's case).
    need(is_zero(det_u.subs(arm).subs(u, 1) - (m2 * l1**2 * (J2 - m2 * lc2**2)).subs(arm)), "J1 = 0 case")


@check("§12 smoothed Coulomb c (2/pi) atan(qd/v): limit c sign, slope 2c/(pi v), DFKI's cf atan(100 qd), dissipative, dE/dt")
def _coulomb():
    F = c * 2 / pi * sp.atan(x / v)
    need(sp.limit(F, v, 0, "+") == c, "v -> 0+: c sign(qd) for qd > 0")
    need(sp.limit(F, x, sp.oo) == c, "qd -> oo: c")
    need(is_zero(F.diff(x).subs(x, 0) - 2 * c / (pi * v)), "slope at rest 2c/(pi v)")
    cf = sp.symbols("cf", positive=True)
    dfki = F.subs({c: cf * pi / 2, v: sp.Rational(1, 100)})
    need(is_zero(dfki - cf * sp.atan(100 * x)), "c = cf pi/2, v = 0.01 is cf atan(100 qd)")
    need(is_zero(F.subs(x, -x) + F), "odd in qd, so qd F(qd) >= 0")
    # Half the size at qd = v: atan(1) = pi/4.
    need(is_zero(F.subs(x, v) - c / 2), "half size at qd = v")
    # Power balance with rotors and friction: along M qdd + C qd + tau_g + F(qd) = tau,
    # d(T + V)/dt = qd . tau - qd . F(qd).
    m, _, T, M, eom = full_model()
    b1, b2, c1s, c2s = sp.symbols("b1 b2 c1 c2", nonnegative=True)
    Fq = Matrix([b1 * qd1 + c1s * 2 / pi * sp.atan(qd1 / v), b2 * qd2 + c2s * 2 / pi * sp.atan(qd2 / v)])
    E = T + m.V.subs({I1: J1 - m1 * lc1**2, I2: J2 - m2 * lc2**2})
    # Evaluate at a point (exact rationals) to keep sympy quick: qdd from the eom.
    pt = derive.exact({m1: 0.6, m2: 0.55, l1: 0.2, lc1: 0.2, lc2: 0.32, J1: 0.027, J2: 0.054,
                       Ir1: 0.0001, Ir2: 0.0002, n1: 6, n2: -6, g: 9.81, b1: 0.001, b2: 0.002,
                       c1s: 0.15, c2s: 0.12, v: 0.01, q1: 0.3, q2: -0.7, qd1: 0.004, qd2: -1.3,
                       tau1: 0.2, tau2: -0.5})
    rhs = Matrix([tau1, tau2]) - Fq - eom.subs({qdd1: 0, qdd2: 0})  # the eom is linear in qdd
    qdd = M.subs(pt).inv() * rhs.subs(pt)
    dE = sum(E.diff(s).subs(pt) * r for s, r in zip((q1, q2, qd1, qd2), (pt[qd1], pt[qd2], qdd[0], qdd[1])))
    power = (Matrix([qd1, qd2]).T * (Matrix([tau1, tau2]) - Fq))[0].subs(pt)
    need(abs(sp.N(dE - power, 40)) < 1e-30, "dE/dt = qd.tau - qd.F(qd)")


@check("§12 DFKI's convention: q1 = q1_dfki - pi/2, their G = -tau_g, their M = elbow's with J = I_dfki")
def _dfki_convention():
    _, _, _, M, _ = full_model()
    m = derive.model()
    r1, r2, th = sp.symbols("r1 r2 theta1", real=True)
    G_dfki = Matrix([-m1 * g * r1 * sp.sin(th) - m2 * g * (l1 * sp.sin(th) + r2 * sp.sin(th + q2)),
                     -m2 * g * r2 * sp.sin(th + q2)])
    tau_g = m.G.subs({lc1: r1, lc2: r2, q1: th - pi / 2})
    need(is_zero(G_dfki + tau_g), "G_dfki(q1 + pi/2) = -tau_g(q1)")
    M_dfki = Matrix([[J1 + J2 + m2 * l1**2 + 2 * m2 * l1 * r2 * c2, J2 + m2 * l1 * r2 * c2], [J2 + m2 * l1 * r2 * c2, J2]])
    need(is_zero(M.subs({Ir1: 0, Ir2: 0, lc2: r2}) - M_dfki), "M_dfki")


def run_checks(verbose=False):
    """Run every §12 check; raise AssertionError naming the first formula that fails."""
    done = []
    for section, f in CHECKS:
        f()
        done.append(section)
        if verbose:
            print("  ok", section)
    return done


if __name__ == "__main__":
    run_checks(verbose=True)
