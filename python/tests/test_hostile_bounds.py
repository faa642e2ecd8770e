"""Bounded work through the Python module (issue 37): the caps of the library (simulation length,
random starts, the sparse-plant cap) apply to keel.* as to the keel command. Each call runs in a
child interpreter under a 500 MB address-space limit and a 10 s timeout (60 s and no memory limit
under the sanitizers, KEEL_TEST_INSTRUMENTED=1), and must raise ValueError with the one-line
message of the CLI, naming the input, before any work."""
import os
import resource
import subprocess
import sys
import textwrap

import pytest

from conftest import ROOT

INSTRUMENTED = os.environ.get("KEEL_TEST_INSTRUMENTED") == "1"


def _limits():
    if not INSTRUMENTED:
        resource.setrlimit(resource.RLIMIT_AS, (500 * 2**20, 500 * 2**20))


def run_capped(code, env=None):
    """Runs `code` (after `import json, keel`) in a child interpreter under the caps; returns its
    stdout, stderr and exit status."""
    p = subprocess.run(
        [sys.executable, "-c", "import json\nimport keel\n" + code],
        cwd=ROOT, capture_output=True, text=True, timeout=60 if INSTRUMENTED else 10,
        preexec_fn=_limits, env={**os.environ, **(env or {})})
    return p.stdout, p.stderr, p.returncode


def refused(call, pattern, env=None):
    """`call` raises ValueError whose message contains `pattern` (nothing else is printed)."""
    body = textwrap.indent(textwrap.dedent(call).strip(), "    ")
    out, err, rc = run_capped(
        "try:\n" + body + "\nexcept ValueError as e:\n    print('ValueError:', e)\n"
        "else:\n    print('no error')\n", env)
    assert rc == 0, err
    assert out.startswith("ValueError: "), out + err
    assert pattern in out, out
    assert out.count("\n") == 1, out  # one line


FAST_DISCRETE = (
    '{"name": "fast", "sample_time": 1e-6, "plant": {"type": "state_space", "sample_time": 1e-6, '
    '"A": [[0.999999]], "B": [[1]], "C": [[1e-6]]}, "controller": {"type": "state_space", '
    '"sample_time": 1e-6, "A": [[1]], "B": [[1]], "C": [[1e-6]], "D": [[1]]}, '
    '"interconnection": {"feedback_sign": -1}}')


@pytest.mark.parametrize("case, h, samples", [
    ("'uh60'", "1e-9", "600000000001 samples"),
    ("'uh60'", "1e-6", "600000001 samples"),
    ("'quadrotor'", "1e-8", "60000000001 samples"),
    ("json.loads('" + FAST_DISCRETE + "')", "None", "600000001 samples"),
])
def test_stability_analysis_simulation_length(case, h, samples):
    # 600 s of simulation at h: t_end / h steps, above the 5 10^5 bound (keel nyquist --h 1e-9
    # had no result after 60 s).
    refused(f"keel.stability_analysis({case}, h={h})",
            "--t-end: the simulation of 600 s at h = ")
    refused(f"keel.stability_analysis({case}, h={h})", samples)


@pytest.mark.parametrize("starts", [10**7, 100001, -1])
def test_realize_starts(starts):
    # keel.realize(starts=10**7) reached 2.8 GB in 120 s.
    refused(f"""
        p = keel.load_case('uh60')
        keel.realize(p.plant, p.controller, starts={starts})""",
            f"starts: {starts}, expected 0 to 100000")


def test_tune_lqr_starts():
    refused("""
        p = keel.load_case('uh60').plant
        keel.tune_lqr(p, [1, 1, 1], [1], [0.1, 0, 0], starts=10**7)""",
            "starts: 10000000, expected 0 to 100000")


@pytest.mark.parametrize("function", ["analyze", "realize_case"])
def test_sparse_cap(function):
    # The cap of keel analyze FILE / keel realize FILE, raised or lowered by
    # KEEL_MAX_SPARSE_STATES: here below the 1000-state chain of problems/cases.
    refused(f"keel.{function}('problems/cases/chain-1000.json')",
            "plant.states: 1000 states, above the cap of 999 states of a sparse plant",
            env={"KEEL_MAX_SPARSE_STATES": "999"})
    refused(f"keel.{function}('problems/cases/chain-1000.json')",
            "KEEL_MAX_SPARSE_STATES: 'many', expected a whole number of states >= 1",
            env={"KEEL_MAX_SPARSE_STATES": "many"})


def test_stability_analysis_within_bound_finishes():
    # Within the bound the same call finishes: uh60 sampled at 2e-3 s, 3e5 steps per simulation.
    out, err, rc = run_capped(
        "a = keel.stability_analysis('uh60', h=2e-3)\n"
        "print(len(a['loops']), a['loops'][1]['loop'], a['loops'][1]['sample_time'])\n")
    assert rc == 0, err
    assert out.split() == ["2", "discrete", "0.002"]
