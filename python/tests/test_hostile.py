"""Hostile input to the Python module (issue 37): callbacks that return the wrong shape or type,
complex and non-numeric arrays, Ctrl-C during a search, a bench run, a study and a Python-defined
solve, threads on a solver that is not thread-safe, the suites whose results are not solver
entries. Every expected value comes from the contract: the exception type and the field its
message names, KeyboardInterrupt within 1 s (plus slack for a loaded machine) of SIGINT, the
optimum (1, 1) of Rosenbrock, a user's file left byte-identical."""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import keel

# Under the sanitizers (KEEL_TEST_INSTRUMENTED=1) everything runs 5-20x slower.
SLOW = 10.0 if os.environ.get("KEEL_TEST_INSTRUMENTED") == "1" else 1.0
GRADIENT_SOLVERS = ["nlopt:lbfgs", "ipopt", "ceres:lbfgs"]
CONSTRAINED_SOLVERS = ["ipopt", "nlopt:slsqp"]


# Rosenbrock (f(-1.2, 1) = 24.2, minimum 0 at (1, 1)) and Hock-Schittkowski 71.
from test_problems import Hs71, Rosenbrock  # noqa: E402


def _gradient_returning(value):
    class Bad(Rosenbrock):
        def gradient(self, x):
            return value(x) if callable(value) else value
    return Bad()


def _objective_returning(value):
    class Bad(Rosenbrock):
        def objective(self, x):
            return value
    return Bad()


# ---- callbacks: a value of the wrong shape or type is refused, never cut or converted

@pytest.mark.parametrize("solver", GRADIENT_SOLVERS)
@pytest.mark.parametrize("value, got", [
    (lambda x: np.array([[1.0, 2.0], [3.0, 4.0]]), r"shape \(2, 2\)"),  # the reported 2 x 2
    (lambda x: np.ones((2, 2)) * x[0], r"shape \(2, 2\)"),
    ([1.0, 2.0, 3.0], r"shape \(3,\)"),
    ([1.0], r"shape \(1,\)"),
    (np.ones((1, 2, 1)), r"shape \(1, 2, 1\)"),
    (np.array([1 + 1j, 2.0]), "a complex value"),
    (["a", "b"], "list of dtype <U1"),
    (None, "NoneType"),
])
def test_a_malformed_gradient_is_refused_naming_the_callback_and_shape(solver, value, got):
    with pytest.raises(ValueError, match=r"^gradient: returned " + got +
                       r", expected shape \(2,\), one entry per variable$"):
        keel.solve(_gradient_returning(value), solver)


@pytest.mark.parametrize("solver", GRADIENT_SOLVERS)
def test_a_gradient_as_a_column_or_row_is_read_whole(solver):
    # (n, 1) and (1, n) hold the n entries in order: accepted, and the optimum is (1, 1).
    for shape in ((2, 1), (1, 2)):
        p = _gradient_returning(lambda x, s=shape: np.reshape(Rosenbrock().gradient(x), s))
        r = keel.solve(p, solver, tolerance=1e-12, max_iterations=3000)
        assert r.status == "converged", (shape, r.message)
        assert r.x == pytest.approx([1.0, 1.0], abs=1e-5), shape


@pytest.mark.parametrize("solver", GRADIENT_SOLVERS)
def test_a_nan_gradient_fails_the_solve_naming_the_gradient(solver):
    r = keel.solve(_gradient_returning([float("nan"), 0.0]), solver)
    assert r.status == "failed" and "gradient" in r.message, r.message


@pytest.mark.parametrize("solver", ["nlopt:lbfgs", "ipopt", "nlopt:neldermead"])
@pytest.mark.parametrize("value, got", [
    (np.array([1.0, 2.0]), r"shape \(2,\)"),
    (np.ones((2, 2)), r"shape \(2, 2\)"),
    (1 + 2j, "a complex value"),
    (np.complex128(3.0), "a complex value"),
    ("24.2", "str of dtype <U4"),
    (None, "NoneType"),
])
def test_a_malformed_objective_is_refused(solver, value, got):
    with pytest.raises(ValueError, match=r"^objective: returned " + got +
                       ", expected a real number$"):
        keel.solve(_objective_returning(value), solver)




