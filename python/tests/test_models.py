"""Models from numpy arrays, their checks, conversions, interconnections, realizations and the
Riccati solvers, each against a closed form or an invariant."""
import math

import numpy as np
import pytest

import keel

A = np.array([[-0.06, 0.0, -32.283], [0.04100302011710278, -3.1, 0.0], [0.0, 1.0, 0.0]])
B = np.array([[27.387382607253347], [-47.24], [0.0]])
C = np.array([[0.0, 0.0, 1.0]])


def test_state_space_from_numpy_keeps_the_arrays():
    s = keel.StateSpace(A, B, C)
    assert (s.nstates, s.ninputs, s.noutputs, s.dt) == (3, 1, 1, 0.0)
    assert np.array_equal(s.A, A) and np.array_equal(s.B, B) and np.array_equal(s.C, C)
    assert np.array_equal(s.D, np.zeros((1, 1)))  # D absent: zeros


def test_matrices_are_views_without_copies():
    s = keel.StateSpace(A, B, C)
    a1, a2 = s.A, s.A
    assert np.shares_memory(a1, a2)  # both look at keel's own matrix
    assert not a1.flags.writeable


@pytest.mark.parametrize("kwargs, field, words", [
    (dict(A=A, B=B[:2], C=C), "B", "2 rows, expected 3"),
    (dict(A=A[:, :2], B=B, C=C), "A", "expected a square matrix"),
    (dict(A=A, B=B, C=C[:, :2]), "C", "2 columns, expected 3"),
    (dict(A=A, B=B, C=C, D=np.zeros((2, 1))), "D", "expected 1 x 1"),
    (dict(A=A[0], B=B, C=C), "A", "expected a 2-D array, got shape (3,)"),
    (dict(A="abc", B=B, C=C), "A", "expected a numeric array"),
])
def test_wrong_shapes_are_value_errors_naming_the_field(kwargs, field, words):
    with pytest.raises(ValueError) as e:
        keel.StateSpace(**kwargs)
    assert str(e.value).startswith(field + ": ") and words in str(e.value), str(e.value)


@pytest.mark.parametrize("value, word", [(math.nan, "NaN"), (math.inf, "infinite")])
def test_nan_and_inf_entries_are_named(value, word):
    c = C.copy()
    c[0, 1] = value
    with pytest.raises(ValueError, match=r"^C\[0, 1\] is " + word):
        keel.StateSpace(A, B, c)


def test_negative_sample_time_is_refused():
    with pytest.raises(ValueError, match="^dt: "):
        keel.StateSpace(A, B, C, dt=-0.1)


def test_transfer_function_forms_have_its_response():
    tf = keel.TransferFunction([625, 2500, 2500], [1, 100, 2500, 0])
    assert sorted(p.real for p in tf.poles()) == pytest.approx([-50, -50, 0], abs=1e-6)
    for form in (keel.ss(tf), keel.observable_companion(tf)):
        for s in (0.3j, -1 + 2j, 5.0):
            assert form(s)[0, 0] == pytest.approx(tf(s), rel=1e-12)


def test_c2d_first_order_closed_forms():
    a, h = -2.0, 0.1
    g = keel.StateSpace([[a]], [[1.0]], [[1.0]])
    z = keel.c2d(g, h, "zoh")
    assert z.A[0, 0] == pytest.approx(math.exp(a * h), rel=1e-14)
    assert z.B[0, 0] == pytest.approx((math.exp(a * h) - 1) / a, rel=1e-13)
    t = keel.c2d(g, h, "tustin")
    assert t.A[0, 0] == pytest.approx((1 + a * h / 2) / (1 - a * h / 2), rel=1e-14)
    assert z.dt == h and t.dt == h
    with pytest.raises(ValueError, match="^method: unknown method \"foh\""):
        keel.c2d(g, h, "foh")


def test_feedback_follows_python_control_sign():
    g = keel.StateSpace([[-1.0]], [[1.0]], [[1.0]])  # 1/(s+1)
    k = keel.StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[2.0]])
    cl = keel.feedback(g, k)  # 1/(s+1) / (1 + 2/(s+1)) = 1/(s+3)
    for s in (0.0, 1j, 2 + 1j):
        assert cl(s)[0, 0] == pytest.approx(1 / (s + 3), rel=1e-13)


class Duck:
    """Any object with A, B, C, D and dt (python-control's StateSpace has them)."""
    def __init__(self, dt):
        self.A, self.B, self.C, self.D, self.dt = A, B, C, np.zeros((1, 1)), dt


def test_objects_with_state_space_attributes_are_models():
    s = keel.as_statespace(Duck(None))
    assert s.dt == 0.0 and np.array_equal(s.A, A)
    with pytest.raises(ValueError, match="^dt: True"):
        keel.as_statespace(Duck(True))
    with pytest.raises(ValueError, match="^sys: a int has no A, B, C, D"):
        keel.as_statespace(3)


def test_care_and_lqr_satisfy_the_riccati_equation():
    Q, R = np.diag([1.0, 2.0, 3.0]), np.array([[0.5]])
    sol = keel.care(A, B, Q, R)
    P = sol["P"]
    res = A.T @ P + P @ A - P @ B @ np.linalg.solve(R, B.T) @ P + Q
    assert np.linalg.norm(res) <= 1e-9 * np.linalg.norm(P)
    K, P2, ev = keel.lqr(keel.StateSpace(A, B, C), Q, R)
    assert np.allclose(K, np.linalg.solve(R, B.T @ P2), rtol=1e-12, atol=0)
    assert max(e.real for e in ev) < 0
    assert np.allclose(np.sort_complex(ev), np.sort_complex(np.linalg.eigvals(A - B @ K)))


def test_dare_and_dlqr_satisfy_the_riccati_equation():
    d = keel.c2d(keel.StateSpace(A, B, C), 0.01)
    Q, R = np.eye(3), np.array([[1.0]])
    P = keel.dare(d.A, d.B, Q, R)["P"]
    Ad, Bd = d.A, d.B
    res = Ad.T @ P @ Ad - P - Ad.T @ P @ Bd @ np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad) + Q
    assert np.linalg.norm(res) <= 1e-9 * np.linalg.norm(P)
    K, _, ev = keel.dlqr(d, Q, R)
    assert max(abs(e) for e in ev) < 1


def test_realizations_are_similar_and_keep_the_transfer_function():
    k = keel.ss(keel.TransferFunction([625, 2500, 2500], [1, 100, 2500, 0]))
    for make in (keel.modal_form, keel.normalized_modal_form, keel.balanced_realization,
                 keel.schur_form):
        r = make(k)
        t = keel.similarity_transform(k, r.T)
        assert np.linalg.norm(t.A - r.system.A) <= 1e-6 * np.linalg.norm(k.A) + r.structure_residual * np.linalg.norm(k.A) * 10
        for s in (0.5j, -3 + 1j):
            assert r.system(s)[0, 0] == pytest.approx(k(s)[0, 0], rel=1e-8)


def test_numerical_failures_raise_keel_numerical_error():
    # x' = x + 0 u cannot be stabilized: the CARE has no stabilizing solution.
    with pytest.raises(keel.NumericalError):
        keel.care([[1.0]], [[0.0]], [[1.0]], [[1.0]])
    assert issubclass(keel.NumericalError, RuntimeError)
    assert not issubclass(keel.NumericalError, ValueError)
