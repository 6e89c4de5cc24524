#!/usr/bin/env python3
"""DFKI's system-identification pipeline re-implemented in NumPy/SciPy, independent of elbow's
Rust code: the oracle for `elbow::sysid` and the source of the held-out table in docs/sysid.md.

    python3 validation/sysid.py [--data DIR] [--research] [--json OUT]

DIR defaults to shared/data/dfki-acrobot-c1 beside the repository (or beside its parent) (the measured runs of
DFKI's real acrobot, design C.1, with the lab's identified `model_parameters.yml`).

Model (DFKI convention: q1 from the downward vertical, q2 relative to link 1):

    tau = M(q) qdd + C(q, qd) qd - G(q) + b qd + c (2/pi) atan(qd / (v + kappa |qdd|))

M11 = I1 + I2 + m2 l1^2 + 2 m2 l1 r2 cos q2 + n1^2 Ir + Ir,  M12 = I2 + m2 l1 r2 cos q2 + n2 Ir,
M22 = I2 + n2^2 Ir (rotor 1 on the base turning at n1 qd1, rotor 2 on link 1 turning at
qd1 + n2 qd2 relative to the base; DFKI's hardware n = [6, -6]);
G1 = -(m1 r1 + m2 l1) g sin q1 - m2 r2 g sin(q1 + q2),  G2 = -m2 r2 g sin(q1 + q2).
DFKI's Coulomb term cf atan(100 qd) is elbow's c (2/pi) atan(qd / v) with c = cf pi/2, v = 0.01
(kappa = 0). The Coulomb switch's width v + kappa |qdd| (kappa in seconds, one v and one kappa for
both joints) is the README protocol's view of a sharp switch: the zero-phase low-pass spreads the
friction step over a fixed *time* around a reversal, where qd ~ qdd (t - t0), so over a rate
width ~ kappa |qdd| (see `--research`).

The torques are linear in the base parameters (l1, g, n known from the base arm)

    theta = [I1 + m2 l1^2, I2, m2 r2, m1 r1 + m2 l1, Ir, b1, b2, c1, c2]

(I1, I2 about the joints): tau = Y(q, qd, qdd; v) theta, built by `regressor`. `m1`, `m2`,
`r1` and `I1` enter only through these sums, so a valid arm needs a choice (see
crates/elbow/src/sysid/).

The lab's evaluation protocol (README of the data): zero-phase Butterworth low-pass, order 3,
normalised cut-off 0.02, forwards and backwards (scipy.signal.filtfilt) on the measured torques
and rates; accelerations as the filtered gradient of the filtered gradient of the angles;
angles unfiltered; the first and last 100 rows dropped. Every error below is measured that way,
whatever preprocessing a fit itself uses.

The fit elbow ships (`elbow_fit`): the same preprocessing, each run's per-joint torque offset
absorbed by centring the run (a current-sensor offset that differs between runs; it is not part
of the arm), the runs weighted equally, rotor inertia and frictions bounded below by 0 (a valid arm),
and the Coulomb law (v, kappa) chosen by an inner leave-one-run-out cross-validation over
`COULOMB_SPEEDS` x `COULOMB_TIMES`, among the laws whose fitted arm has well-posed forward
dynamics (`well_posed`: M(q) - diag(c_i kappa / (pi v)) positive definite for every q; the
best unconstrained laws, v = 0.01-0.02 with kappa = 0.03-0.04, make qdd non-unique near rest).
`--research` prints the evidence for these choices (delays, filters, weights, friction laws).

Exits non-zero if the regressor disagrees with the closed-form model.
"""
import argparse
import gzip
import json
import os
import pathlib
import sys

import numpy as np
from scipy import optimize, signal

REPO = pathlib.Path(__file__).resolve().parent.parent
# The shared data sit beside the clone (../shared/data, as in CI) or beside the folder of
# worktrees (../../shared/data); ELBOW_SHARED_DATA overrides both.
SHARED_CANDIDATES = [pathlib.Path(p) for p in [os.environ.get("ELBOW_SHARED_DATA", "")] if p] + [
    REPO.parent / "shared" / "data", REPO.parent.parent / "shared" / "data"]