@pytest.mark.parametrize("solver", CONSTRAINED_SOLVERS)
@pytest.mark.parametrize("value, got", [
    ([1.0, 2.0, 3.0], r"shape \(3,\)"),
    (np.ones((2, 2)), r"shape \(2, 2\)"),
    (np.array([1j, 2.0]), "a complex value"),
])
def test_malformed_constraints_are_refused(solver, value, got):
    class Bad(Hs71):
        def constraints(self, x):
            return value
    with pytest.raises(ValueError, match=r"^constraints: returned " + got +
                       r", expected shape \(2,\), one entry per constraint$"):
        keel.solve(Bad(), solver)


@pytest.mark.parametrize("solver", CONSTRAINED_SOLVERS)
@pytest.mark.parametrize("value, got", [
    (np.ones((4, 2)), r"shape \(4, 2\)"),  # the transpose
    (np.ones(8), r"shape \(8,\)"),
    (np.ones((2, 4)) * 1j, "a complex value"),
])
def test_a_malformed_jacobian_is_refused(solver, value, got):
    class Bad(Hs71):
        def jacobian(self, x):
            return value
    with pytest.raises(ValueError, match=r"^jacobian: returned " + got +
                       r", expected shape \(2, 4\), constraints x variables$"):
        keel.solve(Bad(), solver)


@pytest.mark.parametrize("method, value, message", [
    ("dimension", "2", "^dimension: returned str, expected an integer$"),
    ("dimension", 2.0, "^dimension: returned float, expected an integer$"),
    ("dimension", 0, "^dimension: 0, expected >= 1$"),
    ("constraint_count", -1, "^constraint_count: -1, expected >= 0$"),
    ("starting_points", [("x0", [1j, 0.0])], "^starting_points: complex entries"),
    ("starting_points", [("x0",)], r"^starting_points: expected \(name, x\) pairs$"),
    ("lower_bounds", [0j, 0j], "^lower_bounds: complex entries"),
])
def test_a_malformed_problem_definition_is_refused(method, value, message):
    class Bad(Rosenbrock):
        pass
    setattr(Bad, method, lambda self: value)
    with pytest.raises(ValueError, match=message):
        keel.solve(Bad(), "nlopt:lbfgs")


@pytest.mark.parametrize("solver, where", [
    ("nlopt:lbfgs", "objective"), ("nlopt:lbfgs", "gradient"), ("ipopt", "objective"),
    ("ipopt", "gradient"), ("ceres:lbfgs", "objective"), ("ceres:lbfgs", "gradient"),
    ("nlopt:neldermead", "objective")])  # neldermead asks for no gradient
@pytest.mark.parametrize("error", [KeyboardInterrupt, SystemExit])
def test_keyboard_interrupt_in_a_callback_propagates(solver, where, error):
    calls = []

    class Interrupts(Rosenbrock):
        pass

    def raising(self, x):
        calls.append(1)
        if len(calls) == 3:
            raise error("stop")
        return getattr(Rosenbrock, where)(self, x)
    setattr(Interrupts, where, raising)
    with pytest.raises(error):
        keel.solve(Interrupts(), solver)
    assert len(calls) == 3  # not called again after the interrupt


def test_an_ordinary_exception_in_a_callback_still_fails_the_solve():
    class Raises(Rosenbrock):
        def gradient(self, x):
            raise ArithmeticError("no slope here")
    r = keel.solve(Raises(), "ipopt")
    assert r.status == "failed" and "no slope here" in r.message


def test_x0_complex_is_refused():
    with pytest.raises(ValueError, match="^x0: complex entries"):
        keel.solve(Rosenbrock(), "nlopt:lbfgs", x0=[-1.2 + 1j, 1.0])


