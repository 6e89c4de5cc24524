"""elbow.regressor and elbow.identify.

Oracles: the regressor times the base parameters computed here from an arm's own fields is
that arm's inverse dynamics (joint inertias, Coulomb friction, rotors); a synthetic log of a
known arm is identified back to its base parameters; identify's report is exactly the dict
`elbow sysid --json` prints for the same files, and its arm file loads as its arm.
"""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest

import elbow

ROOT = Path(__file__).resolve().parents[3]
LAB_ARM = ROOT / "examples" / "sysid" / "dfki-c1-lab.toml"


def theta_of(arm: elbow.Arm) -> np.ndarray:
    """The base parameters of docs/sysid.md from the arm's fields."""
    l1, l2 = arm.link1, arm.link2
    (m1, m2), (n1, _) = (l1["mass"], l2["mass"]), arm.gear_ratio
    ir1, ir2 = arm.rotor_inertia
    b, c = arm.friction, arm.coulomb
    return np.array([
        l1["joint_inertia"] + m2 * l1["length"] ** 2 + n1**2 * ir1,
        l2["joint_inertia"],
        m2 * l2["com"],
        m1 * l1["com"] + m2 * l1["length"],
        b[0], b[1], c[0], c[1], ir2,
    ])


def test_regressor_times_theta_is_inverse_dynamics():
    arm = elbow.Arm.from_file(LAB_ARM)
    rng = np.random.default_rng(7)
    q, qd, qdd = (rng.uniform(-3, 3, (4, 5, 2)) for _ in range(3))
    y = elbow.regressor(q, qd, qdd, arm=arm)
    assert y.shape == (4, 5, 2, 9)
    tau = y @ theta_of(arm)
    np.testing.assert_allclose(tau, elbow.inverse_dynamics(arm, q, qd, qdd), rtol=1e-12, atol=1e-12)
    # One state, and broadcasting as everywhere else.
    np.testing.assert_array_equal(elbow.regressor(q[0, 0], qd[0, 0], qdd[0, 0], arm=arm), y[0, 0])
    np.testing.assert_array_equal(elbow.regressor(q, qd[0, 0], qdd, arm=arm)[1, 2],
                                  elbow.regressor(q[1, 2], qd[0, 0], qdd[1, 2], arm=arm))
    assert len(elbow.REGRESSOR_COLUMNS) == 9 and elbow.REGRESSOR_COLUMNS[1] == "J2"
    # The Coulomb column follows the rate scale: c (2/pi) atan(qd / v).
    y2 = elbow.regressor(q, qd, qdd, arm=arm, coulomb_speed=0.3)
    np.testing.assert_allclose(y2[..., 0, 6], 2 / np.pi * np.arctan(qd[..., 0] / 0.3), rtol=1e-14)
    with pytest.raises(ValueError, match="qd"):
        elbow.regressor(q, np.full_like(qd, np.nan), qdd, arm=arm)
    with pytest.raises(ValueError, match="coulomb_speed"):
        elbow.regressor(q, qd, qdd, arm=arm, coulomb_speed=0.0)


TRUTH = dict(
    link1=dict(mass=0.52, length=0.2, com=0.15, joint_inertia=0.03),
    link2=dict(mass=0.63, length=0.3, com=0.25, joint_inertia=0.05),
    gravity=9.81, friction=(0.004, 0.003), coulomb=(0.2, 0.15), coulomb_speed=0.2,
    rotor_inertia=(6e-5, 6e-5), gear_ratio=(6.0, -6.0),
)


def write_log(path: Path, k: int) -> None:
    """A DFKI-convention log of the true arm on a sum of sines (500 Hz, 12 s), gzipped."""
    arm = elbow.Arm(**TRUTH)
    t = 0.002 * np.arange(6000)
    w = [0.31 + 0.05 * k, 0.53, 0.87 - 0.04 * k]
    q = np.zeros((t.size, 2))
    qd, qdd = np.zeros_like(q), np.zeros_like(q)
    q[:, 0] = -np.pi / 2
    for j, amp in enumerate([[0.8, 0.3, 0.2], [0.6, 0.5, 0.3]]):
        for m, wm in enumerate(w):
            f = wm * (j + 1)
            q[:, j] += amp[m] * np.sin(f * t + m)
            qd[:, j] += amp[m] * f * np.cos(f * t + m)
            qdd[:, j] -= amp[m] * f * f * np.sin(f * t + m)
    tau = elbow.inverse_dynamics(arm, q, qd, qdd)
    rows = np.column_stack([t, q[:, 0] + np.pi / 2, q[:, 1], qd, tau])
    text = "time,pos_meas1,pos_meas2,vel_meas1,vel_meas2,tau_meas1,tau_meas2\n"
    text += "\n".join(",".join(repr(float(v)) for v in r) for r in rows) + "\n"
    path.write_bytes(gzip.compress(text.encode()))


