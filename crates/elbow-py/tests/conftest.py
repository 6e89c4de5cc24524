"""Shared fixtures: the `elbow` CLI as the oracle for the Python functions."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[3]


def _target_dir() -> Path:
    return Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))


@pytest.fixture(scope="session")
def cli_path() -> Path:
    """The `elbow` binary of this checkout: the newest existing build (release or debug, e.g.
    the one `cargo test` made), else `cargo build --release`."""
    built = [p for p in (_target_dir() / d / "elbow" for d in ("release", "debug")) if p.exists()]
    if built:
        return max(built, key=lambda p: p.stat().st_mtime)
    subprocess.run(
        ["cargo", "build", "--release", "-q", "-p", "elbow-cli"], cwd=ROOT, check=True
    )
    return _target_dir() / "release" / "elbow"


def _arg(a: object) -> str:
    """A command-line argument; floats (also NumPy's) written to round-trip exactly."""
    if isinstance(a, (float, np.floating)):
        return repr(float(a))
    return str(a)


class Cli:
    """Runs `elbow --json ...` and parses its output; `fail` returns the one-line error."""

    def __init__(self, path: Path):
        self.path = path

    def json(self, *args: object, arm: Path | None = None) -> dict:
        cmd = [str(self.path), "--json"] + (["--arm", str(arm)] if arm else [])
        r = subprocess.run(cmd + [_arg(a) for a in args],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)

    def fail(self, *args: object, arm: Path | None = None) -> str:
        cmd = [str(self.path)] + (["--arm", str(arm)] if arm else [])
        r = subprocess.run(cmd + [_arg(a) for a in args],
                           capture_output=True, text=True)
        assert r.returncode != 0, r.stdout
        line = r.stderr.strip()
        assert line.startswith("elbow: "), line
        return line[len("elbow: "):]


@pytest.fixture(scope="session")
def cli(cli_path: Path) -> Cli:
    return Cli(cli_path)