DEFAULT_DATA = next((c for c in SHARED_CANDIDATES if c.is_dir()), SHARED_CANDIDATES[-1]) / "dfki-acrobot-c1"
# The README's figures for the lab's model over the ten runs of the recording (only seven
# are shipped, so the figures over the shipped runs differ).
README_LAB_RMS = (0.159, 0.114)
GEAR = (6.0, -6.0)
TRIM = 100
BUTTER_ORDER, BUTTER_CUTOFF = 3, 0.02
COULOMB_SPEEDS = (0.01, 0.02, 0.05, 0.1, 0.2, 0.5)
# kappa (s): the Coulomb switch widens by kappa |qdd|; 0 is the rate-only law.
COULOMB_TIMES = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05)
COULOMB_LAWS = tuple((v, k) for v in COULOMB_SPEEDS for k in COULOMB_TIMES)
NAMES = ["I1 + m2 l1^2", "I2", "m2 r2", "m1 r1 + m2 l1", "Ir", "b1", "b2", "c1", "c2"]


def load_run(path):
    """Columns of a DFKI trajectory.csv(.gz) as a dict of arrays."""
    opener = gzip.open if str(path).endswith(".gz") else open
    with opener(path, "rt") as f:
        data = np.genfromtxt(f, delimiter=",", names=True)
    return {name: np.asarray(data[name], dtype=float) for name in data.dtype.names}


def load_lab_model(path):
    """model_parameters.yml (flat `key: value` lines) as a dict of floats."""
    params = {}
    for line in pathlib.Path(path).read_text().splitlines():
        if ":" in line:
            key, value = line.split(":", 1)
            params[key.strip()] = float(value)
    return params


def lowpass(x):
    b, a = signal.butter(BUTTER_ORDER, BUTTER_CUTOFF)
    return signal.filtfilt(b, a, x)


def protocol(run, shift=0, rates_from_angles=False):
    """The README's fixed preprocessing; `shift` pairs tau[i + shift] with the state at i;
    `rates_from_angles` takes q' as the filtered derivative of the angles instead of the
    filtered measured rates (choices a fit may make; the evaluation never does)."""
    t = run["time"]
    out = {}
    for j in (1, 2):
        q = run[f"pos_meas{j}"]
        out[f"q{j}"] = q
        rate = np.gradient(q, t) if rates_from_angles else run[f"vel_meas{j}"]
        out[f"qd{j}"] = lowpass(rate)
        out[f"qdd{j}"] = lowpass(np.gradient(lowpass(np.gradient(q, t)), t))
        out[f"tau{j}"] = np.roll(lowpass(run[f"tau_meas{j}"]), -shift)
    return {k: v[TRIM:-TRIM] for k, v in out.items()}


def lab_torques(s, p):
    """Inverse dynamics of DFKI's model written out term by term (not through the regressor)."""
    q1, q2, qd1, qd2, a1, a2 = (s[k] for k in ("q1", "q2", "qd1", "qd2", "qdd1", "qdd2"))
    h = p["m2"] * p["l1"] * p["r2"]
    ir, gr = p["Ir"], p["gr"]
    m11 = p["I1"] + p["I2"] + p["m2"] * p["l1"] ** 2 + 2 * h * np.cos(q2) + gr**2 * ir + ir
    m12 = p["I2"] + h * np.cos(q2) - gr * ir
    m22 = p["I2"] + gr**2 * ir
    c1 = -h * np.sin(q2) * (2 * qd1 * qd2 + qd2**2)
    c2 = h * np.sin(q2) * qd1**2
    g1 = -p["m1"] * p["g"] * p["r1"] * np.sin(q1) - p["m2"] * p["g"] * (
        p["l1"] * np.sin(q1) + p["r2"] * np.sin(q1 + q2))
    g2 = -p["m2"] * p["g"] * p["r2"] * np.sin(q1 + q2)
    f1 = p["b1"] * qd1 + p["cf1"] * np.arctan(100 * qd1)
    f2 = p["b2"] * qd2 + p["cf2"] * np.arctan(100 * qd2)
    return m11 * a1 + m12 * a2 + c1 - g1 + f1, m12 * a1 + m22 * a2 + c2 - g2 + f2