# ---- arrays: complex, non-numeric and wrong shapes name the argument

PLANT = dict(A=[[-1.0]], B=[[1.0]], C=[[1.0]], D=[[0.0]])


@pytest.mark.parametrize("field", ["A", "B", "C", "D"])
@pytest.mark.parametrize("value", [[[-1 + 2j]], np.array([[-1 + 0j]]), [[np.complex64(1)]]])
def test_complex_matrices_are_refused_naming_the_argument(field, value):
    args = dict(PLANT, **{field: value})
    with pytest.raises(ValueError, match="^%s: complex entries .*expected real numbers" % field):
        keel.StateSpace(**args)


@pytest.mark.parametrize("field, value, message", [
    ("A", "abc", "A: expected a numeric array, got str"),
    ("A", None, "A: expected a numeric array, got None"),
    ("A", [[1.0, 2.0], [3.0]], "A: expected a numeric array, got list"),
    ("A", [1.0, 2.0], r"A: expected a 2-D array, got shape \(2,\)"),
    ("A", np.ones((1, 1, 1)), r"A: expected a 2-D array, got shape \(1, 1, 1\)"),
    ("A", [[object()]], "A: expected a numeric array, got list of dtype object"),
    ("B", {"x": 1}, "B: expected a numeric array, got dict"),
    ("C", [["1"]], "C: expected a numeric array, got list of dtype <U1"),
    ("D", [[float("nan")]], r"D\[0, 0\] is NaN"),
    ("dt", 1j, "dt: expected a real number, got complex"),
    ("dt", "0.1", "dt: expected a real number, got str"),
    ("dt", True, "dt: expected a real number, got bool"),
    ("dt", None, "dt: expected a real number, got NoneType"),
])
def test_non_numeric_and_misshapen_input_names_the_argument(field, value, message):
    args = dict(PLANT, dt=0.0)
    args[field] = value
    with pytest.raises(ValueError, match="^" + message):
        keel.StateSpace(**args)


