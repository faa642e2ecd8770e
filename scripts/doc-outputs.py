#!/usr/bin/python3
"""Regenerates (or checks) the "real output" blocks of keel's docs from the real commands.

A block is a fenced code block right after a marker line

    <!-- output: keel analyze problems/cases/dc_motor_lead.json -->

whose first line is "$ COMMAND" and whose rest is what COMMAND prints (stdout and stderr, as a
terminal shows them). The command runs from the repository root with `keel` replaced by the
binary given and `--out` pointed at a temporary folder, whose path is printed as `out/`.

Usage: scripts/doc-outputs.py --keel BUILD/cli/keel [--check] FILE.md...
Without --check the blocks are rewritten in place; with --check nothing is written and the exit
status is 1 when a block differs from what its command prints now (tests/CMakeLists.txt runs it
as the test docs.outputs).
"""
import argparse
import os
import re
import shlex
import subprocess
import sys
import tempfile

MARKER = re.compile(r"^<!-- output: (.+) -->$")
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run(keel, command):
    words = shlex.split(command)
    if not words or words[0] != "keel":
        raise SystemExit(f"doc-outputs: marker command must start with keel: {command}")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out")
        p = subprocess.run([keel] + words[1:] + ["--out", out], cwd=ROOT,
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        text = p.stdout.replace(out + "/", "out/")
    return [f"$ {command}"] + text.rstrip("\n").split("\n")


def process(path, keel, check):
    with open(path) as f:
        lines = f.read().split("\n")
    out, drifted, blocks, i = [], [], 0, 0
    while i < len(lines):
        out.append(lines[i])
        m = MARKER.match(lines[i])
        i += 1
        if not m:
            continue
        if i >= len(lines) or lines[i] != "```":
            raise SystemExit(f"{path}:{i}: an output marker must be followed by a ``` block")
        end = lines.index("```", i + 1)
        old = lines[i + 1:end]
        new = run(keel, m.group(1))
        blocks += 1
        if new != old:
            drifted.append(f"{path}:{i + 1}: `{m.group(1)}` prints something else now")
        out += ["```"] + new + ["```"]
        i = end + 1
    if not check and drifted:
        with open(path, "w") as f:
            f.write("\n".join(out))
    return blocks, drifted


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--keel", required=True, help="the keel binary")
    ap.add_argument("--check", action="store_true", help="report drift, write nothing")
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    keel = os.path.abspath(a.keel)
    total, drifted = 0, []
    for f in a.files:
        n, d = process(os.path.join(ROOT, f) if not os.path.isabs(f) else f, keel, a.check)
        total += n
        drifted += d
    for d in drifted:
        print(d)
    if a.check:
        print(f"doc outputs: {total} blocks, {len(drifted)} drifted"
              + ("; regenerate with scripts/doc-outputs.py --keel BUILD/cli/keel FILES" if drifted else ""))
        return 1 if drifted else 0
    print(f"doc outputs: {total} blocks, {len(drifted)} rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
