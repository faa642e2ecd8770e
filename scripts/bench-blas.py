#!/usr/bin/python3
"""keel's kernels on each BLAS/LAPACK installed here, side by side in one run: the reference BLAS,
ATLAS and OpenBLAS (one thread, and one per core). keel links BLAS and LAPACK by their generic
names (cmake/blas.cmake), so one binary runs on each of them: the benchmark binary is started once
per library and repetition, with LD_LIBRARY_PATH naming the library's folder, and the libraries take
turns in every round so that all of them see the same machine load. Medians over the rounds and
the ratio to the reference BLAS, as a Markdown table (stdout and OUT/report.md) and OUT/blas.csv.

Usage: scripts/bench-blas.py [--build BUILD] [--out out/bench-blas] [--rounds 3]
                             [--filter REGEX]   (Google Benchmark names of keel_bench_reference)
The default filter takes keel's CARE at n = 200 and 1000, SLICOT's SB02OD at n = 1000 and the
complex stability radius of the 200-state chain loop; CARE n = 1000 takes 1-5 min per run.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import tempfile

LIB = "/usr/lib/x86_64-linux-gnu"
p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
p.add_argument("--build", default="build")
p.add_argument("--out", default="out/bench-blas")
p.add_argument("--rounds", type=int, default=3)
p.add_argument("--filter", default="^BM_Care/(200|1000)/0/|^BM_Care/1000/1/|^BM_ComplexRadius/0/200/")
a = p.parse_args()
if a.rounds < 1:
    sys.exit("bench-blas: --rounds: %d, expected >= 1" % a.rounds)
binary = os.path.join(a.build, "benchmarks", "keel_bench_reference")
if not os.access(binary, os.X_OK):
    sys.exit("bench-blas: %s: not built (keel_bench_reference needs SLICOT and Google Benchmark)"
             % binary)

cores = os.cpu_count() or 1
libraries = [("reference BLAS", [LIB + "/blas", LIB + "/lapack"], None),
             ("ATLAS", [LIB + "/atlas"], None),
             ("OpenBLAS, 1 thread", [LIB + "/openblas-pthread"], 1)]
if cores > 1:
    libraries.append(("OpenBLAS, %d threads" % cores, [LIB + "/openblas-pthread"], cores))
for required in ("reference BLAS", "OpenBLAS, 1 thread"):
    if not any(os.path.isdir(l[1][0]) for l in libraries if l[0] == required):
        sys.exit("bench-blas: %s: not installed (scripts/install-deps.sh installs it)" % required)
libraries = [l for l in libraries if all(os.path.isdir(d) for d in l[1])]

times = {}  # (benchmark, library) -> [seconds]
labels = {}
order = []
for r in range(a.rounds):
    for name, dirs, threads in libraries:
        env = dict(os.environ, LD_LIBRARY_PATH=":".join(dirs))
        env.pop("OPENBLAS_NUM_THREADS", None)
        if threads is not None:
            env["OPENBLAS_NUM_THREADS"] = str(threads)
        with tempfile.NamedTemporaryFile(suffix=".json") as f:
            run = subprocess.run([binary, "--benchmark_filter=" + a.filter,
                                  "--benchmark_out=" + f.name, "--benchmark_out_format=json"],
                                 env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                 text=True)
            if run.returncode != 0:
                sys.exit("bench-blas: %s on %s failed:\n%s" % (binary, name, run.stderr))
            data = json.load(open(f.name))
        for b in data["benchmarks"]:
            key = b["run_name"]
            if key not in order:
                order.append(key)
            labels[key] = b.get("label", "")
            scale = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b["time_unit"]]
            times.setdefault((key, name), []).append(b["real_time"] * scale)
        print("bench-blas: round %d/%d, %s done" % (r + 1, a.rounds, name), file=sys.stderr)

os.makedirs(a.out, exist_ok=True)
names = [l[0] for l in libraries]
rows = []
md = ["| benchmark | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
for key in order:
    ref = statistics.median(times[(key, names[0])])
    cells = []
    for n in names:
        t = statistics.median(times[(key, n)])
        rows.append([key, labels[key], n, len(times[(key, n)]), t, t / ref])
        cells.append("%.3g s (%.2fx)" % (t, t / ref))
    md.append("| %s %s | %s |" % (key, labels[key], " | ".join(cells)))
text = ("Median of %d rounds, each library in turn within a round; in parentheses the ratio to the "
        "reference BLAS (below 1: faster).\n\n" % a.rounds) + "\n".join(md) + "\n"
open(os.path.join(a.out, "report.md"), "w").write("# keel on each BLAS\n\n" + text)
with open(os.path.join(a.out, "blas.csv"), "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["benchmark", "label", "blas", "runs", "median_s", "ratio_to_reference"])
    w.writerows(rows)
print(text)
