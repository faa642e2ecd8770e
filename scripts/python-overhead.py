#!/usr/bin/python3
"""The cost of calling keel from Python, measured side by side in one process: one psi_total call
and one whole realization search of the UH-60 loop, timed from Python (timeit) and in C++ (the
same calls in a C++ loop inside the module). Prints medians and the ratios.

Usage: PYTHONPATH=BUILD/python /usr/bin/python3 scripts/python-overhead.py [--repeats 15]
"""
import argparse
import statistics
import timeit

import numpy as np

import keel

p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
p.add_argument("--repeats", type=int, default=15)
a = p.parse_args()

plant = keel.StateSpace(np.array([[-0.06, 0, -32.283], [0.04100302011710278, -3.1, 0], [0, 1, 0]]),
                        np.array([[27.387382607253347], [-47.24], [0]]), np.array([[0.0, 0, 1]]))
k = keel.ss(keel.TransferFunction([625, 2500, 2500], [1, 100, 2500, 0]))
loop = keel.closed_loop(plant, k)

calls = 2000
py_psi, cc_psi = [], []
for _ in range(a.repeats):  # interleaved, so that both see the same machine load
    py_psi.append(timeit.timeit(lambda: keel.psi_total(loop), number=calls) / calls)
    cc_psi.append(keel._keel._time_psi_total(loop, calls, 1))
py_psi, cc_psi = statistics.median(py_psi), statistics.median(cc_psi)
print("psi_total, UH-60 loop: Python %.3f us, C++ %.3f us per call; overhead %.3f us (x%.2f)"
      % (py_psi * 1e6, cc_psi * 1e6, (py_psi - cc_psi) * 1e6, py_psi / cc_psi))

py_re, cc_re = [], []
for _ in range(a.repeats):
    py_re.append(timeit.timeit(lambda: keel.realize(plant, k, solver="nlopt:lbfgs", starts=2),
                               number=1))
    cc_re.append(keel._keel._time_realize(plant, k, "nlopt:lbfgs", 2, 1))
py_re, cc_re = statistics.median(py_re), statistics.median(cc_re)
print("realization search (min Psi, nlopt:lbfgs, 6 starts): Python %.3f ms, C++ %.3f ms; "
      "ratio %.3f" % (py_re * 1e3, cc_re * 1e3, py_re / cc_re))
