"""keel from Python: non-fragile controller synthesis on the same C++ library as the keel command.

Models come from numpy arrays (or any object with A, B, C, D and dt attributes, as
python-control's StateSpace has); keel's loop adds the controller's output to the plant input
(u = +K(s) y), so a controller designed for u = -K(s) y enters with C and D negated, as in case
files. Reports are dicts with the keys of the command's JSON, readable as attributes too
(report.loops[0].forms[0].psi_total). Bad input raises ValueError with keel's one-line message,
numerical failures keel.NumericalError. docs/python.md has a complete example.
"""
import math as _math

import numpy as _np

from . import _keel
from ._keel import (  # noqa: F401  (the public names)
    CaseFile,
    ClosedLoop,
    NumericalError,
    PsiOfT,
    Realization,
    StateSpace,
    TransferFunction,
    load_case,
    solver_names,
)

__all__ = [
    "StateSpace", "TransferFunction", "ClosedLoop", "Realization", "PsiOfT", "CaseFile",
    "NumericalError", "Report", "Problem", "as_statespace", "ss", "tf", "c2d", "feedback",
    "closed_loop", "similarity_transform", "controllable_companion", "observable_companion",
    "modal_form", "normalized_modal_form", "balanced_realization", "schur_form", "care", "dare",
    "lqr", "dlqr", "psi_total", "psi_total_of_T", "eigenvalue_sensitivities",
    "real_stability_radius", "complex_stability_radius", "fwl_margin", "realization_bounds",
    "solver_names", "load_case", "analyze", "realize", "realize_case", "finite_precision",
    "stability_analysis", "tune_lqr", "solve", "bench",
]


class Report(dict):
    """A study report: a dict with the keys of the command's JSON, also read as attributes."""

    def __getattr__(self, key):
        try:
            return self[key]
        except KeyError as e:
            raise AttributeError(key) from e


def _report(value):
    if isinstance(value, dict):
        return Report({k: _report(v) for k, v in value.items()})
    if isinstance(value, list):
        return [_report(v) for v in value]
    return value


# ---- argument checks: a wrong type is a ValueError naming the argument (not pybind11's
# "incompatible function arguments" with the C++ signature)

def _what(value):
    text = repr(value)
    return "%s %s" % (type(value).__name__, text if len(text) <= 40 else text[:37] + "...")


def _int(value, field, lo=None, hi=None):
    """An integer argument (int or numpy integer, not bool) in [lo, hi]."""
    if isinstance(value, bool) or not isinstance(value, (int, _np.integer)):
        raise ValueError("%s: expected an integer, got %s" % (field, _what(value)))
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        expected = (">= %d" % lo if hi is None else "<= %d" % hi if lo is None
                    else "%d to %d" % (lo, hi))
        raise ValueError("%s: %d, expected %s" % (field, v, expected))
    return v


def _real(value, field, positive=False, allow_zero=True):
    """A real, finite argument (int, float or numpy real, not bool); > 0 when positive (>= 0 with
    allow_zero)."""
    if isinstance(value, bool) or not isinstance(value, (int, float, _np.integer, _np.floating)):
        raise ValueError("%s: expected a real number, got %s" % (field, _what(value)))
    v = float(value)
    if not _math.isfinite(v):
        raise ValueError("%s: %r, expected a finite number" % (field, v))
    if positive and not (v > 0 or (allow_zero and v == 0)):
        raise ValueError("%s: %r, expected %s" % (field, v, ">= 0" if allow_zero else "> 0"))
    return v


def _text(value, field):
    if not isinstance(value, str):
        raise ValueError("%s: expected a string, got %s" % (field, _what(value)))
    return value


def _tf(value, field="tf"):
    if not isinstance(value, TransferFunction):
        raise ValueError("%s: expected a keel.TransferFunction, got %s" % (field, _what(value)))
    return value


def as_statespace(sys, field="sys"):
    """A keel.StateSpace from a keel.StateSpace, a keel.TransferFunction, or any object with
    A, B, C, D and dt attributes (python-control's StateSpace: dt None or 0 is continuous).
    ValueError naming `field` for anything else."""
    if isinstance(sys, StateSpace):
        return sys
    if isinstance(sys, TransferFunction):
        return _keel.ss(sys)
    missing = [k for k in ("A", "B", "C", "D") if not hasattr(sys, k)]
    if missing:
        raise ValueError("%s: a %s has no %s (expected a state-space model)"
                         % (field, type(sys).__name__, ", ".join(missing)))
    dt = getattr(sys, "dt", 0)
    if dt is None:
        dt = 0
    if dt is True:
        raise ValueError("dt: True (a discrete model without a sample time); give the period in s")
    # The arrays as they are: keel refuses complex or non-numeric entries naming the matrix
    # (numpy's float cast would drop an imaginary part).
    return StateSpace(sys.A, sys.B, sys.C, sys.D, dt)


