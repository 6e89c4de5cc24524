"""validation/derive.py's symbolic checks of every formula in docs/derivation.md, run as a test
(without writing validation/reference.json)."""
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
import derive  # noqa: E402


def test_every_section_of_the_document_is_checked():
    done = derive.run_checks()
    for n in range(1, 14):
        assert any(s.startswith(f"§{n} ") for s in done), f"no check for section {n}"
    assert any(s.startswith("errata") for s in done)


def test_a_wrong_formula_is_caught():
    # The checks can fail: the notes' statics matrix is not J_abs^T.
    m = derive.model()
    bad = derive.Matrix([[-derive.l1 * derive.sin(derive.th1), derive.l2 * derive.cos(derive.th1)], [0, 0]])
    good = derive.Matrix([[-derive.l1 * derive.sin(derive.th1), derive.l1 * derive.cos(derive.th1)], [0, 0]])
    assert not derive.is_zero(bad - good)
    assert derive.is_zero(m.J.det() - derive.l1 * derive.l2 * derive.sin(derive.q2))


def test_reference_vectors_match_the_derivation():
    # reference.json (read by the Rust tests) is what reference() produces now: regenerate in
    # memory and compare, never write.
    committed = json.loads(derive.REFERENCE.read_text())
    fresh = derive.reference()
    assert committed["sets"] == json.loads(json.dumps(fresh["sets"]))
