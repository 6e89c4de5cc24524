#!/usr/bin/env python3
"""Independent symbolic derivation of the 2R elbow arm, and reference vectors for the Rust tests.

Run from the repository root:  python3 validation/derive.py
Writes validation/reference.json (committed) and prints the errata checks of the source notes.

Nothing here is copied from the Rust code: the equations of motion come from
L = K - V built from the positions of the centres of mass, through sympy's own
differentiation (Euler-Lagrange), for general parameters.
"""
import json
import pathlib
import random

import sympy as sp

t = sp.symbols("t")
m1, m2, l1, l2, lc1, lc2, I1, I2, g = sp.symbols("m1 m2 l1 l2 lc1 lc2 I1 I2 g", positive=True)
q1f, q2f = sp.Function("q1")(t), sp.Function("q2")(t)
Q = sp.Matrix([q1f, q2f])
QD = Q.diff(t)
QDD = QD.diff(t)

# Positions of the centres of mass and of the tip (relative convention: q2 from link 1).
pc1 = sp.Matrix([lc1 * sp.cos(q1f), lc1 * sp.sin(q1f)])
pe = sp.Matrix([l1 * sp.cos(q1f), l1 * sp.sin(q1f)])
pc2 = pe + sp.Matrix([lc2 * sp.cos(q1f + q2f), lc2 * sp.sin(q1f + q2f)])
tip = pe + sp.Matrix([l2 * sp.cos(q1f + q2f), l2 * sp.sin(q1f + q2f)])
vc1, vc2 = pc1.diff(t), pc2.diff(t)
w1, w2 = QD[0], QD[0] + QD[1]  # absolute angular rates of the links

K = sp.Rational(1, 2) * (m1 * vc1.dot(vc1) + I1 * w1**2 + m2 * vc2.dot(vc2) + I2 * w2**2)
V = g * (m1 * pc1[1] + m2 * pc2[1])
L = K - V

eom = sp.Matrix([sp.diff(L.diff(QD[i]), t) - L.diff(Q[i]) for i in range(2)])

# Plain symbols for the state.
q1, q2, qd1, qd2, qdd1, qdd2 = sp.symbols("q1 q2 qd1 qd2 qdd1 qdd2", real=True)
subs = {QDD[0]: qdd1, QDD[1]: qdd2}
subs2 = {QD[0]: qd1, QD[1]: qd2}
subs3 = {q1f: q1, q2f: q2}


def plain(e):
    return sp.simplify(e.subs(subs).subs(subs2).subs(subs3))


eom = eom.applyfunc(plain)
M = sp.Matrix(2, 2, lambda i, j: sp.simplify(eom[i].diff([qdd1, qdd2][j])))
G = sp.Matrix([sp.simplify(plain(V).diff(v)) for v in (q1, q2)])
rest = (eom - M * sp.Matrix([qdd1, qdd2])).applyfunc(sp.expand)
Cqd = (rest - G).applyfunc(sp.simplify)
Kp, Vp = plain(K), plain(V)
tipp = tip.applyfunc(plain)
J = tipp.jacobian([q1, q2])

# Christoffel-form C(q, qd), independent of any hand choice.
qs, qds = [q1, q2], [qd1, qd2]
Cmat = sp.zeros(2, 2)
for i in range(2):
    for j in range(2):
        Cmat[i, j] = sp.simplify(sum(
            sp.Rational(1, 2) * (M[i, j].diff(qs[k]) + M[i, k].diff(qs[j]) - M[j, k].diff(qs[i])) * qds[k]
            for k in range(2)))
assert sp.simplify(Cmat * sp.Matrix(qds) - Cqd) == sp.zeros(2, 1)

print("M =", M)
print("C qd =", Cqd.T)
print("g =", G.T)

# ------------------------------------------------------------------------------------------
# Errata of the source notes, checked symbolically (uniform rods, absolute angles th1, th2).
th1, th2, thd1, thd2, thdd1, thdd2, tau1, tau2 = sp.symbols("th1 th2 thd1 thd2 thdd1 thdd2 tau1 tau2", real=True)
uniform = {lc1: l1 / 2, lc2: l2 / 2, I1: m1 * l1**2 / 12, I2: m2 * l2**2 / 12}
to_abs = {q1: th1, q2: th2 - th1, qd1: thd1, qd2: thd2 - thd1, qdd1: thdd1, qdd2: thdd2 - thdd1}
eom_u = eom.subs(uniform)
# Generalised forces of the absolute angles: tau_abs = S^T tau = [tau1 - tau2, tau2].
eom_abs = sp.Matrix([eom_u[0] - eom_u[1], eom_u[1]]).subs(to_abs).applyfunc(sp.simplify)
notes1 = (sp.Rational(1, 3) * m1 * l1**2 * thdd1 + m2 * l2**2 * thdd1
          + m2 * l1 * l2 / 2 * thdd2 * sp.cos(th2 - th1)
          - m2 * l1 * l2 / 2 * thd2 * (thd2 - thd1) * sp.sin(th2 - th1)
          - m1 * g * l1 / 2 * sp.cos(th1) - m2 * g * l1 * sp.cos(th1))
