"""validation/derive_arm_model.py's symbolic checks of docs/derivation.md §12 (joint
inertias, Coulomb friction, rotors), run as a test, and a sign that they can fail."""
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import derive  # noqa: E402
import derive_arm_model as dam  # noqa: E402


def test_section_12_is_checked_and_run_by_derive():
    done = dam.run_checks()
    assert len(done) == 4 and all(s.startswith("§12 ") for s in done)
    assert any(s.startswith("§12 ") for s in derive.run_checks())


def test_a_wrong_rotor_term_is_caught():
    # DFKI's README adds -gr Ir to M12; with the sign of gr forgotten (+gr Ir) it is wrong.
    _, _, _, M, _ = dam.full_model()
    Ir, gr = derive.sp.symbols("Ir gr", positive=True)
    added = (M - M.subs({dam.Ir1: 0, dam.Ir2: 0})).subs({dam.Ir1: Ir, dam.Ir2: Ir, dam.n1: gr, dam.n2: -gr})
    assert not derive.is_zero(added[0, 1] - gr * Ir)
    assert derive.is_zero(added[0, 1] + gr * Ir)