def test_complex_input_elsewhere_is_refused_naming_the_argument():
    with pytest.raises(ValueError, match="^num: complex entries"):
        keel.TransferFunction([1j, 1.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="^den: complex entries"):
        keel.TransferFunction([1.0], np.array([1.0, 2.0 + 0j]))
    with pytest.raises(ValueError, match="^Q: complex entries"):
        keel.care([[-1.0]], [[1.0]], [[1j]], [[1.0]])

    class ControlLike:  # python-control's StateSpace: arrays as attributes
        A = np.array([[-1 + 2j]])
        B = np.array([[1.0]])
        C = np.array([[1.0]])
        D = np.array([[0.0]])
        dt = 0
    with pytest.raises(ValueError, match="^A: complex entries"):
        keel.as_statespace(ControlLike())
    loop = keel.closed_loop(keel.StateSpace([[-1.0]], [[1.0]], [[1.0]]),
                            keel.StateSpace([[-2.0]], [[1.0]], [[-1.0]]))
    with pytest.raises(ValueError, match="^T: complex entries"):
        keel.psi_total_of_T(loop).value(np.array([[1j]]))
    with pytest.raises(ValueError, match="^user_weights: complex entries"):
        keel.psi_total(loop, eigenvalue_weighting="user", user_weights=[1j, 1.0])


def test_a_real_valued_numpy_input_of_any_real_dtype_is_read_exactly():
    # int, bool and float32 entries hold their values exactly in float64.
    s = keel.StateSpace(np.array([[-3]], dtype=np.int8), np.array([[True]]),
                        np.array([[0.5]], dtype=np.float32), dt=np.float32(0.25))
    assert s.A[0, 0] == -3.0 and s.B[0, 0] == 1.0 and s.C[0, 0] == 0.5 and s.dt == 0.25


# ---- scalar and model arguments: a ValueError naming the argument, not pybind11's TypeError
# with the C++ signature

P = keel.StateSpace([[0.0, 1.0], [0.0, -2.0]], [[0.0], [1.0]], [[1.0, 0.0]])
_K = keel.ss(keel.TransferFunction([8, 8], [1, 6]))
K = keel.StateSpace(_K.A, _K.B, -_K.C, -_K.D)  # dc_motor_lead's controller, u = +K y


class Square(keel.Problem):
    x0 = [1.0]

    def dimension(self):
        return 1

    def objective(self, x):
        return float(x[0] ** 2)

    def gradient(self, x):
        return [2 * x[0]]


@pytest.mark.parametrize("call, message", [
    (lambda: keel.c2d(np.eye(2), 0.1), "^sys: a ndarray has no A, B, C, D"),
    (lambda: keel.c2d(P, "0.1"), "^h: expected a real number, got str '0.1'$"),
    (lambda: keel.c2d(P, 0.1j), "^h: expected a real number, got complex 0.1j$"),
    (lambda: keel.c2d(P, float("nan")), "^h: nan, expected a finite number$"),
    (lambda: keel.c2d(P, 0.0), "^h: 0.0, expected > 0$"),
    (lambda: keel.c2d(P, -0.1), r"^h: -0.1, expected > 0$"),
    (lambda: keel.c2d(P, 0.1, 3), "^method: expected a string, got int 3$"),
    (lambda: keel.feedback(P, K, "x"), "^sign: expected an integer, got str 'x'$"),
    (lambda: keel.feedback(P, K, 2), r"^sign: 2, expected -1 or \+1$"),
    (lambda: keel.feedback(P, 3), "^sys2: a int has no A, B, C, D"),
    (lambda: keel.tf(np.eye(2)), "^sys: a ndarray has no A, B, C, D"),
    (lambda: keel.ss(P), "^tf: expected a keel.TransferFunction, got StateSpace"),
    (lambda: keel.lqr(np.eye(2), np.eye(2), [[1.0]]), "^sys: a ndarray has no"),
    (lambda: keel.lqr(P, np.eye(2) * 1j, [[1.0]]), "^Q: complex entries"),
    (lambda: keel.similarity_transform(K, [[1j]]), "^T: complex entries"),
    (lambda: keel.modal_form("K"), "^sys: a str has no A, B, C, D"),
    (lambda: keel.closed_loop(1, K), "^plant: a int has no A, B, C, D"),
    (lambda: keel.closed_loop(P, None), "^controller: a NoneType has no A, B, C, D"),
    (lambda: keel.fwl_margin(3), "^loop: expected a keel.ClosedLoop"),
    (lambda: keel.real_stability_radius(P), "^loop: expected a keel.ClosedLoop"),
    (lambda: keel.realize(P, K, starts="2"), "^starts: expected an integer, got str '2'$"),
    (lambda: keel.realize(P, K, starts=2.5), "^starts: expected an integer, got float 2.5$"),
    (lambda: keel.realize(P, K, starts=-1), "^starts: -1, expected 0 to 100000$"),
    (lambda: keel.realize(P, K, starts=10 ** 7), "^starts: 10000000, expected 0 to 100000$"),
    (lambda: keel.realize(P, K, seed=-1), "^seed: -1, expected 0 to 4294967295$"),
    (lambda: keel.realize(P, K, tolerance="x"), "^tolerance: expected a real number"),
    (lambda: keel.realize(P, K, tolerance=0), "^tolerance: 0.0, expected > 0$"),
    (lambda: keel.realize(P, K, solver=3), "^solver: expected a string, got int 3$"),
    (lambda: keel.realize(P, K, objective=None), "^objective: expected a string"),
    (lambda: keel.solve(Square(), tolerance="x"), "^tolerance: expected a real number"),
    (lambda: keel.solve(Square(), max_iterations=2.5), "^max_iterations: expected an integer"),
    (lambda: keel.solve(Square(), max_iterations=0), "^max_iterations: 0, expected 1 to"),
    (lambda: keel.solve(Square(), time_limit=-1), r"^time_limit: -1.0, expected >= 0$"),
    (lambda: keel.solve(Square(), 3), "^solver: expected a string, got int 3$"),
    (lambda: keel.analyze("uh60", h="x"), "^h: expected a real number, got str 'x'$"),
    (lambda: keel.analyze("uh60", h=1j), "^h: expected a real number, got complex 1j$"),
    (lambda: keel.finite_precision("uh60", h=[0.1]), "^h: expected a real number, got list"),
    (lambda: keel.stability_analysis("uh60", h=float("inf")), "^h: inf, expected a finite"),
    (lambda: keel.tune_lqr(P, [1j, 1], [1], [1, 0]), "^q: complex entries"),
    (lambda: keel.tune_lqr(P, [1, 1], [1], [1, 0], solvers="nlopt:slsqp"),
     "^solvers: expected a list of solver names, got str 'nlopt:slsqp'$"),
    (lambda: keel.tune_lqr(P, [1, 1], [1], [1, 0], starts=10 ** 6),
     "^starts: 1000000, expected 0 to 100000$"),
    (lambda: keel.TransferFunction([1.0], [1.0, 1.0], dt="x"), None),
])
def test_a_wrong_argument_is_a_value_error_naming_it(call, message):
    if message is None:  # a C++ class's own scalar: still a TypeError, but never accepted
        with pytest.raises((TypeError, ValueError)):
            call()
        return
    with pytest.raises(ValueError, match=message):
        call()


# ---- case files: every malformed file of tests/cases/bad, through the module

def _bad_case_files():
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    bad = os.path.join(root, "tests", "cases", "bad")
    rows = []
    for line in open(os.path.join(bad, "expected.txt")):
        if line.startswith("#") or not line.strip():
            continue
        f = line.rstrip("\n").split("\t")
        rows.append((os.path.join(bad, f[0]), f[1], f[2], len(f) > 3 and f[3] == "run"))
    return rows


@pytest.mark.parametrize("path, field, message, runs", _bad_case_files(),
                         ids=lambda v: os.path.basename(v) if isinstance(v, str) else None)
def test_a_malformed_case_file_is_a_value_error_naming_the_field(path, field, message, runs):
    # tests/cases/bad/expected.txt: the file's JSON path and message. A file marked "run"
    # parses; its tasks cannot run on its loop, so keel.realize_case refuses it.
    with pytest.raises(ValueError) as e:
        keel.realize_case(keel.load_case(path)) if runs else keel.load_case(path)
    text = str(e.value)
    assert len(text.splitlines()) == 1
    assert field + ": " in text and message in text, text


def test_a_case_dict_that_json_cannot_hold_is_refused_naming_the_key():
    with pytest.raises(ValueError, match="^case: "):
        keel.load_case({"name": "x", "plant": {"A": [[1j]]}})
    with pytest.raises(ValueError, match="^case: "):
        keel.load_case(12)


# ---- Ctrl-C: KeyboardInterrupt within 1 s of SIGINT

def _interrupt_latency(body, tmp_path, wait=1.0):
    """Runs `body` (Python source, after `import keel`) in a child that prints 'go' just before
    it; SIGINT `wait` s after 'go'; returns (seconds from SIGINT to the child's exit, stderr)."""
    script = tmp_path / "child.py"
    script.write_text("import sys, keel\nprint('go', flush=True)\n" + textwrap.dedent(body) +
                      "\nprint('finished', flush=True)\n")
    child = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, cwd=str(tmp_path))
    try:
        assert child.stdout.readline().strip() == "go"
        time.sleep(wait * SLOW)
        assert child.poll() is None, "the call ended before the interrupt: make it longer"
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=30 * SLOW)
        latency = time.monotonic() - sent
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    print("SIGINT -> exit: %.3f s" % latency)  # pytest -s shows the measured latencies
    assert "finished" not in out
    assert child.returncode != 0 and "KeyboardInterrupt" in err, err[-2000:]
    return latency, err


