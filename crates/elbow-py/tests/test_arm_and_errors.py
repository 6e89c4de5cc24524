"""`elbow.Arm` (file format shared with the CLI, round trips) and bad input everywhere:
ValueError/TypeError with the library's messages, never a PanicException."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import elbow

BAD_FILES = {
    "unknown_key": "gravity = 9.81\ncolor = 'red'\n[link1]\nmass = 1\nlength = 1\n[link2]\nmass = 1\nlength = 1\n",
    "negative_mass": "[link1]\nmass = -1.0\nlength = 1\n[link2]\nmass = 1\nlength = 1\n",
    "com_negative": "[link1]\nmass = 1.0\nlength = 1\n[link2]\nmass = 1\nlength = 1\ncom = -2.5\n",
    "missing_link": "[link1]\nmass = 1.0\nlength = 1\n",
    "bad_toml": "[link1\nmass = 1\n",
    "bad_friction": "friction = [0.1, -2]\n[link1]\nmass = 1\nlength = 1\n[link2]\nmass = 1\nlength = 1\n",
    "string_value": "[link1]\nmass = 'heavy'\nlength = 1\n[link2]\nmass = 1\nlength = 1\n",
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_arm_file_errors_are_the_clis(cli, tmp_path, case):
    p = tmp_path / f"{case}.toml"
    p.write_text(BAD_FILES[case])
    want = cli.fail("info", arm=p)
    with pytest.raises(ValueError) as e:
        elbow.Arm.from_file(str(p))
    assert str(e.value) == want
    with pytest.raises(ValueError) as e:
        elbow.Arm.from_toml(BAD_FILES[case], name=str(p))
    assert str(e.value) == want


def test_arm_file_accepted_like_the_cli(cli, tmp_path):
    text = ("gravity = 9.7\nfriction = [0.1, 0.2]\ntorque_limit = [50, 20]\n"
            "[link1]\nmass = 2\nlength = 1.5\n[link2]\nmass = 0.8\nlength = 0.7\ncom = 0.3\n")
    p = tmp_path / "a.toml"
    p.write_text(text)
    arm = elbow.Arm.from_file(p)
    assert arm.link1 == {"mass": 2.0, "length": 1.5, "com": 0.75, "inertia": 2.0 * 1.5**2 / 12}
    assert arm.link2["com"] == 0.3 and arm.gravity == 9.7
    assert arm.friction == (0.1, 0.2) and arm.torque_limit == (50.0, 20.0)
    assert arm.lengths == (1.5, 0.7) and arm.reach == 2.2
    # Same numbers through the CLI with this file and with the Python arm's own to_toml.
    q = (0.4, -1.1)
    want = cli.json("dynamics", *q, 0.5, -0.2, arm=p)
    q2 = tmp_path / "b.toml"
    q2.write_text(arm.to_toml())
    assert cli.json("dynamics", *q, 0.5, -0.2, arm=q2) == want


@settings(max_examples=50, deadline=None)
@given(
    m=st.floats(1e-3, 1e3), length=st.floats(1e-3, 1e2), frac=st.floats(0, 1),
    inertia=st.floats(0, 1e2), g=st.floats(0, 100), b=st.floats(0, 10),
    lim=st.one_of(st.none(), st.floats(1e-3, 1e4)),
)
def test_to_toml_repr_and_pickle_round_trip(m, length, frac, inertia, g, b, lim):
    link = {"mass": m, "length": length, "com": frac * length, "inertia": inertia + 1e-3}
    arm = elbow.Arm(link1=link, link2=link, gravity=g, friction=(b, 2 * b),
                    torque_limit=None if lim is None else (lim, lim / 2))
    assert elbow.Arm.from_toml(arm.to_toml()) == arm
    assert eval(repr(arm), {"Arm": elbow.Arm}) == arm
    assert pickle.loads(pickle.dumps(arm)) == arm


def test_presets_and_constructor_defaults():
    assert set(elbow.Arm.presets()) == {"default", "spong", "gymnasium", "dfki-acrobot", "dfki-pendubot"}
    assert elbow.Arm() == elbow.Arm.preset("default")
    g = elbow.Arm.preset("gymnasium")
    assert g.gravity == 9.8 and g.link1 == {"mass": 1.0, "length": 1.0, "com": 0.5, "inertia": 1.0}
    with pytest.raises(ValueError, match="unknown preset 'nope'"):
        elbow.Arm.preset("nope")
    with pytest.raises(ValueError, match=r"invalid parameter link2.mass = -1: must be > 0 \(kg\)"):
        elbow.Arm(link2={"mass": -1, "length": 1})
    with pytest.raises(ValueError, match="link1: unknown key 'colour'"):
        elbow.Arm(link1={"mass": 1, "length": 1, "colour": 3})
    with pytest.raises(ValueError, match="link1: missing key 'length'"):
        elbow.Arm(link1={"mass": 1})
    with pytest.raises(TypeError):
        elbow.Arm(link1=[1, 2])


def test_error_messages_are_the_librarys(cli):
    arm = elbow.Arm()
    with pytest.raises(ValueError, match=r"^q must have shape \(\.\.\., 2\), got \(3,\)$"):
        elbow.jacobian(arm, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"^tau must be finite, got \[inf, 0\]$"):
        elbow.forward_dynamics(arm, [0, 0], [0, 0], [np.inf, 0])
    with pytest.raises(ValueError, match=r"at index \(1, 0\)"):
        elbow.mass_matrix(arm, np.array([[[0, 0]], [[np.nan, 0]]]))
    with pytest.raises(ValueError, match="shapes do not broadcast"):
        elbow.coriolis(arm, np.zeros((3, 2)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match="branch must be 'up' or 'down'"):
        elbow.ik(arm, [1, 0], branch="left")
    with pytest.raises(ValueError, match="errors must be 'raise' or 'nan'"):
        elbow.ik(arm, [1, 0], errors="ignore")
    # Unreachable: the CLI's message, word for word.
    with pytest.raises(ValueError) as e:
        elbow.ik(arm, [2.5, 0.0])
    assert str(e.value) == cli.fail("ik", 2.5, 0.0)
    # The base with l1 = l2: every q1 reaches it (the CLI adds advice about its --near flag).
    with pytest.raises(ValueError, match="target is at the base"):
        elbow.ik(arm, [0.0, 0.0])
    assert np.isnan(elbow.ik(arm, [0.0, 0.0], errors="nan")).all()


FUNCS = {
    "forward_kinematics": 1, "jacobian": 1, "ik": 1, "ik_all": 1, "mass_matrix": 1,
    "gravity": 1, "joint_torques": 2, "coriolis": 2, "energy": 2, "forward_dynamics": 3,
    "inverse_dynamics": 3, "linearize": 3,
}

garbage = st.one_of(
    st.none(), st.booleans(), st.integers(), st.floats(allow_nan=True), st.text(max_size=5),
    st.complex_numbers(), st.binary(max_size=4),
    st.lists(st.one_of(st.floats(), st.integers(-10**30, 10**30), st.text(max_size=2)), max_size=5),
    st.lists(st.lists(st.floats(), min_size=2, max_size=2), max_size=4),
    st.builds(lambda s, v: np.full(s, v), st.lists(st.integers(0, 3), max_size=3).map(tuple),
              st.floats()),
    st.dictionaries(st.text(max_size=3), st.floats(), max_size=2),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from(sorted(FUNCS)), args=st.lists(garbage, min_size=0, max_size=4),
       kw=st.dictionaries(st.sampled_from(["branch", "errors", "with_gravity", "x"]), garbage,
                          max_size=2))
def test_no_panic_on_garbage(name, args, kw):
    """Any input gives a result or a ValueError/TypeError; a PanicException (a BaseException)
    would escape `except Exception` and fail the test."""
    f = getattr(elbow, name)
    for arm in (elbow.Arm(), "not an arm"):
        try:
            f(arm, *args, **kw)
        except (ValueError, TypeError, OverflowError):
            pass


@settings(max_examples=200, deadline=None)
@given(text=st.text(max_size=80), link=garbage, g=garbage)
def test_no_panic_in_arm_construction(text, link, g):
    for call in (lambda: elbow.Arm.from_toml(text), lambda: elbow.Arm(link1=link),
                 lambda: elbow.Arm(gravity=g), lambda: elbow.Arm(torque_limit=g),
                 lambda: elbow.Arm.preset(text),
                 lambda: elbow.Arm.from_toml("[link1]\nmass=1\nlength=1\n[link2]\n" + text)):
        try:
            call()
        except (ValueError, TypeError, OverflowError):
            pass
