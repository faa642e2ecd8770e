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
    balanced_realization,
    c2d,
    care,
    complex_stability_radius,
    controllable_companion,
    dare,
    dlqr,
    eigenvalue_sensitivities,
    feedback,
    fwl_margin,
    load_case,
    lqr,
    modal_form,
    normalized_modal_form,
    observable_companion,
    realization_bounds,
    real_stability_radius,
    schur_form,
    similarity_transform,
    solver_names,
    ss,
    tf,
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


def as_statespace(sys):
    """A keel.StateSpace from a keel.StateSpace, a keel.TransferFunction, or any object with
    A, B, C, D and dt attributes (python-control's StateSpace: dt None or 0 is continuous)."""
    if isinstance(sys, StateSpace):
        return sys
    if isinstance(sys, TransferFunction):
        return ss(sys)
    missing = [k for k in ("A", "B", "C", "D") if not hasattr(sys, k)]
    if missing:
        raise ValueError("sys: a %s has no %s (expected a state-space model)"
                         % (type(sys).__name__, ", ".join(missing)))
    dt = getattr(sys, "dt", 0)
    if dt is None:
        dt = 0
    if dt is True:
        raise ValueError("dt: True (a discrete model without a sample time); give the period in s")
    # The arrays as they are: keel refuses complex or non-numeric entries naming the matrix
    # (numpy's float cast would drop an imaginary part).
    return StateSpace(sys.A, sys.B, sys.C, sys.D, dt)


def closed_loop(plant, controller):
    """keel's closed loop of plant and controller (u = +controller(y)): A_cl = M0 + M1 X M2."""
    return _keel.closed_loop(as_statespace(plant), as_statespace(controller))


def _loop(loop_or_plant, controller):
    if controller is None:
        if not isinstance(loop_or_plant, ClosedLoop):
            raise ValueError("loop: expected a keel.ClosedLoop, or a plant and a controller")
        return loop_or_plant
    return closed_loop(loop_or_plant, controller)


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


def realize(plant, controller, objective="psi", solver="nlopt:lbfgs", starts=2, seed=1,
            tolerance=1e-10, name="python", **options):
    """The realization search of `keel realize` on any loop: every start (identity, modal,
    balanced, Schur/QR and `starts` seeded random ones) with `solver`, validated independently;
    the report has the keys of `keel realize --json` (best: A, B, C, D, T, psi_total, ...)."""
    k = as_statespace(controller)
    search = _keel.RealizationSearch(as_statespace(plant), k, objective, starts, seed, **options)
    return _report(search.solve(solver, tolerance, name, k))


def _case(case):
    return case if isinstance(case, CaseFile) else load_case(case)


def _analysis(case, h=None, h_field="h"):
    c = _case(case)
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
    return _report(_keel._finite_precision(_case(case), h, solver))


def stability_analysis(case, h=None):
    """`keel nyquist` / `keel circle` for a case: the multivariable Nyquist count, gain, phase and
    disk margins, the circle-criterion sectors and their simulations, for the loop as given and,
    for continuous models, sampled at h (default 0.01 s; a discrete case at its own)."""
    return _report(_keel._stability_analysis(_case(case), h))


def tune_lqr(plant, q, r, x0, objective="psi", solvers=("nlopt:slsqp",), starts=0,
             cost_margin=0.1):
    """LQR weight tuning (`keel quadrotor tune` on any continuous plant): the diagonal weights
    around q, r that minimize Psi_total (objective 'psi') or maximize r_R ('rs') of the LQR loop,
    with the decay and cost constraints; the report of lqr_tuning_report (best, runs, nominal)."""
    return _report(_keel._tune_lqr(as_statespace(plant), q, r, x0, objective, list(solvers),
                                   starts, cost_margin))


def _count(value, field):
    """An int argument (not bool, not float), else ValueError naming it."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, _np.integer)):
        raise ValueError("%s: expected an integer, got %r" % (field, value))
    return int(value)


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
        sizes = [int(n) for n in sizes]
    jobs = _count(jobs, "jobs")
    if out is not None and str(out) == "":
        raise ValueError("out: empty, expected a folder")
    return _report(_keel._bench(str(suite), jobs, "" if out is None else str(out), sizes,
                                _count(repetitions, "repetitions"),
                                _count(grid_points, "grid_points")))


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
    r = _report(_keel._solve(problem, solver, x0, tolerance, max_iterations, time_limit))
    if isinstance(r.get("objective"), float) and _math.isnan(r["objective"]):
        r["objective"] = None
    return r