# 1 s is the contract; the slack is for a loaded machine (five builds on two cores).
LATENCY = 1.0 + 2.0 * SLOW


def test_ctrl_c_stops_a_realization_search(tmp_path):
    latency, _ = _interrupt_latency("""
        plant = keel.load_case('uh60').plant
        k = keel.load_case('uh60').controller
        keel.realize(plant, k, starts=20000)
    """, tmp_path)
    assert latency < LATENCY


def test_ctrl_c_stops_a_bench_run(tmp_path):
    latency, _ = _interrupt_latency("keel.bench('default')", tmp_path)
    assert latency < LATENCY


def test_ctrl_c_stops_a_study(tmp_path):
    # `keel realize FILE` through Python: the UH-60 case file with one realize task of 5000
    # random starts (minutes of work).
    case = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__)))), "problems", "cases", "uh60.json")
    latency, _ = _interrupt_latency("""
        import json
        case = json.load(open(%r))
        case["run"] = [{"task": "realize", "objectives": ["psi"], "solvers": ["nlopt:lbfgs"],
                        "starts": 5000}]
        keel.realize_case(case)
    """ % case, tmp_path)
    assert latency < LATENCY


@pytest.mark.parametrize("solver", ["nlopt:neldermead", "ipopt"])
def test_ctrl_c_stops_a_python_defined_solve(tmp_path, solver):
    # Rosenbrock at 20 ms an evaluation: seconds of work for either solver, and the signal
    # arrives while a callback sleeps on the solver's thread.
    latency, _ = _interrupt_latency("""
        import time
        class Slow(keel.Problem):
            x0 = [-1.2, 1.0]
            def dimension(self):
                return 2
            def objective(self, x):
                time.sleep(0.02)
                return 100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2
            def gradient(self, x):
                time.sleep(0.02)
                return [-400 * x[0] * (x[1] - x[0] ** 2) - 2 * (1 - x[0]),
                        200 * (x[1] - x[0] ** 2)]
        keel.solve(Slow(), %r, tolerance=1e-14, max_iterations=10**6)
    """ % solver, tmp_path)
    assert latency < LATENCY