def ss(tf):
    """A transfer function's controllable companion form (keel's transfer-function form)."""
    return _keel.ss(_tf(tf))


def controllable_companion(tf):
    """The controllable companion form of a keel.TransferFunction."""
    return _keel.controllable_companion(_tf(tf))


def observable_companion(tf):
    """The observable companion form of a keel.TransferFunction."""
    return _keel.observable_companion(_tf(tf))


def tf(sys):
    """A SISO state-space model as a keel.TransferFunction."""
    return _keel.tf(as_statespace(sys))


def c2d(sys, h, method="zoh"):
    """Discretization at h seconds (> 0): 'zoh' or 'tustin'."""
    return _keel.c2d(as_statespace(sys), _real(h, "h", positive=True, allow_zero=False),
                     _text(method, "method"))


def feedback(sys1, sys2, sign=-1):
    """sys1 with sys2 in its feedback path, u1 = r + sign * y2 (python-control's sign)."""
    if _int(sign, "sign") not in (-1, 1):
        raise ValueError("sign: %d, expected -1 or +1" % sign)
    return _keel.feedback(as_statespace(sys1, "sys1"), as_statespace(sys2, "sys2"), int(sign))


def similarity_transform(sys, T):
    """(T^-1 A T, T^-1 B, C T, D)."""
    return _keel.similarity_transform(as_statespace(sys), T)


def modal_form(sys):
    """Real modal (Jordan) form, unscaled: a keel.Realization (system, T)."""
    return _keel.modal_form(as_statespace(sys))


def normalized_modal_form(sys):
    """Real modal form with normalized eigenvectors: a keel.Realization."""
    return _keel.normalized_modal_form(as_statespace(sys))


def balanced_realization(sys):
    """Balanced stable part (normalized modal for the rest): a keel.Realization."""
    return _keel.balanced_realization(as_statespace(sys))


def schur_form(sys):
    """Ordered real Schur form: a keel.Realization."""
    return _keel.schur_form(as_statespace(sys))


def care(A, B, Q, R, S=None):
    """Stabilizing CARE solution: {'P', 'K', 'closed_loop_eigenvalues', 'relative_residual',
    'condition_u11'}."""
    return _keel.care(A, B, Q, R, S)


def dare(A, B, Q, R, S=None):
    """Stabilizing DARE solution, the same keys as care."""
    return _keel.dare(A, B, Q, R, S)


def lqr(sys, Q, R):
    """Continuous LQR: (K, P, eigenvalues of A - B K), as python-control's lqr."""
    return _keel.lqr(as_statespace(sys), Q, R)


def dlqr(sys, Q, R):
    """Discrete LQR: (K, P, eigenvalues)."""
    return _keel.dlqr(as_statespace(sys), Q, R)


def closed_loop(plant, controller):
    """keel's closed loop of plant and controller (u = +controller(y)): A_cl = M0 + M1 X M2."""
    return _keel.closed_loop(as_statespace(plant, "plant"),
                             as_statespace(controller, "controller"))


def _loop(loop_or_plant, controller):
    if controller is None:
        if not isinstance(loop_or_plant, ClosedLoop):
            raise ValueError("loop: expected a keel.ClosedLoop, or a plant and a controller")
        return loop_or_plant
    return closed_loop(loop_or_plant, controller)


def eigenvalue_sensitivities(loop_or_plant, controller=None):
    """d lambda_k / d X = a_k b_k^T: {'eigenvalues', 'a', 'b', 'eigenvector_condition',
    'well_defined'}."""
    return _keel.eigenvalue_sensitivities(_loop(loop_or_plant, controller))


def real_stability_radius(loop_or_plant, controller=None):
    """r_R: {'radius', 'frequency' (rad/s), 'certified', 'note', 'destabilizing_perturbation'}."""
    return _keel.real_stability_radius(_loop(loop_or_plant, controller))


def complex_stability_radius(loop_or_plant, controller=None):
    """r_C: {'radius', 'frequency', 'certified', 'note'}."""
    return _keel.complex_stability_radius(_loop(loop_or_plant, controller))


