"""Fragility from Python against the keel command's JSON for the same loops (UH-60 both plants,
a user's case file, the quadrotor) to 1e-12, and against finite differences and invariants."""
import numpy as np
import pytest

import keel
from conftest import assert_close, case

# The UH-60 loop built here from numpy arrays (docs/references.md section 1): the radian-
# consistent plant and the tabulated one, and the controller 625 (s + 2)^2 / (s (s + 50)^2).
UH60_A = {
    "uh60": [[-0.06, 0, -32.283], [0.04100302011710278, -3.1, 0], [0, 1, 0]],
    "uh60-deg": [[-0.06, 0, -32.283], [2.3493, -3.1, 0], [0, 1, 0]],
}
UH60_B = {"uh60": [[27.387382607253347], [-47.24], [0]], "uh60-deg": [[0.478], [-47.24], [0]]}


def uh60(variant):
    plant = keel.StateSpace(np.array(UH60_A[variant]), np.array(UH60_B[variant]),
                            np.array([[0.0, 0.0, 1.0]]))
    controller = keel.ss(keel.TransferFunction([625, 2500, 2500], [1, 100, 2500, 0]))
    return plant, controller


def given_row(table, loop=0):
    return table["loops"][loop]["forms"][0]


@pytest.mark.parametrize("variant", ["uh60", "uh60-deg"])
def test_uh60_from_numpy_equals_the_cli(cli, variant):
    table = cli("analyze", variant)
    plant, controller = uh60(variant)
    loop = keel.closed_loop(plant, controller)
    row = given_row(table)
    assert keel.psi_total(loop) == pytest.approx(row["psi_total"], rel=1e-12)
    assert keel.psi_total(loop, parameter_weighting="skip_trivial") == pytest.approx(
        row["psi_total_skip_trivial"], rel=1e-12)
    rr = keel.real_stability_radius(loop)
    assert rr["radius"] == pytest.approx(row["real_radius"], rel=1e-12)
    assert rr["certified"] == row["real_radius_certified"]
    assert keel.complex_stability_radius(loop)["radius"] == pytest.approx(row["complex_radius"],
                                                                           rel=1e-12)
    mu, bits = keel.fwl_margin(loop)
    assert mu == pytest.approx(row["fwl_mu"], rel=1e-12) and bits == row["fwl_bits"]
    b = keel.realization_bounds(loop)
    assert b["psi_lower_bound"] == pytest.approx(table["loops"][0]["bounds"]["psi_lower_bound"],
                                                 rel=1e-12)


def test_uh60_discrete_loop_from_numpy_equals_the_cli(cli):
    table = cli("analyze", "uh60", "--h", "0.01")
    plant, controller = uh60("uh60")
    loop = keel.closed_loop(keel.c2d(plant, 0.01, "zoh"), keel.c2d(controller, 0.01, "tustin"))
    row = given_row(table, 1)
    assert table["loops"][1]["sample_time"] == 0.01
    assert keel.psi_total(loop) == pytest.approx(row["psi_total"], rel=1e-12)
    assert keel.real_stability_radius(loop)["radius"] == pytest.approx(row["real_radius"],
                                                                       rel=1e-12)


def test_a_users_case_file_from_numpy_equals_the_cli(cli):
    # problems/cases/example_lead_lag.json: 1/(s^2 - 1) with the lead-lag in negative feedback,
    # which keel's loop (u = +K y) takes with C and D negated.
    table = cli("analyze", case("example_lead_lag.json"))
    plant = keel.StateSpace([[0, 1], [1, 0]], [[0], [1]], [[1, 0]])
    k = keel.ss(keel.TransferFunction([50, 30, 2.5], [1, 10.01, 0.1]))
    k = keel.StateSpace(k.A, k.B, -k.C, -k.D)
    row = given_row(table)
    assert keel.psi_total(plant, k) == pytest.approx(row["psi_total"], rel=1e-12)
    assert keel.real_stability_radius(keel.closed_loop(plant, k))["radius"] == pytest.approx(
        row["real_radius"], rel=1e-12)