# ---- threads: a solver that is not thread-safe (Ipopt with MUMPS) is serialized

def _in_threads(count, work):
    results, errors = [None] * count, []

    def run(i):
        try:
            results[i] = work(i)
        except BaseException as e:  # noqa: B902 (reported below)
            errors.append(repr(e))
    threads = [threading.Thread(target=run, args=(i,)) for i in range(count)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    return results


def test_eight_threads_solve_with_ipopt():
    def work(i):
        return keel.solve(Rosenbrock(), "ipopt", x0=[-1.2 + 0.1 * i, 1.0], tolerance=1e-12)
    for r in _in_threads(8, work):
        assert r.status == "converged", r.message
        assert r.x == pytest.approx([1.0, 1.0], abs=1e-6)


def test_four_threads_realize_with_ipopt():
    plant = keel.StateSpace([[0, 1], [0, -2]], [[0], [1]], [[1, 0]])
    k = keel.ss(keel.TransferFunction([8, 8], [1, 6]))
    k = keel.StateSpace(k.A, k.B, -k.C, -k.D)
    serial = keel.realize(plant, k, solver="ipopt", starts=1)
    for r in _in_threads(4, lambda i: keel.realize(plant, k, solver="ipopt", starts=1)):
        # The same search in every thread: the same best Psi as alone (the search is
        # deterministic), so no thread saw another's solver state.
        assert r.best is not None and serial.best is not None
        assert r.best.psi_total == pytest.approx(serial.best.psi_total, rel=1e-9)


def test_an_ipopt_solve_inside_an_ipopt_callback_does_not_deadlock(tmp_path):
    # The serialization is per process but reentrant: the inner solve runs on the thread that
    # holds it. Outer: min (y*(x) - 1)^2 with y*(x) = argmin (y - x)^2 = x, so x* = 1.
    script = tmp_path / "nested.py"
    script.write_text(textwrap.dedent("""
        import keel
        class Inner(keel.Problem):
            def __init__(self, x):
                self.x0, self.target = [0.0], x
            def dimension(self):
                return 1
            def objective(self, y):
                return float((y[0] - self.target) ** 2)
            def gradient(self, y):
                return [2 * (y[0] - self.target)]
        class Outer(keel.Problem):
            x0 = [3.0]
            def dimension(self):
                return 1
            def objective(self, x):
                y = keel.solve(Inner(float(x[0])), "ipopt", tolerance=1e-12).x[0]
                return (y - 1) ** 2
            def gradient(self, x):
                return [2 * (x[0] - 1)]
        r = keel.solve(Outer(), "ipopt", tolerance=1e-12)
        print(r.status, r.x[0])
    """))
    p = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                       timeout=20 * SLOW)
    status, x = p.stdout.split()
    assert p.returncode == 0 and status == "converged", p.stderr
    assert float(x) == pytest.approx(1.0, abs=1e-6)


