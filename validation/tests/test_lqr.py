"""`elbow lqr` agrees with SciPy's Riccati solvers (and Drake's LQR when pydrake is there)."""
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "validation"))
import lqr  # noqa: E402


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
    assert rk < lqr.TOLERANCE and rs < lqr.TOLERANCE, (name, rk, rs)


def test_k_and_s_match_drake(binary):
    pytest.importorskip("pydrake")
    rk, rs = lqr.drake_case(binary)
    assert rk < lqr.TOLERANCE and rs < lqr.TOLERANCE, (rk, rs)