@pytest.fixture(scope="module")
def logs(tmp_path_factory) -> list[Path]:
    d = tmp_path_factory.mktemp("sysid")
    paths = [d / f"run{k}.csv.gz" for k in range(4)]
    for k, p in enumerate(paths):
        write_log(p, k)
    (d / "base.toml").write_text(
        "gravity = 9.81\ngear_ratio = [6, -6]\ntorque_limit = [10, 10]\n"
        "[link1]\nmass = 0.52\nlength = 0.2\n[link2]\nmass = 0.63\nlength = 0.3\n"
    )
    return paths


def test_identify_recovers_a_known_arm(logs):
    base = elbow.Arm.from_file(logs[0].parent / "base.toml")
    res = elbow.identify([str(p) for p in logs[:3]], arm=base, holdout=logs[3])
    report = res.report
    assert report["model"] == "rotor" and report["convention"] == "dfki"
    want = theta_of(elbow.Arm(**TRUTH))
    got = np.array([b["value"] for b in report["base_parameters"]])
    # As the CLI's test: the low-pass acts on tau once and on qdd twice (under 2 %); the
    # small viscous terms share their part with the soft Coulomb term.
    tol = np.where(np.arange(9) // 2 == 2, 1e-3, 0.02 * np.abs(want))
    assert np.all(np.abs(got - want) <= tol), (got, want)
    assert [r["run"] for r in report["rmse"]["holdout"]] == ["run3"]
    # The arm is the report's parameters, with the base arm's limits; its file loads as it.
    arm = res.arm
    assert isinstance(arm, elbow.Arm)
    p = report["parameters"]
    assert arm.link2["joint_inertia"] == p["link2"]["joint_inertia"]
    assert arm.coulomb == tuple(p["coulomb"]) and arm.torque_limit == (10.0, 10.0)
    assert elbow.Arm.from_toml(res.to_toml()) == arm
    # Its inverse dynamics is the fitted regressor model.
    rng = np.random.default_rng(1)
    q, qd, qdd = (rng.uniform(-2, 2, (50, 2)) for _ in range(3))
    theta = np.array([b["value"] for b in report["base_parameters"]])
    np.testing.assert_allclose(elbow.regressor(q, qd, qdd, arm=arm) @ theta,
                               elbow.inverse_dynamics(arm, q, qd, qdd), rtol=1e-9, atol=1e-12)


def test_identify_is_elbow_sysid(logs, cli):
    base = logs[0].parent / "base.toml"
    res = elbow.identify(logs[:3], arm=elbow.Arm.from_file(base), holdout=[logs[3]],
                         leave_one_out=True)
    assert res.report == cli.json("sysid", *logs[:3], "--holdout", logs[3], "--leave-one-out",
                                  arm=base)


def test_identify_refuses_bad_input_as_the_cli_does(logs, cli, tmp_path):
    base = logs[0].parent / "base.toml"
    arm = elbow.Arm.from_file(base)
    with pytest.raises(ValueError, match="no column 'x' \\(mapped to q1"):
        elbow.identify(logs[0], arm=arm, columns="q1=x")
    with pytest.raises(ValueError, match="convention must be"):
        elbow.identify(logs[0], arm=arm, convention="hanging")
    acrobot = tmp_path / "acrobot.toml"
    acrobot.write_text("actuated = [false, true]\n" + base.read_text())
    with pytest.raises(ValueError) as e:
        elbow.identify(logs[0], arm=elbow.Arm.from_file(acrobot))
    assert str(e.value) == cli.fail("sysid", logs[0], arm=acrobot)
    assert "is passive, but the run measures torque" in str(e.value)


def test_an_arm_with_a_coulomb_time_round_trips_and_its_regressor_is_its_dynamics():
    base = elbow.Arm.from_file(LAB_ARM)
    with pytest.raises(ValueError, match="lower coulomb_time or raise coulomb_speed"):
        elbow.Arm.from_toml("coulomb_time = 5.0\n" + base.to_toml())
    arm = elbow.Arm(**{**TRUTH, "coulomb_speed": 0.2}, coulomb_time=0.02)
    assert arm.coulomb_time == 0.02
    assert elbow.Arm.from_toml(arm.to_toml()) == arm
    rng = np.random.default_rng(3)
    q, qd, qdd = (rng.uniform(-2, 2, (40, 2)) * s for s in (1, 1, 20))
    tau = elbow.regressor(q, qd, qdd, arm=arm) @ theta_of(arm)
    np.testing.assert_allclose(tau, elbow.inverse_dynamics(arm, q, qd, qdd), rtol=1e-12, atol=1e-12)
    # The Coulomb column widens with |qdd|: (2/pi) atan(qd / (v + kappa |qdd|)).
    y = elbow.regressor(q, qd, qdd, arm=arm)
    np.testing.assert_allclose(y[:, 1, 7], 2 / np.pi * np.arctan(qd[:, 1] / (0.2 + 0.02 * np.abs(qdd[:, 1]))),
                               rtol=1e-14)