@pytest.mark.parametrize("name", ["uh60.json", "uh60-deg.json", "example_lead_lag.json",
                                  "quadrotor.json", "discrete_mimo.json"])
def test_analyze_equals_the_cli_json(cli, name):
    assert_close(keel.analyze(case(name)), cli("analyze", case(name)))


def test_quadrotor_loop_from_the_case_equals_the_cli(cli):
    table = cli("analyze", case("quadrotor.json"))
    c = keel.load_case(case("quadrotor.json"))
    assert keel.psi_total(c.plant, c.controller) == pytest.approx(given_row(table)["psi_total"],
                                                                   rel=1e-12)


def test_destabilizing_perturbation_puts_a_pole_on_the_axis():
    plant, controller = uh60("uh60")
    loop = keel.closed_loop(plant, controller)
    r = keel.real_stability_radius(loop)
    delta = r["destabilizing_perturbation"]
    assert np.linalg.norm(delta, 2) == pytest.approx(r["radius"], rel=1e-9)
    a = loop.M0 + loop.M1 @ (loop.X + delta) @ loop.M2
    assert min(abs(np.linalg.eigvals(a).real)) < 1e-7
    assert keel.complex_stability_radius(loop)["radius"] <= r["radius"] * (1 + 1e-9)


def test_psi_of_T_at_identity_and_its_gradient_by_finite_differences():
    plant, controller = uh60("uh60")
    loop = keel.closed_loop(plant, controller)
    f = keel.psi_total_of_T(loop)
    assert f.value(np.eye(3)) == pytest.approx(keel.psi_total(loop), rel=1e-12)
    T = np.eye(3) + 0.1 * np.arange(9.0).reshape(3, 3) / 9
    v, g = f.value_and_gradient(T)
    # the same value as Psi_total of the transformed controller
    t = keel.similarity_transform(controller, T)
    assert v == pytest.approx(keel.psi_total(plant, t), rel=1e-9)
    for i, j in [(0, 0), (1, 2), (2, 1)]:
        e = np.zeros((3, 3))
        e[i, j] = 1e-6
        fd = (f.value(T + e) - f.value(T - e)) / 2e-6
        assert g[i, j] == pytest.approx(fd, rel=1e-5)


def test_eigenvalue_sensitivities_by_finite_differences():
    plant, controller = uh60("uh60")
    loop = keel.closed_loop(plant, controller)
    s = keel.eigenvalue_sensitivities(loop)
    assert s["well_defined"]
    lam = s["eigenvalues"]
    k = int(np.argmin(abs(lam + 70.36)))  # the simple real eigenvalue near -70.36
    d = np.outer(s["a"][:, k], s["b"][:, k])  # d lambda_k / d X
    i, j = np.unravel_index(np.argmax(abs(d)), d.shape)
    eps = 1e-6 * max(1.0, abs(loop.X[i, j]))

    def moved(step):
        X = loop.X.copy()
        X[i, j] += step
        ev = np.linalg.eigvals(loop.M0 + loop.M1 @ X @ loop.M2)
        return ev[np.argmin(abs(ev - lam[k]))]

    fd = (moved(eps) - moved(-eps)) / (2 * eps)
    assert fd == pytest.approx(d[i, j], rel=1e-6)


def test_unknown_option_values_name_the_option():
    plant, controller = uh60("uh60")
    with pytest.raises(ValueError, match="^perturbation: unknown value \"relative\""):
        keel.psi_total(plant, controller, perturbation="relative")
    with pytest.raises(ValueError, match="^user_weights: required"):
        keel.psi_total(plant, controller, eigenvalue_weighting="user")
    with pytest.raises(ValueError, match="^loop: "):
        keel.psi_total(plant)
