"""Case files, the realization search, the benchmark runner and `python3 -m keel` from Python,
against the keel command and against invariants (the found realization has the controller's
transfer function; a search never ends above its start)."""
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import keel
from conftest import ROOT, assert_close, case, keel_binary

TIMING = {"wall_time_s", "evaluation_time_s", "median_of", "mpi_rank"}


def without(value, keys):
    if isinstance(value, dict):
        return {k: without(v, keys) for k, v in value.items() if k not in keys}
    if isinstance(value, list):
        return [without(v, keys) for v in value]
    return value


def test_a_case_from_a_dict_is_the_case_from_its_file():
    with open(case("example_lead_lag.json")) as f:
        d = json.load(f)
    a, b = keel.load_case(d), keel.load_case(case("example_lead_lag.json"))
    assert a.name == b.name == "example-lead-lag"
    assert np.array_equal(a.plant.A, b.plant.A) and np.array_equal(a.controller.C, b.controller.C)
    r1, r2 = keel.analyze(a), keel.analyze(b)
    r1.pop("source"), r2.pop("source")
    assert r1 == r2


def test_a_bad_case_dict_names_the_field():
    with pytest.raises(ValueError, match=r"^\(dict\): plant.A\[0\]: row has 2 entries, expected 1"):
        keel.load_case({"name": "bad", "plant": {"type": "state_space", "A": [[0, 1]],
                                                  "B": [[1]], "C": [[1]]}})
    with pytest.raises(ValueError, match="no_such.json"):
        keel.load_case("no_such.json")


def test_reports_read_as_attributes():
    r = keel.analyze("uh60")
    assert r.loops[0].forms[0].name == "given"
    assert r.published.figures[0].psi_total == 1.6011e10


@pytest.mark.parametrize("args", [["uh60"], ["uh60-deg", "--json"],
                                  ["problems/cases/example_lead_lag.json", "--json"],
                                  ["problems/cases/discrete_mimo.json"],
                                  ["uh60", "--h", "0.02", "--json"]])
def test_python_m_keel_analyze_prints_and_writes_what_keel_analyze_does(tmp_path, args):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(sys.path)
    py = subprocess.run([sys.executable, "-m", "keel", "--out", str(tmp_path / "py"), "analyze",
                         *args], cwd=ROOT, capture_output=True, text=True, env=env)
    cc = subprocess.run([keel_binary(), "--out", str(tmp_path / "cc"), "analyze", *args], cwd=ROOT,
                        capture_output=True, text=True)
    assert py.returncode == cc.returncode == 0, (py.stderr, cc.stderr)
    assert py.stdout.replace(str(tmp_path / "py"), "OUT") == \
        cc.stdout.replace(str(tmp_path / "cc"), "OUT")
    (name,) = os.listdir(tmp_path / "cc")
    for f in ("report.md", "table.json"):
        assert (tmp_path / "py" / name / f).read_bytes() == (tmp_path / "cc" / name / f).read_bytes()