# ---- bench: every suite returns its results; a report folder is checked before the work

def test_bench_reference_returns_the_slicot_comparison():
    # It returned an empty result. Small: sizes 10, one timed run, a 100-point r_R grid (~2 s).
    r = keel.bench("reference", sizes=[10], repetitions=1, grid_points=100)
    rows = r["reference"]
    assert {row["reference"] for row in rows} == {"SB02OD", "SB03MD", "SB04MD", "AB13DD", "grid"}
    equations = [row for row in rows if row["kind"] in ("care", "dare", "lyapunov", "sylvester")
                 and row["case"].startswith("random-")]
    assert {row["n"] for row in equations} == {10}  # sizes=[10]: the random equations of order 10
    hinf = [row for row in rows if row["kind"] == "hinf"]
    assert hinf
    for row in hinf:  # keel's H-infinity norm against SLICOT's AB13DD, an independent method
        assert row["keel_status"] == row["ref_status"] == "solved", row
        assert row["keel_value"] == pytest.approx(row["ref_value"], rel=1e-6), row["case"]
    for row in rows:
        if row["kind"] == "r_R" and row["ref_status"] == "solved":
            # The grid's radius is that of its best (refined) frequency: never below r_R.
            assert row["keel_value"] <= row["ref_value"] * (1 + 1e-9), row["case"]


def test_bench_carex_returns_the_riccati_rows():
    r = keel.bench("carex", repetitions=1)
    assert r["records"] == [] and len(r["riccati"]) >= 20
    assert {row["name"].split()[0] for row in r["riccati"]} >= {"CAREX", "DAREX"}
    assert {row["equation"] for row in r["riccati"]} == {"care", "dare"}


def test_bench_refuses_a_user_folder_before_the_work(tmp_path):
    user = tmp_path / "mine"
    user.mkdir()
    (user / "notes.txt").write_bytes(b"my notes\n")
    t0 = time.monotonic()
    with pytest.raises(ValueError, match=str(user)):
        keel.bench("default", out=str(user))
    assert time.monotonic() - t0 < 5 * SLOW  # refused up front, not after the solves
    assert (user / "notes.txt").read_bytes() == b"my notes\n"
    assert sorted(os.listdir(user)) == ["notes.txt"]


