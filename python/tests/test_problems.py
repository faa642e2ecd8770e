"""Problems written in Python, solved by keel's backends with the normalized status: Rosenbrock
(optimum (1, 1), value 0), Hock-Schittkowski 71 (value 17.0140173 at (1, 4.743, 3.8211,
1.37941); Hock & Schittkowski 1981) and a control objective on psi_total whose minimum has a
closed form."""
import math

import numpy as np
import pytest

import keel


class Rosenbrock(keel.Problem):
    x0 = [-1.2, 1.0]

    def dimension(self):
        return 2

    def objective(self, x):
        return 100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2

    def gradient(self, x):
        return [-400 * x[0] * (x[1] - x[0] ** 2) - 2 * (1 - x[0]), 200 * (x[1] - x[0] ** 2)]


class Hs71(keel.Problem):
    """min x1 x4 (x1 + x2 + x3) + x3, x1 x2 x3 x4 >= 25, sum x_i^2 = 40, 1 <= x <= 5."""
    x0 = [1.0, 5.0, 5.0, 1.0]

    def dimension(self):
        return 4

    def lower_bounds(self):
        return [1.0] * 4

    def upper_bounds(self):
        return [5.0] * 4

    def objective(self, x):
        return x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]

    def gradient(self, x):
        return [x[3] * (2 * x[0] + x[1] + x[2]), x[0] * x[3], x[0] * x[3] + 1,
                x[0] * (x[0] + x[1] + x[2])]

    def constraint_count(self):
        return 2

    def constraints(self, x):
        return [x[0] * x[1] * x[2] * x[3], float(np.dot(x, x))]

    def constraint_lower_bounds(self):
        return [25.0, 40.0]

    def constraint_upper_bounds(self):
        return [math.inf, 40.0]

    def jacobian(self, x):
        return [[x[1] * x[2] * x[3], x[0] * x[2] * x[3], x[0] * x[1] * x[3], x[0] * x[1] * x[2]],
                [2 * x[0], 2 * x[1], 2 * x[2], 2 * x[3]]]


HS71_X = [1.0, 4.74299963, 3.82114998, 1.37940829]
HS71_F = 17.0140172891519


@pytest.mark.parametrize("solver", ["ipopt", "nlopt:slsqp", "ceres:lbfgs"])
def test_rosenbrock(solver):
    r = keel.solve(Rosenbrock(), solver, tolerance=1e-12, max_iterations=2000)
    assert r.status == "converged", r.message
    assert r.x == pytest.approx([1.0, 1.0], abs=1e-5)
    assert r.objective < 1e-10
    assert r.solver == solver and r.objective_evaluations > 0


@pytest.mark.parametrize("solver", ["ipopt", "nlopt:slsqp"])
def test_hs71(solver):
    r = keel.solve(Hs71(), solver, tolerance=1e-10)
    assert r.status == "converged", r.message
    assert r.objective == pytest.approx(HS71_F, rel=1e-7)
    assert r.x == pytest.approx(HS71_X, rel=1e-5)
    assert r.max_constraint_violation < 1e-6


def test_hs71_is_refused_by_an_unconstrained_solver():
    # ceres:lbfgs takes neither bounds nor constraints: the normalized status says so.
    r = keel.solve(Hs71(), "ceres:lbfgs")
    assert r.status == "refused" and r.message


class Scaling(keel.Problem):
    """min over t of Psi_total with the first-order controller in coordinates t (x = log t),
    divided by its value at t = 1 (a unit-sized problem for every solver's first step)."""

    def __init__(self, f):
        self.f = f
        self.scale = f.value(np.eye(1))
        self.x0 = [0.0]

    def dimension(self):
        return 1

    def objective(self, x):
        return self.f.value(np.array([[math.exp(x[0])]])) / self.scale

    def gradient(self, x):
        t = math.exp(x[0])
        _, g = self.f.value_and_gradient(np.array([[t]]))
        return [g[0, 0] * t / self.scale]


def test_a_control_objective_in_python_reaches_its_closed_form_minimum():
    # dc_motor_lead: a first-order controller. With A_c -> A_c, B_c -> B_c / t, C_c -> C_c t,
    # Psi(t) = alpha + beta t^2 + gamma / t^2 (every d lambda / d X_ij scales with t or 1/t), so
    # min Psi = alpha + 2 sqrt(beta gamma) at t^4 = gamma / beta. alpha, beta, gamma from three
    # values of Psi, then every solver must reach that minimum.
    plant = keel.StateSpace([[0, 1], [0, -2]], [[0], [1]], [[1, 0]])
    k = keel.ss(keel.TransferFunction([8, 8], [1, 6]))
    k = keel.StateSpace(k.A, k.B, -k.C, -k.D)
    f = keel.psi_total_of_T(plant, k)
    ts = [1.0, 2.0, 0.5]
    M = np.array([[1, t ** 2, t ** -2] for t in ts])
    alpha, beta, gamma = np.linalg.solve(M, [f.value(np.array([[t]])) for t in ts])
    assert f.value(np.array([[3.0]])) == pytest.approx(alpha + 9 * beta + gamma / 9, rel=1e-10)
    best = alpha + 2 * math.sqrt(beta * gamma)
    for solver in ("ipopt", "nlopt:slsqp", "ceres:lbfgs"):
        r = keel.solve(Scaling(f), solver, tolerance=1e-12)
        assert r.status == "converged", (solver, r.message)
        assert r.objective * Scaling(f).scale == pytest.approx(best, rel=1e-9), solver
        assert math.exp(4 * r.x[0]) == pytest.approx(gamma / beta, rel=1e-4), solver


class Raises(Rosenbrock):
    def objective(self, x):
        raise RuntimeError("no value here")


def test_an_exception_in_python_fails_the_solve_with_its_message():
    r = keel.solve(Raises(), "nlopt:lbfgs")
    assert r.status == "failed" and "no value here" in r.message


def test_bad_solver_start_and_problem_are_value_errors():
    with pytest.raises(ValueError, match="unknown solver|nlopt:nope"):
        keel.solve(Rosenbrock(), "nlopt:nope")
    with pytest.raises(ValueError, match="^x0: 3 entries, expected 2"):
        keel.solve(Rosenbrock(), "nlopt:lbfgs", x0=[0, 0, 0])
    with pytest.raises(ValueError, match="^problem: expected a keel.Problem"):
        keel.solve(object(), "nlopt:lbfgs")


class NoGradient(Rosenbrock):
    gradient = keel.Problem.gradient


def test_a_gradient_solver_refuses_a_problem_without_gradient():
    r = keel.solve(NoGradient(), "nlopt:lbfgs")
    assert r.status == "refused"
    assert keel.solve(NoGradient(), "nlopt:neldermead", tolerance=1e-12,
                      max_iterations=20000).x == pytest.approx([1, 1], abs=1e-4)