def lab_theta(p):
    """The lab's parameters as the base vector (c = cf pi/2 for v = 0.01)."""
    return np.array([p["I1"] + p["m2"] * p["l1"] ** 2, p["I2"], p["m2"] * p["r2"],
                     p["m1"] * p["r1"] + p["m2"] * p["l1"], p["Ir"], p["b1"], p["b2"],
                     p["cf1"] * np.pi / 2, p["cf2"] * np.pi / 2])


def to_elbow_basis(theta, gear=GEAR):
    """The same model in the basis of elbow::sysid (BASE_NAMES there): rotor 1's inertia
    joins the first parameter, `J1 + m2 l1^2 + n1^2 Ir1`, and the order puts Ir last."""
    z, i2, m2r2, first, ir, b1, b2, c1, c2 = theta
    return np.array([z + gear[0] ** 2 * ir, i2, m2r2, first, b1, b2, c1, c2, ir])


def coulomb_law(v):
    """(v, kappa) from a Coulomb speed `v` (kappa = 0) or a pair (v, kappa)."""
    return (float(v), 0.0) if np.isscalar(v) else (float(v[0]), float(v[1]))


def coulomb_column(qd, qdd, v):
    """(2/pi) atan(qd / (v + kappa |qdd|)): the Coulomb regressor column of one joint."""
    v0, kappa = coulomb_law(v)
    return 2 / np.pi * np.arctan(qd / (v0 + kappa * np.abs(qdd)))


def regressor(s, l1, g, v=0.01, gear=GEAR):
    """Y1, Y2 (n x 9): tau_j = Y_j theta; `v` is the Coulomb speed or a pair (v, kappa)."""
    q1, q2, qd1, qd2, a1, a2 = (s[k] for k in ("q1", "q2", "qd1", "qd2", "qdd1", "qdd2"))
    z = np.zeros_like(q1)
    c2, s2, s12 = np.cos(q2), np.sin(q2), np.sin(q1 + q2)
    n1, n2 = gear
    y1 = [a1, a1 + a2,
          l1 * (c2 * (2 * a1 + a2) - s2 * (2 * qd1 * qd2 + qd2**2)) + g * s12,
          g * np.sin(q1), (n1**2 + 1) * a1 + n2 * a2, qd1, z,
          coulomb_column(qd1, a1, v), z]
    y2 = [z, a1 + a2, l1 * (c2 * a1 + s2 * qd1**2) + g * s12, z,
          n2 * a1 + n2**2 * a2, z, qd2, z, coulomb_column(qd2, a2, v)]
    return np.stack(y1, 1), np.stack(y2, 1)


def rms(x):
    return float(np.sqrt(np.mean(np.square(x))))


def errors(theta, s, l1, g, v):
    y1, y2 = regressor(s, l1, g, v)
    return rms(y1 @ theta - s["tau1"]), rms(y2 @ theta - s["tau2"])


def least_squares(samples, l1, g, v, centre=False, equal_runs=False, w2=1.0):
    """Stacked least squares over runs; `centre` removes each run's per-joint mean (the fit
    with a free torque offset per run and joint, by Frisch-Waugh-Lovell)."""
    rows, rhs = [], []
    for s in samples:
        y1, y2 = regressor(s, l1, g, v)
        t1, t2 = s["tau1"], s["tau2"]
        if centre:
            y1, y2 = y1 - y1.mean(0), y2 - y2.mean(0)
            t1, t2 = t1 - t1.mean(), t2 - t2.mean()
        w = 1 / np.sqrt(len(t1)) if equal_runs else 1.0
        rows += [w * y1, w * w2 * y2]
        rhs += [w * t1, w * w2 * t2]
    return np.linalg.lstsq(np.vstack(rows), np.concatenate(rhs), rcond=None)[0]


