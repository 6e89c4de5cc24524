"""validation/sysid.py: the regressor equals the closed-form model, the lab's model errors
follow the README's protocol, and the committed reference file (read by
crates/elbow/tests/sysid.rs) is what the script computes now."""
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "validation"))
import sysid  # noqa: E402

DATA = sysid.DEFAULT_DATA
pytestmark = pytest.mark.skipif(not DATA.is_dir(), reason="no shared/data/dfki-acrobot-c1 beside the repository")


def test_regressor_matches_closed_form_and_lab_errors(tmp_path):
    lab = sysid.load_lab_model(DATA / "model_parameters.yml")
    runs = [sysid.load_run(p) for p in sorted(DATA.glob("*.csv*"))]
    samples = [sysid.protocol(r) for r in runs]
    assert sysid.check_regressor(samples[:2], lab, np.random.default_rng(1)) < 1e-12
    ref = json.loads((ROOT / "validation" / "sysid_reference.json").read_text())
    for s, want in zip(samples, ref["lab_rms"]):
        got = sysid.errors(sysid.lab_theta(lab), s, lab["l1"], lab["g"], 0.01)
        assert np.allclose(got, want, rtol=1e-12)


def test_reference_file_is_current(tmp_path):
    out = tmp_path / "ref.json"
    subprocess.run([sys.executable, str(ROOT / "validation" / "sysid.py"), "--json", str(out)],
                   check=True, capture_output=True)
    now, committed = json.loads(out.read_text()), json.loads((ROOT / "validation" / "sysid_reference.json").read_text())
    assert np.allclose(np.array(now["fit_holdout"], dtype=float), np.array(committed["fit_holdout"], dtype=float), rtol=1e-9)
    assert now["runs"] == committed["runs"]