def fwl_margin(loop_or_plant, controller=None, perturbation="additive"):
    """(mu, bits): the first-order max-norm FWL margin and the word length it implies."""
    return _keel.fwl_margin(_loop(loop_or_plant, controller), _text(perturbation, "perturbation"))


def realization_bounds(loop_or_plant, controller=None):
    """Psi_total and r_R bounds over every realization of the controller."""
    return _keel.realization_bounds(_loop(loop_or_plant, controller))


def psi_total(loop_or_plant, controller=None, **options):
    """Psi_total of a loop (or of plant and controller): options perturbation ('additive',
    'multiplicative'), sensitivity_of ('eigenvalue', 'stability_distance'), parameter_weighting
    ('all', 'skip_trivial'), eigenvalue_weighting ('unit', 'stability_margin', 'user'),
    user_weights (one per closed-loop eigenvalue)."""
    return _keel.psi_total(_loop(loop_or_plant, controller), **options)


def psi_total_of_T(loop_or_plant, controller=None, **options):
    """Psi_total as a function of the controller's coordinates T: an object with value(T) and
    value_and_gradient(T) -> (Psi, dPsi/dT), from one eigen-decomposition at T = I."""
    return PsiOfT(_loop(loop_or_plant, controller), **options)


# Random starts of a search: the range of `keel realize --starts` and of a case file's "starts"
# (each start keeps its point and run record: 10^7 starts took 2.8 GB in 120 s).
MAX_STARTS = 100000


def realize(plant, controller, objective="psi", solver="nlopt:lbfgs", starts=2, seed=1,
            tolerance=1e-10, name="python", **options):
    """The realization search of `keel realize` on any loop: every start (identity, modal,
    balanced, Schur/QR and `starts` seeded random ones) with `solver`, validated independently;
    the report has the keys of `keel realize --json` (best: A, B, C, D, T, psi_total, ...)."""
    k = as_statespace(controller, "controller")
    search = _keel.RealizationSearch(
        as_statespace(plant, "plant"), k, _text(objective, "objective"),
        _int(starts, "starts", 0, MAX_STARTS), _int(seed, "seed", 0, 2 ** 32 - 1), **options)
    return _report(search.solve(_text(solver, "solver"),
                                _real(tolerance, "tolerance", positive=True, allow_zero=False),
                                _text(name, "name"), k))


def _case(case):
    return case if isinstance(case, CaseFile) else load_case(case)


def _h(h, field="h"):
    return None if h is None else _real(h, field)


def _analysis(case, h=None, h_field="h"):
    c = _case(case)
    h = _h(h, h_field)
    report, text, markdown = _keel._analyze(c, h, h_field)
    return c, _report(report), text, markdown


def analyze(case, h=None):
    """The fragility table of `keel analyze` for a case (a path, a dict with a case file's keys,
    a keel.CaseFile, or 'uh60' / 'uh60-deg' / 'quadrotor'), with the same keys as its --json."""
    return _analysis(case, h)[1]


def realize_case(case):
    """Every realize task of a case file, as `keel realize FILE --json`."""
    return _report(_keel._realize_case(_case(case)))


def finite_precision(case, h=None, solver="nlopt:lbfgs"):
    """`keel finite-precision` for a case: per discrete realization the shortest stable word
    lengths (fixed point, floating point) and the poles with quantized coefficients, and the
    min-Psi optimum. A continuous case is sampled at h (default 0.01 s), a discrete one at its own."""
    return _report(_keel._finite_precision(_case(case), _h(h), _text(solver, "solver")))


def stability_analysis(case, h=None):
    """`keel nyquist` / `keel circle` for a case: the multivariable Nyquist count, gain, phase and
    disk margins, the circle-criterion sectors and their simulations, for the loop as given and,
    for continuous models, sampled at h (default 0.01 s; a discrete case at its own)."""
    return _report(_keel._stability_analysis(_case(case), _h(h)))


def tune_lqr(plant, q, r, x0, objective="psi", solvers=("nlopt:slsqp",), starts=0,
             cost_margin=0.1):
    """LQR weight tuning (`keel quadrotor tune` on any continuous plant): the diagonal weights
    around q, r that minimize Psi_total (objective 'psi') or maximize r_R ('rs') of the LQR loop,
    with the decay and cost constraints; the report of lqr_tuning_report (best, runs, nominal)."""
    if isinstance(solvers, str) or not all(isinstance(n, str) for n in solvers):
        raise ValueError("solvers: expected a list of solver names, got %s" % _what(solvers))
    return _report(_keel._tune_lqr(as_statespace(plant, "plant"), q, r, x0,
                                   _text(objective, "objective"), list(solvers),
                                   _int(starts, "starts", 0, MAX_STARTS),
                                   _real(cost_margin, "cost_margin")))