def plain_fit(samples, l1, g):
    return least_squares(samples, l1, g, 0.01), 0.01


def normal_equations(s, l1, g, v):
    """One run's centred, equally weighted contribution (A^T A, A^T y) to the fit, cached:
    the runs' sums are the least-squares problem of any subset of runs."""
    key = (id(s), coulomb_law(v))
    if key not in _GRAM:
        y1, y2 = regressor(s, l1, g, v)
        a = np.vstack([y1 - y1.mean(0), y2 - y2.mean(0)]) / np.sqrt(len(y1))
        y = np.concatenate([s["tau1"] - s["tau1"].mean(), s["tau2"] - s["tau2"].mean()]) / np.sqrt(len(y1))
        _GRAM[key] = (a.T @ a, a.T @ y, errors_fn(y1, y2, s))
    return _GRAM[key]


_GRAM = {}


def errors_fn(y1, y2, s):
    return lambda theta: (rms(y1 @ theta - s["tau1"]), rms(y2 @ theta - s["tau2"]))


# Lower bounds of a valid arm on the base parameters: Ir, b and c >= 0 (elbow refuses negative
# friction or rotor inertia); the inertias and moments are left free (M > 0 is checked after).
LOWER = np.array([-np.inf, -np.inf, -np.inf, -np.inf, 0, 0, 0, 0, 0])


def solve_runs(parts):
    """min |A theta - y|^2 subject to LOWER <= theta, from the summed normal equations
    (A^T A = R^T R, so the problem is |R theta - R^-T A^T y|^2 up to a constant)."""
    gram, rhs = sum(p[0] for p in parts), sum(p[1] for p in parts)
    r = np.linalg.cholesky(gram).T
    return optimize.lsq_linear(r, np.linalg.solve(r.T, rhs), bounds=(LOWER, np.inf),
                               method="bvls", tol=1e-14).x


def well_posed(theta, v, l1, gear=GEAR):
    """True if the forward dynamics of the fitted arm has one solution qdd for every state:
    q'' -> M(q) q'' + f(q', q'') is strictly monotone when M(q) - diag(c_i kappa / (pi v)) is
    positive definite for every q, since |d f_i / d q''_i| <= c_i kappa / (pi v) (the atan's
    slope x/(1+x^2) <= 1/2 times 2 c kappa / (pi w), w = v + kappa |q''| >= v). M11 - d1 is linear
    and det is concave in cos q2, so cos q2 = +-1 decide. kappa = 0 is always well posed."""
    v0, kappa = coulomb_law(v)
    z, i2, m2r2, _, ir, _, _, c1, c2 = theta
    n1, n2 = gear
    d1, d2 = c1 * kappa / (np.pi * v0), c2 * kappa / (np.pi * v0)
    for c in (-1.0, 1.0):
        m11 = z + i2 + 2 * m2r2 * l1 * c + (n1**2 + 1) * ir - d1
        m12 = i2 + m2r2 * l1 * c + n2 * ir
        m22 = i2 + n2**2 * ir - d2
        if m11 <= 0 or m22 <= 0 or m11 * m22 - m12**2 <= 0:
            return False
    return True


def elbow_fit(samples, l1, g, laws=COULOMB_LAWS, require_well_posed=True):
    """Centred, equal-run least squares with the Coulomb law (v, kappa) chosen by inner
    leave-one-run-out CV over `laws` (the same as `least_squares(..., centre=True,
    equal_runs=True)`, through normal equations), among the laws whose arm fitted to all of
    `samples` is `well_posed` (unless `require_well_posed` is False). Returns theta and (v, kappa)."""
    if require_well_posed:
        laws = tuple(v for v in laws if well_posed(
            solve_runs([normal_equations(s, l1, g, v) for s in samples]), v, l1))

    def cv_error(v):
        parts = [normal_equations(s, l1, g, v) for s in samples]
        errs = [parts[k][2](solve_runs(parts[:k] + parts[k + 1:])) for k in range(len(parts))]
        e = np.mean(errs, 0)
        return e[0] + e[1]
    v = coulomb_law(min(laws, key=cv_error))
    return solve_runs([normal_equations(s, l1, g, v) for s in samples]), v


