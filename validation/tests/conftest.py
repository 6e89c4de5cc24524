"""Shared fixtures of the validation tests: the repository root and the `elbow` binary."""
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def elbow_bin():
    """target/release/elbow, built (or brought up to date: cargo decides) once per session."""
    subprocess.run(["cargo", "build", "--release", "-q", "-p", "elbow-cli"], cwd=ROOT, check=True)
    path = ROOT / "target" / "release" / "elbow"
    assert path.is_file(), path
    return path
