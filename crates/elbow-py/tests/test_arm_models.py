"""Identified arms in Python: joint inertias, Coulomb friction and rotors as `elbow.Arm`
fields, their round trips (TOML, repr, pickle), the DFKI presets, and the dynamics against
the CLI's."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import elbow

# DFKI's hardware acrobot (design C.1, model 1.0): cf atan(100 qd) is c = cf pi/2, v = 0.01.
IR = 6.287203962819607e-05
HARDWARE = dict(
    link1={"mass": 0.5234602302310271, "length": 0.2, "com": 0.2, "joint_inertia": 0.031887199591513114},
    link2={"mass": 0.6255677234174437, "length": 0.3, "com": 0.25569305436052964,
           "joint_inertia": 0.05086984812807257},
    gravity=9.81, friction=(0.001, 0.001), coulomb=(0.16 * math.pi / 2, 0.12 * math.pi / 2),
    coulomb_speed=0.01, rotor_inertia=(IR, IR), gear_ratio=(6.0, -6.0),
)


def test_fields_and_round_trips():
    arm = elbow.Arm(**HARDWARE, actuated=(False, True), torque_limit=(6.0, 6.0))
    assert arm.link2 == HARDWARE["link2"]
    assert arm.coulomb == HARDWARE["coulomb"] and arm.coulomb_speed == 0.01
    assert arm.rotor_inertia == (IR, IR) and arm.gear_ratio == (6.0, -6.0)
    assert arm.actuated == (False, True)
    assert elbow.Arm.from_toml(arm.to_toml()) == arm
    assert eval(repr(arm), {"Arm": elbow.Arm}) == arm
    assert pickle.loads(pickle.dumps(arm)) == arm
    # Another arm is another arm: the round trips compare every field.
    other = elbow.Arm(**{**HARDWARE, "gear_ratio": (6.0, 6.0)}, actuated=(False, True), torque_limit=(6.0, 6.0))
    assert other != arm and pickle.loads(pickle.dumps(other)) == other


@pytest.mark.parametrize("name,actuated", [("dfki-acrobot", (False, True)), ("dfki-pendubot", (True, False))])
def test_presets(name, actuated):
    arm = elbow.Arm.preset(name)
    assert arm.actuated == actuated and arm.torque_limit == (6.0, 6.0)
    assert "joint_inertia" in arm.link1 and "joint_inertia" in arm.link2
    assert pickle.loads(pickle.dumps(arm)) == arm
    assert eval(repr(arm), {"Arm": elbow.Arm}) == arm
    # Hanging (DFKI's q = 0) is at rest.
    np.testing.assert_allclose(elbow.forward_dynamics(arm, [-math.pi / 2, 0.0], [0.0, 0.0], [0.0, 0.0]),
                               [0.0, 0.0], atol=1e-13)


def test_dynamics_equal_the_clis(cli, tmp_path):
    arm = elbow.Arm(**HARDWARE)
    p = tmp_path / "c1.toml"
    p.write_text(arm.to_toml())
    rng = np.random.default_rng(22)
    q = rng.uniform(-3, 3, (6, 2))
    qd = np.concatenate([rng.uniform(-0.05, 0.05, (3, 2)), rng.uniform(-5, 5, (3, 2))])
    tau = rng.uniform(-1, 1, (6, 2))
    qdd = elbow.forward_dynamics(arm, q, qd, tau)
    m = elbow.mass_matrix(arm, q)
    back = elbow.inverse_dynamics(arm, q, qd, qdd)
    for i in range(6):
        d = cli.json("dynamics", *q[i], *qd[i], "--tau", *tau[i], arm=p)
        np.testing.assert_allclose(m[i], d["mass_matrix"], rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(qdd[i], d["qdd"], rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(back[i], tau[i], rtol=1e-10, atol=1e-10)


def test_bad_fields_are_value_errors():
    with pytest.raises(ValueError, match="not both"):
        elbow.Arm(link1={"mass": 1, "length": 1, "inertia": 0.1, "joint_inertia": 0.3})
    with pytest.raises(ValueError, match="coulomb_speed"):
        elbow.Arm(coulomb=(0.1, 0.1), coulomb_speed=0.0)
    with pytest.raises(ValueError, match=r"rotor_inertia\[0\]"):
        elbow.Arm(rotor_inertia=(-1e-4, 0.0))
    with pytest.raises(ValueError, match="not positive definite"):
        elbow.Arm(link1={"mass": 1, "length": 0.5, "com": 0.0, "joint_inertia": 0.0},
                  link2={"mass": 0.8, "length": 0.6, "com": 0.4, "joint_inertia": 0.1})