@pytest.mark.parametrize("kwargs, message", [
    (dict(jobs=0), "^jobs: 0, expected 1 to 1024$"),
    (dict(jobs=10 ** 12), "^jobs: 1000000000000, expected 1 to 1024$"),
    (dict(jobs=1.5), "^jobs: expected an integer, got float 1.5$"),
    (dict(jobs=True), "^jobs: expected an integer, got bool True$"),
    (dict(sizes="10"), "^sizes: expected a list of integers"),
    (dict(sizes=[10.5]), "^sizes: expected a list of integers"),
    (dict(sizes=[10]), "^sizes: only for the large and reference suites$"),
    (dict(sizes=[0]), "^sizes: 0, expected 1 to 100000$"),
    (dict(sizes=[10 ** 9]), "^sizes: 1000000000, expected 1 to 100000$"),
    (dict(sizes=[]), "^sizes: empty"),
    (dict(repetitions=0), "^repetitions: 0, expected 1 to 1000$"),
    (dict(repetitions=2000000000), "^repetitions: 2000000000, expected 1 to 1000$"),
    (dict(repetitions="3"), "^repetitions: expected an integer"),
    (dict(grid_points=99), "^grid_points: 99, expected 100 to 10000000$"),
    (dict(grid_points=1000), "^grid_points: only for the reference suite$"),
    (dict(out=""), "^out: empty, expected a folder$"),
])
def test_bench_arguments_are_checked(kwargs, message):
    with pytest.raises(ValueError, match=message):
        keel.bench("uh60", **kwargs)


# ---- python3 -m keel: one line on stderr, exit 2 for refused input, no traceback

@pytest.mark.parametrize("args, message", [
    (["analyze", "--h", "x"], "argument --h: invalid float value: 'x'"),
    (["analyze", "--h", "nan"], "--h"),
    (["analyze", "--h", "-1"], "--h"),
    (["analyze", "nosuch.json"], "nosuch.json"),
    (["analyze", "quadrotor"], "unknown case 'quadrotor'"),
    (["frobnicate"], "invalid choice: 'frobnicate'"),
    ([], "the following arguments are required"),
    (["analyze", "--bogus"], "unrecognized arguments: --bogus"),
])
def test_python_m_keel_refuses_bad_input_in_one_line(args, message, tmp_path):
    p = subprocess.run([sys.executable, "-m", "keel", *args, "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, cwd=str(tmp_path))
    assert p.returncode == 2, p.stderr
    assert len(p.stderr.splitlines()) == 1 and message in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""
    assert not (tmp_path / "o").exists()


def test_python_m_keel_refuses_an_out_folder_it_did_not_write(tmp_path):
    victim = tmp_path / "o" / "analyze-uh60"
    victim.mkdir(parents=True)
    (victim / "report.md").write_bytes(b"mine\n")
    p = subprocess.run([sys.executable, "-m", "keel", "analyze", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, cwd=str(tmp_path))
    assert p.returncode == 2 and len(p.stderr.splitlines()) == 1, p.stderr
    assert "Traceback" not in p.stderr and str(victim) in p.stderr
    assert (victim / "report.md").read_bytes() == b"mine\n"


def test_python_m_keel_ctrl_c_exits_130_in_one_line(tmp_path):
    # analyze of a 1460-state sparse chain under an order-30 controller (below the dense
    # certificate limit, so every form is analyzed): about 2.3 s of work on an idle machine,
    # interrupted 1 s after the start (the import takes about 0.4 s).
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    case = tmp_path / "chain.json"
    with open(case, "w") as f:
        subprocess.run([os.path.join(root, "scripts", "make-chain-case.sh"), "1460", "30"],
                       stdout=f, check=True)
    child = subprocess.Popen([sys.executable, "-m", "keel", "analyze", str(case), "--out",
                              str(tmp_path / "o")], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, cwd=str(tmp_path))
    time.sleep(1.0 * SLOW)
    assert child.poll() is None, "analyze ended before the interrupt"
    sent = time.monotonic()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=30 * SLOW)
    print("SIGINT -> exit: %.3f s" % (time.monotonic() - sent))
    assert child.returncode == 130 and err == "keel: interrupted\n", (child.returncode, err)
    assert out == "" and not (tmp_path / "o").exists()  # no report, not even the folder
