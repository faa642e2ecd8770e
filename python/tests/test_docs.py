"""The example of docs/python.md runs as written and writes its plot."""
import os
import re
import subprocess
import sys

from conftest import ROOT


def test_the_python_md_example_runs_and_writes_its_plot(tmp_path):
    with open(os.path.join(ROOT, "docs", "python.md")) as f:
        blocks = re.findall(r"```python\n(.*?)```", f.read(), re.S)
    assert len(blocks) == 1
    script = tmp_path / "example.py"
    script.write_text(blocks[0])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(sys.path)
    p = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True,
                       env=env)
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0].split() == ["realization", "Psi_total", "r_R"]
    assert any(line.startswith("min-Psi search at h = 0.01 s: Psi_total") for line in lines)
    png = (tmp_path / "poles.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10000
    # Rounding moves the transfer-function form's poles more than the min-Psi realization's.
    shift = {m.group(1): float(m.group(2)) for m in
             (re.match(r"(transfer function|min-Psi)\s+rounded.*pole shift (\S+),", x)
              for x in lines) if m}
    assert shift["transfer function"] > 10 * shift["min-Psi"], shift