def rate_only_fit(samples, l1, g):
    """The previous shipped fit: kappa = 0, v by inner CV over `COULOMB_SPEEDS`."""
    return elbow_fit(samples, l1, g, tuple((v, 0.0) for v in COULOMB_SPEEDS))


def leave_one_run_out(samples, fit, l1, g):
    """Per held-out run: (shoulder, elbow) RMS of the fit that never saw it, and its v, kappa."""
    out = []
    for k in range(len(samples)):
        theta, v = fit([s for i, s in enumerate(samples) if i != k], l1, g)
        out.append((*errors(theta, samples[k], l1, g, v), *coulomb_law(v)))
    return out


def check_regressor(samples, lab, rng):
    """Y theta equals the closed form for the lab's arm and for random arms."""
    worst = 0.0
    for s in samples:
        for trial in range(4):
            p = dict(lab)
            if trial:
                for key in ("I1", "I2", "m1", "m2", "r1", "r2", "Ir", "b1", "b2", "cf1", "cf2"):
                    p[key] = lab[key] * rng.uniform(0.3, 3.0)
            y1, y2 = regressor(s, p["l1"], p["g"], 0.01, (p["gr"], -p["gr"]))
            t1, t2 = lab_torques(s, p)
            th = lab_theta(p)
            worst = max(worst, np.max(np.abs(y1 @ th - t1)), np.max(np.abs(y2 @ th - t2)))
    return worst


def filtered_domain(runs, l1, g, v):
    """In-sample centred RMS (mean over runs) of the physically consistent fit
    L(tau) = L(Y(q, qd, qdd)) theta, the regressor built from lightly filtered signals (cut-off
    0.1) and then low-passed like the torque: where friction's true switch shows (a diagnostic,
    not an evaluation)."""
    b, a = signal.butter(BUTTER_ORDER, 0.1)
    light = lambda x: signal.filtfilt(b, a, x)
    parts, cols = [], []
    for run in runs:
        t, s = run["time"], {}
        for j in (1, 2):
            q = run[f"pos_meas{j}"]
            s[f"q{j}"], s[f"qd{j}"] = q, light(run[f"vel_meas{j}"])
            s[f"qdd{j}"] = light(np.gradient(light(np.gradient(q, t)), t))
        y1, y2 = (lowpass_columns(y)[TRIM:-TRIM] for y in regressor(s, l1, g, v))
        t1, t2 = (lowpass(run[f"tau_meas{j}"])[TRIM:-TRIM] for j in (1, 2))
        a_ = np.vstack([y1 - y1.mean(0), y2 - y2.mean(0)]) / np.sqrt(len(t1))
        y_ = np.concatenate([t1 - t1.mean(), t2 - t2.mean()]) / np.sqrt(len(t1))
        parts.append((a_.T @ a_, a_.T @ y_))
        cols.append((y1, y2, t1, t2))
    theta = solve_runs(parts)
    return np.mean([(np.std(y1 @ theta - t1), np.std(y2 @ theta - t2)) for y1, y2, t1, t2 in cols], 0)


def lowpass_columns(y):
    b, a = signal.butter(BUTTER_ORDER, BUTTER_CUTOFF)
    return signal.filtfilt(b, a, y, axis=0)