notes2 = (sp.Rational(1, 3) * m2 * l2**2 * thdd2 + sp.Rational(1, 4) * m2 * l2**2 * thdd2
          + m2 * l1 * l2 / 2 * thdd1 * sp.cos(th2 - th1)
          - m2 * l1 * l2 / 2 * thd1 * (thd2 - thd1) * sp.sin(th2 - th1)
          - m2 * g * l2 / 2 * sp.cos(th2))
print("\nErrata (correct minus notes), uniform rods, absolute angles:")
print("  joint 1:", sp.simplify(sp.expand(sp.expand_trig(eom_abs[0] - notes1))))
print("  joint 2:", sp.simplify(sp.expand(sp.expand_trig(eom_abs[1] - notes2))))
# Kinetic energy: the notes use (1/3) m2 l2^2 for link 2's rotation *and* add m2 v_c^2 / 2.
Kabs = Kp.subs(uniform).subs(to_abs)
vc2sq = (l1 * thd1)**2 + (l2 / 2 * thd2)**2 + 2 * l1 * thd1 * l2 / 2 * thd2 * sp.cos(th2 - th1)
Knotes = (sp.Rational(1, 2) * sp.Rational(1, 3) * m1 * l1**2 * thd1**2
          + sp.Rational(1, 2) * sp.Rational(1, 3) * m2 * l2**2 * thd2**2 + sp.Rational(1, 2) * m2 * vc2sq)
print("  kinetic energy, notes minus correct:", sp.simplify(Knotes - Kabs))
# Statics: the notes' matrix against J^T in both conventions.
Fx, Fy = sp.symbols("Fx Fy", real=True)
Jabs = J.subs(to_abs).applyfunc(sp.simplify) * sp.Matrix([[1, 0], [-1, 1]])  # dp/dtheta = J S
notes_statics = sp.Matrix([[-l1 * sp.sin(th1), l2 * sp.cos(th1)], [-l2 * sp.sin(th2), l2 * sp.cos(th2)]])
print("  statics matrix, J_abs^T minus notes:", (Jabs.T.applyfunc(sp.simplify) - notes_statics).applyfunc(sp.simplify))
print("  joint torques J^T F (relative):", (J.T * sp.Matrix([Fx, Fy])).subs(to_abs).applyfunc(sp.simplify).T)

# The corrected uniform-rod equations as printed in docs/derivation.md, section 6.
doc1 = ((m1 / 3 + m2) * l1**2 * thdd1 + m2 * l1 * l2 / 2 * sp.cos(th2 - th1) * thdd2
        - m2 * l1 * l2 / 2 * sp.sin(th2 - th1) * thd2**2 + (m1 / 2 + m2) * g * l1 * sp.cos(th1))
doc2 = (m2 * l2**2 / 3 * thdd2 + m2 * l1 * l2 / 2 * sp.cos(th2 - th1) * thdd1
        + m2 * l1 * l2 / 2 * sp.sin(th2 - th1) * thd1**2 + m2 * g * l2 / 2 * sp.cos(th2))
assert sp.simplify(sp.expand_trig(eom_abs[0] - doc1)) == 0, "doc eq. 6 joint 1"
assert sp.simplify(sp.expand_trig(eom_abs[1] - doc2)) == 0, "doc eq. 6 joint 2"
# Spring law of section 7: tau = J^T (-k E) with x0 at the base.
k = sp.symbols("k", positive=True)
tau_spring = (J.T * (-k * tipp)).applyfunc(lambda e: sp.simplify(sp.expand_trig(e)))
assert sp.simplify(tau_spring[0]) == 0 and sp.simplify(tau_spring[1] - k * l1 * l2 * sp.sin(q2)) == 0
print("  docs/derivation.md section 6 (uniform rods) and section 7 (spring) check out")

