"""Issue 37: the boundary family (python/tests/boundary_family.py, 200 loops generated here with
exact fractions, independently of the C++ family) through the Python studies. keel.analyze's
verdict must equal the exact truth on every loop (keel's verdict escalates to the exact test
where floating point cannot decide), and keel.finite_precision must give no stable word length
to a refuted discrete loop (or refuse the loop, naming its stability)."""
import pytest

import keel
from boundary_family import family

FAMILY = family()


def test_the_family_has_every_kind():
    assert len(FAMILY) >= 200
    kinds = {(b["discrete"], b["stable"], "mimo" in b["label"]) for b in FAMILY}
    assert len(kinds) == 8  # discrete/continuous x stable/not x SISO/MIMO


def test_analyze_verdict_is_the_exact_truth():
    wrong = []
    for b in FAMILY:
        r = keel.analyze(b["case"])
        got = r["loops"][0]["stability"]["verdict"]
        if got != ("stable" if b["stable"] else "unstable"):
            wrong.append((b["label"], got, r["loops"][0]["stability"]["reason"]))
        assert r["loops"][0]["closed_loop_stable"] == b["stable"], b["label"]
    assert wrong == []


@pytest.mark.parametrize("b", [b for b in FAMILY if b["discrete"] and b["label"].endswith("-0")],
                         ids=lambda b: b["label"])
def test_finite_precision_gives_no_stable_word_length_to_a_refuted_loop(b):
    try:
        r = keel.finite_precision(b["case"])
    except ValueError as e:  # the realization search refuses a loop it cannot prove stable
        assert "stab" in str(e), str(e)
        return
    for f in r["forms"]:
        if not b["stable"]:
            assert f["fixed_point"]["min_stable_word_length"] == -1, (b["label"], f["name"])
            assert f["float"]["min_stable_mantissa_bits"] == -1, (b["label"], f["name"])
            assert not any(f["fixed_point"]["stable_by_word_length"].values()), f["name"]
