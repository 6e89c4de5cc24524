"""`elbow dynamics` on DFKI's arms (joint inertias, a centre of mass past the tip, Coulomb
friction, rotors behind gearboxes) against validation/dfki_model.py, a NumPy implementation
of DFKI's published equations in their own convention."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import dfki_model  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT.parent / "shared" / "data"
if not DATA.is_dir():
    DATA = pathlib.Path("/work/shared/data")
HARDWARE = DATA / "dfki-acrobot-c1" / "model_parameters.yml"
LEADERBOARD = {"dfki-acrobot": DATA / "realaigym-sim-v1" / "acrobot_model_parameters.yml",
               "dfki-pendubot": DATA / "realaigym-sim-v1" / "pendubot_model_parameters.yml"}
STATES = [((0.3, -1.1), (0.7, -1.9), (0.2, -0.5)),
          ((-np.pi / 2, 0.0), (0.0, 0.0), (0.0, 0.0)),
          ((-2.5, 2.9), (-0.004, 0.02), (1.0, 0.3)),
          ((1.2, np.pi), (3.0, -6.0), (-2.0, 4.0))]


def elbow_dynamics(elbow_bin, arm, q, qd, tau):
    args = [str(elbow_bin), "dynamics", *map(repr, (*q, *qd)), "--tau", *map(repr, tau), "--arm", str(arm), "--json"]
    p = subprocess.run(args, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


def compare(ours, theirs, rtol):
    for key in ("mass_matrix", "coriolis", "gravity", "friction", "qdd"):
        np.testing.assert_allclose(ours[key], theirs[key], rtol=rtol, atol=rtol, err_msg=key)


@pytest.mark.skipif(not HARDWARE.is_file(), reason="shared DFKI data not present")
def test_the_hardware_model_with_friction_and_rotors(elbow_bin, tmp_path):
    p = dfki_model.load(HARDWARE)
    arm = tmp_path / "c1.toml"
    arm.write_text(dfki_model.arm_toml(p))
    for q, qd, tau in STATES:
        compare(elbow_dynamics(elbow_bin, arm, q, qd, tau), dfki_model.elbow_terms(p, q, qd, tau), 1e-12)


@pytest.mark.skipif(not HARDWARE.is_file(), reason="shared DFKI data not present")
@pytest.mark.parametrize("preset", sorted(LEADERBOARD))
def test_the_presets_are_the_leaderboard_arms(elbow_bin, preset):
    p = dfki_model.load(LEADERBOARD[preset])
    # The leaderboard simulates them without friction, Coulomb friction or rotors.
    p.update(b1=0.0, b2=0.0, cf1=0.0, cf2=0.0, Ir=0.0)
    for q, qd, tau in STATES:
        compare(elbow_dynamics(elbow_bin, preset, q, qd, tau), dfki_model.elbow_terms(p, q, qd, tau), 1e-12)


@pytest.mark.skipif(not HARDWARE.is_file(), reason="shared DFKI data not present")
def test_the_comparison_can_fail(elbow_bin, tmp_path):
    # The gear ratios' signs matter (M12 += n2 Ir2): both positive is another arm.
    p = dfki_model.load(HARDWARE)
    arm = tmp_path / "wrong.toml"
    arm.write_text(dfki_model.arm_toml(p).replace(f"gear_ratio = [{p['gr']!r}, {-p['gr']!r}]",
                                                  f"gear_ratio = [{p['gr']!r}, {p['gr']!r}]"))
    q, qd, tau = STATES[0]
    with pytest.raises(AssertionError):
        compare(elbow_dynamics(elbow_bin, arm, q, qd, tau), dfki_model.elbow_terms(p, q, qd, tau), 1e-12)