def bench(suite, jobs=1, out=None, sizes=None, repetitions=None, grid_points=None):
    """`keel bench`: a suite name (uh60, quadrotor, random, carex, large, reference, default, all)
    or a case file; the results as in results.json (records and cases; the carex equations under
    'riccati', the large suite's measurements under 'scaling', keel against SLICOT under
    'reference'), and the report written to the folder `out` when given (checked before the
    work). sizes: the orders of the large and reference suites (`keel bench --sizes`);
    repetitions: timed runs per entry or row (`--repetitions`; defaults 1 per solver entry, 5 per
    equation, 3 per measurement); grid_points: frequencies of the reference suite's brute-force
    r_R grid (default 20,000, >= 100). Ctrl-C stops it within a second (KeyboardInterrupt)."""
    if sizes is not None:
        if isinstance(sizes, (str, bytes)) or not all(
                isinstance(n, (int, _np.integer)) and not isinstance(n, bool) for n in sizes):
            raise ValueError("sizes: expected a list of integers (state orders), got %r" % (sizes,))
        sizes = [_int(n, "sizes", 1, 100000) for n in sizes]
    jobs = _int(jobs, "jobs", 1, 1024)
    if out is not None and str(out) == "":
        raise ValueError("out: empty, expected a folder")
    return _report(_keel._bench(str(suite), jobs, "" if out is None else str(out), sizes,
                                None if repetitions is None
                                else _int(repetitions, "repetitions", 1, 1000),
                                None if grid_points is None
                                else _int(grid_points, "grid_points", 100, 10 ** 7)))


class Problem:
    """A nonlinear program written in Python, solved by keel's backends (keel.solve):
    minimize objective(x) subject to lower_bounds() <= x <= upper_bounds() and
    constraint_lower_bounds() <= constraints(x) <= constraint_upper_bounds().

    Subclasses define dimension() and objective(x); optionally gradient(x) (else only
    derivative-free solvers take it), lower_bounds() / upper_bounds() (None = unbounded),
    constraint_count() with constraints(x), jacobian(x) (an m x n array) and their bounds, and
    starting_points() (a list of (name, x); default [("x0", self.x0)])."""

    def name(self):
        return type(self).__name__

    def dimension(self):
        raise NotImplementedError("dimension")

    def objective(self, x):
        raise NotImplementedError("objective")

    def gradient(self, x):
        raise NotImplementedError("gradient")

    def lower_bounds(self):
        return None

    def upper_bounds(self):
        return None

    def starting_points(self):
        return [("x0", _np.asarray(self.x0, dtype=float))]

    def constraint_count(self):
        return 0

    def constraints(self, x):
        raise NotImplementedError("constraints")

    def jacobian(self, x):
        raise NotImplementedError("jacobian")

    def constraint_lower_bounds(self):
        return None

    def constraint_upper_bounds(self):
        return None

    def has_gradient(self):
        return type(self).gradient is not Problem.gradient

    def has_jacobian(self):
        return type(self).jacobian is not Problem.jacobian


def solve(problem, solver="nlopt:lbfgs", x0=None, tolerance=1e-8, max_iterations=1000,
          time_limit=0.0):
    """Solves a keel.Problem with a registered solver (keel.solver_names()); the result has the
    normalized status ('converged', 'max_iterations', 'max_time', 'infeasible', 'failed',
    'refused'), x, objective and the counts. An exception in the problem's methods ends the solve
    with status 'failed' and its message."""
    if not isinstance(problem, Problem):
        raise ValueError("problem: expected a keel.Problem subclass, got %s" % type(problem).__name__)
    r = _report(_keel._solve(problem, _text(solver, "solver"), x0,
                             _real(tolerance, "tolerance", positive=True, allow_zero=False),
                             _int(max_iterations, "max_iterations", 1, 2 ** 31 - 1),
                             _real(time_limit, "time_limit", positive=True)))
    if isinstance(r.get("objective"), float) and _math.isnan(r["objective"]):
        r["objective"] = None
    return r