def research(runs, samples, l1, g, lab_mean, lab):
    """Evidence table: held-out (leave-one-run-out) mean RMS relative to the lab's model.
    Rows other than the elbow fit are unbounded least squares (one choice changed at a time)."""
    def row(label, fit, prep=None, rates_from_angles=False):
        fit_samples = ([protocol(r, shift=prep or 0, rates_from_angles=rates_from_angles) for r in runs]
                       if prep or rates_from_angles else samples)
        errs = []
        for k in range(len(samples)):
            theta, v = fit([s for i, s in enumerate(fit_samples) if i != k])
            errs.append(errors(theta, samples[k], l1, g, v))
        m = np.mean(errs, 0)
        print(f"| {label:<46} | {m[0]:.4f} | {m[1]:.4f} | {1 - m[0] / lab_mean[0]:+6.1%} "
              f"| {1 - m[1] / lab_mean[1]:+6.1%} |")

    print("\n| fit (held-out, README protocol)                | shoulder | elbow | gain sh. | gain el. |")
    print("|---|---|---|---|---|")
    row("plain least squares, v = 0.01", lambda t: (least_squares(t, l1, g, 0.01), 0.01))
    for k in (-4, -2, -1, 1, 2, 4):
        row(f"tau shifted by {k:+d} samples in the fit", lambda t: (least_squares(t, l1, g, 0.01), 0.01), k)
    row("rates from filtered angles in the fit", lambda t: (least_squares(t, l1, g, 0.01), 0.01),
        rates_from_angles=True)
    for v in (0.05, 0.1, 0.2, 0.5):
        row(f"Coulomb speed v = {v}", lambda t, v=v: (least_squares(t, l1, g, v), v))
    row("runs weighted equally", lambda t: (least_squares(t, l1, g, 0.01, equal_runs=True), 0.01))
    for w2 in (0.5, 1.5):
        row(f"elbow rows weighted x{w2}", lambda t, w2=w2: (least_squares(t, l1, g, 0.01, w2=w2), 0.01))
    row("per-run torque offsets (centred runs)", lambda t: (least_squares(t, l1, g, 0.01, centre=True), 0.01))
    row("centred, equal runs, v = 0.1", lambda t: (least_squares(t, l1, g, 0.1, True, True), 0.1))
    row("previous fit (kappa = 0, v by inner CV)", lambda t: rate_only_fit(t, l1, g))
    for v, k in [(0.02, k) for k in COULOMB_TIMES[1:]] + [(0.2, 0.02)]:
        row(f"centred, equal, v = {v}, kappa = {k}", lambda t, v=v, k=k: elbow_fit(t, l1, g, ((v, k),), False))
    for k in (0.01, 0.02, 0.03):
        row(f"lab's own parameters, v = 0.01, kappa = {k}", lambda t, k=k: (lab_theta(lab), (0.01, k)))
    row("v, kappa by CV, not required well posed", lambda t: elbow_fit(t, l1, g, require_well_posed=False))
    row("elbow fit (v, kappa by CV among well-posed)", lambda t: elbow_fit(t, l1, g))
    # Bounds: the in-sample optimum of the model class (the held-out run in the fit).
    for v in (0.01, 0.1, (0.02, 0.03)):
        theta = least_squares(samples, l1, g, v)
        m = np.mean([errors(theta, s, l1, g, v) for s in samples], 0)
        print(f"| {'bound: all runs in the fit, v = ' + str(v):<46} | {m[0]:.4f} | {m[1]:.4f} "
              f"| {1 - m[0] / lab_mean[0]:+6.1%} | {1 - m[1] / lab_mean[1]:+6.1%} |")
    print("\nIn-sample centred RMS (shoulder, elbow), all runs, centred equal-run fit:")
    for v in (0.01, 0.2, (0.02, 0.03)):
        theta = elbow_fit(samples, l1, g, (coulomb_law(v),), False)[0]
        e = np.mean([[np.std(y @ theta - s[f"tau{j + 1}"]) for j, y in enumerate(regressor(s, l1, g, v))]
                     for s in samples], 0)
        f = filtered_domain(runs, l1, g, v)
        print(f"  (v, kappa) = {coulomb_law(v)}: README protocol {e[0]:.4f} {e[1]:.4f}; "
              f"filtered regressor L(Y) {f[0]:.4f} {f[1]:.4f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=pathlib.Path, default=DEFAULT_DATA)
    ap.add_argument("--research", action="store_true", help="print the evidence table")
    ap.add_argument("--json", type=pathlib.Path, help="write the numbers as JSON here")
    args = ap.parse_args()

    paths = sorted(args.data.glob("*.csv*"))
    if not paths:
        sys.exit(f"no runs in {args.data}")
    lab = load_lab_model(args.data / "model_parameters.yml")
    l1, g = lab["l1"], lab["g"]
    runs = [load_run(p) for p in paths]
    samples = [protocol(r) for r in runs]

    worst = check_regressor(samples, lab, np.random.default_rng(22))
    print(f"regressor vs closed form: max |Y theta - tau| = {worst:.1e} N m")
    if worst > 1e-12:
        sys.exit("regressor disagrees with the closed-form model")

    lab_rms = [errors(lab_theta(lab), s, l1, g, 0.01) for s in samples]
    direct = [tuple(rms(t - s[f"tau{j + 1}"]) for j, t in enumerate(lab_torques(s, lab))) for s in samples]
    assert np.allclose(lab_rms, direct, rtol=1e-12)
    pooled = [rms(np.concatenate([lab_torques(s, lab)[j] - s[f"tau{j + 1}"] for s in samples]))
              for j in range(2)]
    print(f"lab model, README protocol, {len(runs)} runs pooled: shoulder {pooled[0]:.4f}, "
          f"elbow {pooled[1]:.4f} N m (README, ten runs: {README_LAB_RMS[0]} / {README_LAB_RMS[1]})")

    plain = leave_one_run_out(samples, plain_fit, l1, g)
    ours = leave_one_run_out(samples, elbow_fit, l1, g)
    print("\n| held-out run | lab shoulder | lab elbow | LS shoulder | LS elbow | fit shoulder | fit elbow | v | kappa |")
    print("|---|---|---|---|---|---|---|---|---|")
    for p, lr, pl, ou in zip(paths, lab_rms, plain, ours):
        print(f"| {p.name.split('.')[0]} | {lr[0]:.4f} | {lr[1]:.4f} | {pl[0]:.4f} | {pl[1]:.4f} "
              f"| {ou[0]:.4f} | {ou[1]:.4f} | {ou[2]:g} | {ou[3]:g} |")
    lm, pm, om = (np.mean([r[:2] for r in x], 0) for x in (lab_rms, plain, ours))
    print(f"| mean | {lm[0]:.4f} | {lm[1]:.4f} | {pm[0]:.4f} | {pm[1]:.4f} | {om[0]:.4f} | {om[1]:.4f} | | |")
    print(f"| gain vs lab | | | {1 - pm[0] / lm[0]:.1%} | {1 - pm[1] / lm[1]:.1%} "
          f"| {1 - om[0] / lm[0]:.1%} | {1 - om[1] / lm[1]:.1%} | | |")

    if args.research:
        research(runs, samples, l1, g, lm, lab)

    theta, v = elbow_fit(samples, l1, g)
    if args.json:
        b, a = signal.butter(BUTTER_ORDER, BUTTER_CUTOFF)
        args.json.write_text(json.dumps({
            "generator": "validation/sysid.py (NumPy/SciPy)",
            "butter": {"order": BUTTER_ORDER, "cutoff": BUTTER_CUTOFF, "b": b.tolist(), "a": a.tolist()},
            "runs": [p.name for p in paths],
            "lab_theta_elbow_basis": to_elbow_basis(lab_theta(lab)).tolist(),
            "lab_rms": lab_rms, "lab_rms_pooled": pooled,
            "plain_holdout": plain, "fit_holdout": ours,
            "fit_all": {"coulomb_speed": v[0], "coulomb_time": v[1],
                        "theta_elbow_basis": to_elbow_basis(theta).tolist()},
        }, indent=1) + "\n")
    print("\nfit on all runs (v = %g rad/s, kappa = %g s):" % v)
    for name, value in zip(NAMES, theta):
        print(f"  {name:<16} {value: .6g}")


if __name__ == "__main__":
    main()