# Energy confirmation: integrate the notes' equations (tau = 0) and watch T + V (the notes' own
# energy, which their equations should conserve if they were Lagrange's) change, while the
# corrected equations keep it.
def energy_drift(eqs, energy, vals, x0, dt=1e-3, steps=2000):
    acc = sp.solve([e.subs(vals) for e in eqs], [thdd1, thdd2], dict=True)[0]
    fa = sp.lambdify((th1, th2, thd1, thd2), [acc[thdd1], acc[thdd2]], "math")
    fe = sp.lambdify((th1, th2, thd1, thd2), energy.subs(vals), "math")

    def f(x):
        a = fa(*x)
        return [x[2], x[3], a[0], a[1]]

    x, e0, worst = list(x0), fe(*x0), 0.0
    for _ in range(steps):
        k1 = f(x)
        k2 = f([x[i] + dt / 2 * k1[i] for i in range(4)])
        k3 = f([x[i] + dt / 2 * k2[i] for i in range(4)])
        k4 = f([x[i] + dt * k3[i] for i in range(4)])
        x = [x[i] + dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(4)]
        worst = max(worst, abs(fe(*x) - e0))
    return worst


vals = {m1: 1.0, m2: 1.0, l1: 1.0, l2: 1.0, g: 9.81}
Vabs = plain(V).subs(uniform).subs(to_abs)
x0 = [0.3, 1.0, 0.0, 0.0]
notes_drift = energy_drift([notes1, notes2], Knotes + Vabs, vals, x0)
true_drift = energy_drift(list(eom_abs.subs({tau1: 0, tau2: 0})), Kabs + Vabs, vals, x0)
print(f"  energy change over 2 s: notes' equations {notes_drift:.3g} J, corrected {true_drift:.3g} J")
assert notes_drift > 1e3 * true_drift

# ------------------------------------------------------------------------------------------
# Reference vectors.
syms = (m1, m2, l1, l2, lc1, lc2, I1, I2, g, q1, q2, qd1, qd2)
f_M = sp.lambdify(syms, M, "mpmath")
f_C = sp.lambdify(syms, Cqd, "mpmath")
f_Cm = sp.lambdify(syms, Cmat, "mpmath")
f_G = sp.lambdify(syms, G, "mpmath")
f_K = sp.lambdify(syms, Kp, "mpmath")
f_V = sp.lambdify(syms, Vp, "mpmath")
f_tip = sp.lambdify(syms, tipp, "mpmath")
f_J = sp.lambdify(syms, J, "mpmath")

import mpmath

mpmath.mp.dps = 40

param_sets = {
    "uniform_rods": dict(m1=1.0, m2=1.0, l1=1.0, l2=1.0, lc1=0.5, lc2=0.5, I1=1 / 12, I2=1 / 12, g=9.81),
    # Far from uniform rods: centres of mass off mid-length, inertias not m l^2 / 12.
    "lumpy": dict(m1=2.3, m2=0.7, l1=0.9, l2=1.4, lc1=0.21, lc2=1.05, I1=0.031, I2=0.46, g=9.81),
    "spong": dict(m1=1.0, m2=1.0, l1=1.0, l2=2.0, lc1=0.5, lc2=1.0, I1=0.083, I2=0.33, g=9.81),
}

rng = random.Random(20260813)
out = {"generator": "validation/derive.py (sympy %s, Euler-Lagrange from L = K - V)" % sp.__version__,
       "convention": "relative q2; coriolis is C(q,qd) qd; qdd = M^-1 (tau - C qd - g)", "sets": []}
for name, p in param_sets.items():
    cases = []
    for _ in range(25):
        q = [rng.uniform(-3.14, 3.14), rng.uniform(-3.14, 3.14)]
        qd = [rng.uniform(-5, 5), rng.uniform(-5, 5)]
        tau = [rng.uniform(-20, 20), rng.uniform(-20, 20)]
        args = [mpmath.mpf(v) for v in (p["m1"], p["m2"], p["l1"], p["l2"], p["lc1"], p["lc2"], p["I1"], p["I2"], p["g"])]
        args += [mpmath.mpf(v) for v in q + qd]
        Mn = mpmath.matrix(f_M(*args))
        Cn = mpmath.matrix(f_C(*args))
        Gn = mpmath.matrix(f_G(*args))
        rhs = mpmath.matrix([tau[0], tau[1]]) - Cn - Gn
        qdd = mpmath.lu_solve(Mn, rhs)
        fl = lambda m: [[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)]
        vec = lambda m: [float(m[i]) for i in range(m.rows)]
        cases.append(dict(
            q=q, qd=qd, tau=tau,
            mass_matrix=fl(Mn), coriolis=vec(Cn), coriolis_matrix=fl(mpmath.matrix(f_Cm(*args))),
            gravity=vec(Gn), qdd=vec(qdd),
            kinetic=float(f_K(*args)), potential=float(f_V(*args)),
            tip=vec(mpmath.matrix(f_tip(*args))), jacobian=fl(mpmath.matrix(f_J(*args))),
        ))
    out["sets"].append(dict(name=name, params=p, cases=cases))

path = pathlib.Path(__file__).with_name("reference.json")
path.write_text(json.dumps(out, indent=1) + "\n")
print("\nwrote", path)
