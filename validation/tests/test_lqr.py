"""`elbow lqr` agrees with SciPy's Riccati solvers and Drake's LQR, and elbow's swing-up with
Drake's (the Drake tests skip without pydrake)."""
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "validation"))
import lqr  # noqa: E402
import drake_acrobot  # noqa: E402


@pytest.fixture(scope="module")
def binary():
    path = os.environ.get("ELBOW_BIN")
    if path:
        return path
    subprocess.run(["cargo", "build", "-q", "-p", "elbow-cli"], cwd=ROOT, check=True)
    return str(ROOT / "target" / "debug" / "elbow")


@pytest.fixture(scope="module")
def rows(binary):
    return lqr.scipy_cases(binary)


@pytest.mark.parametrize("case", range(len(lqr.CASES)), ids=[c[0] for c in lqr.CASES])
def test_k_and_s_match_scipy(rows, case):
    name, rk, rs = rows[case]
    # A case where SciPy itself is the less accurate side (its residual, lqr.LOOSER) is
    # held to its own accuracy, as `python validation/lqr.py` holds it.
    tol = lqr.LOOSER.get(name, lqr.TOLERANCE)
    assert rk < tol and rs < tol, (name, rk, rs, tol)


def test_k_and_s_match_drake(binary):
    pytest.importorskip("pydrake")
    rk, rs = lqr.drake_case(binary)
    assert rk < lqr.TOLERANCE and rs < lqr.TOLERANCE, (rk, rs)


def test_swing_up_matches_drake_side_by_side(binary):
    """Drake's AcrobotPlant + AcrobotSpongController and elbow's swing_up scenario, tight
    tolerances on both: the states agree to 1e-6 over the first second (the motion is not yet
    chaotic) and both balance."""
    pytest.importorskip("pydrake")
    early, _, tb_drake, tb_elbow = drake_acrobot.compare(binary)
    assert early < 1e-6
    assert tb_drake is not None and tb_elbow is not None