def test_python_m_keel_refuses_bad_input_in_one_line(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(sys.path)
    p = subprocess.run([sys.executable, "-m", "keel", "--out", str(tmp_path), "analyze",
                        "tests/cases/bad/a_not_square.json"], cwd=ROOT, capture_output=True,
                       text=True, env=env)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr.count("\n") == 1 and "plant.A[0]: row has 2 entries" in p.stderr
    assert not os.listdir(tmp_path)


def test_realization_search_from_numpy():
    plant = keel.StateSpace([[-0.06, 0, -32.283], [0.04100302011710278, -3.1, 0], [0, 1, 0]],
                            [[27.387382607253347], [-47.24], [0]], [[0, 0, 1]])
    k = keel.ss(keel.TransferFunction([625, 2500, 2500], [1, 100, 2500, 0]))
    r = keel.realize(plant, k, solver="nlopt:lbfgs", starts=0)
    best = r.best
    assert best is not None and best.start in {s.start for s in r.runs}
    assert best.psi_total <= min(x.psi_start for x in r.runs if x.accepted) * (1 + 1e-12)
    assert best.psi_total >= r.bounds.psi_lower_bound
    found = keel.StateSpace(best.A, best.B, best.C, best.D)
    for s in (0.2j, -1 + 3j):
        assert found(s)[0, 0] == pytest.approx(k(s)[0, 0], rel=1e-8)
    assert keel.psi_total(plant, found) == pytest.approx(best.psi_total, rel=1e-8)


def test_realization_report_has_the_keys_of_keel_realize(cli):
    c = cli("realize", "uh60", "--objective", "psi", "--solver", "nlopt:lbfgs", "--starts", "0")
    plant, k = keel.load_case("uh60").plant, keel.load_case("uh60").controller
    r = keel.realize(plant, k, solver="nlopt:lbfgs", starts=0)
    assert set(r) == set(c) and set(r.best) == set(c["best"])
    assert r.best.psi_total == pytest.approx(c["best"]["psi_total"], rel=1e-9)


def test_realize_case_equals_keel_realize_file(cli):
    path = case("dc_motor_lead.json")
    assert_close(without(keel.realize_case(path), TIMING), without(cli("realize", path), TIMING),
                 rel=1e-12)


def test_bench_on_a_case_file_writes_the_report(tmp_path):
    r = keel.bench(case("dc_motor_lead.json"), out=tmp_path / "b")
    assert r.records and all(x.problem == "min-psi" for x in r.records)
    assert any(x.status == "converged" and x.accepted for x in r.records)
    assert (tmp_path / "b" / "report.md").read_text().startswith("# Benchmark report")


def test_long_calls_release_the_gil():
    # A search on the quadrotor LQG loop (controller order 6) in a thread: Python code keeps
    # running meanwhile, which it cannot while a call holds the GIL.
    c = keel.load_case("quadrotor")
    done, ticks = [], [0]

    def work():
        keel.realize(c.plant, c.controller, solver="nlopt:lbfgs", starts=4)
        done.append(True)

    t = threading.Thread(target=work)
    start = time.perf_counter()
    t.start()
    while not done:
        ticks[0] += 1
        time.sleep(0.001)
    t.join()
    elapsed = time.perf_counter() - start
    assert elapsed > 0.05, elapsed  # long enough to tell
    # With the GIL held through the call the main thread would tick only before and after it (a
    # few times); released, it ticks every millisecond or so (fewer on a loaded machine).
    assert ticks[0] >= 10, (ticks[0], elapsed)


def test_finite_precision_equals_keel_finite_precision(cli):
    path = case("example_lead_lag.json")
    assert_close(without(keel.finite_precision(path), TIMING),
                 without(cli("finite-precision", path), TIMING), rel=1e-12)


def test_lqr_tuning_starts_from_the_closed_form_lqr_and_improves_it():
    # The double integrator with Q = I, R = 1: K = [1, sqrt(3)] (P = [[sqrt 3, 1], [1, sqrt 3]]).
    plant = keel.StateSpace([[0, 1], [0, 0]], [[0], [1]], [[1, 0]])
    r = keel.tune_lqr(plant, [1, 1], [1], [1, 0], objective="psi", solvers=["nlopt:slsqp"])
    assert np.allclose(r.nominal.K, [[1, 3 ** 0.5]], rtol=1e-12, atol=0)
    assert r.best is not None
    assert r.best.design.psi_total <= r.nominal.psi_total * (1 + 1e-12)
    assert r.best.improvement >= 1 - 1e-12
    with pytest.raises(ValueError, match="nlopt:nope"):
        keel.tune_lqr(plant, [1, 1], [1], [1, 0], solvers=["nlopt:nope"])
    with pytest.raises(ValueError, match="^q: expected a 1-D array"):
        keel.tune_lqr(plant, [[1, 1]], [1], [1, 0])


@pytest.mark.parametrize("name", ["example_lead_lag.json", "discrete_mimo.json"])
def test_stability_analysis_equals_keel_nyquist(cli, name):
    assert_close(keel.stability_analysis(case(name)), cli("nyquist", case(name)), rel=1e-12)
