"""Shared fixtures of keel's Python tests: the keel command (KEEL_BINARY) whose JSON the module's
values are compared with, and the repository root (for the case files)."""
import json
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def keel_binary():
    path = os.environ.get("KEEL_BINARY")
    if not path:
        pytest.fail("KEEL_BINARY is not set (scripts/test.sh sets it to BUILD/cli/keel)")
    return path


@pytest.fixture
def cli(tmp_path):
    """cli(*args) runs `keel ARGS --json --out TMP` from the repository root and returns its JSON."""
    def run(*args):
        p = subprocess.run([keel_binary(), *args, "--json", "--out", str(tmp_path / "cli")],
                           cwd=ROOT, capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        return json.loads(p.stdout)
    return run


def case(name):
    """The path of problems/cases/NAME."""
    return os.path.join(ROOT, "problems", "cases", name)


def assert_close(a, b, rel=1e-12, path="$"):
    """Deep equality of two JSON-like values, numbers to `rel` (relative, absolute below 1e-300)."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (path, sorted(set(a) ^ set(b)))
        for k in a:
            assert_close(a[k], b[k], rel, path + "." + k)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), (path, len(a), len(b))
        for i, (x, y) in enumerate(zip(a, b)):
            assert_close(x, y, rel, "%s[%d]" % (path, i))
    elif isinstance(a, bool) or a is None or isinstance(a, str):
        assert a == b, (path, a, b)
    else:
        assert abs(a - b) <= rel * max(abs(a), abs(b), 1e-300), (path, a, b)
