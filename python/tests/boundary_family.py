"""The boundary family of issue 37, generated independently of tests/boundary_family.hpp: loops
whose plant has a mode exactly on the stability boundary (z = 1, -1, +-j; s = 0, +-j), or 2^-40
inside or outside it, that no controller moves (uncontrollable or unobservable), mixed into the
plant by an integer unimodular similarity. Every entry is checked exact with fractions.Fraction,
so the true closed-loop spectrum is known. Run as a script it writes the case files:
    python3 boundary_family.py OUT_DIR [SEEDS]
"""
import json
import os
import random
import sys
from fractions import Fraction as F

T = F(1, 2 ** 40)
H = 2.0 ** -6

# name, discrete, boundary block J (rows), truly stable
MODES = [
    ("z1", True, [[F(1)]], False),
    ("zm1", True, [[F(-1)]], False),
    ("zpmj", True, [[F(0), F(-1)], [F(1), F(0)]], False),
    ("z1-in", True, [[1 - T]], True),
    ("z1-out", True, [[1 + T]], False),
    ("s0", False, [[F(0)]], False),
    ("spmj", False, [[F(0), F(1)], [F(-1), F(0)]], False),
    ("s0-in", False, [[-T]], True),
    ("s0-out", False, [[T]], False),
    ("spmj-in", False, [[-T, F(1)], [F(-1), -T]], True),
]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(len(b))) for j in range(len(b[0]))]
            for i in range(len(a))]


def identity(n):
    return [[F(int(i == j)) for j in range(n)] for i in range(n)]


def unit_triangular_inverse(m, lower):
    """Exact inverse of a unit triangular integer matrix by forward/back substitution."""
    n = len(m)
    inv = identity(n)
    order = range(n) if lower else range(n - 1, -1, -1)
    for col in range(n):
        x = [F(0)] * n
        for i in order:
            rng = range(i) if lower else range(i + 1, n)
            x[i] = inv[i][col] - sum(m[i][k] * x[k] for k in rng)
        for i in range(n):
            inv[i][col] = x[i]
    return inv


def exact_double(q):
    d = float(q)
    assert F(d) == q, f"{q} is not a double"
    return d


def loop(mode, hide, mimo, seed):
    name, discrete, J, stable = mode
    nb, ns, io = len(J), 2, 2 if mimo else 1
    n = nb + ns
    As = [[F(1, 2), F(1, 4)], [F(0), F(-1, 4)]] if discrete else [[F(-1), F(1, 2)], [F(0), F(-2)]]
    Bs = [[F(1, 4), F(0)], [F(1, 8), F(1, 2)]] if mimo else [[F(1, 4)], [F(1, 2)]]
    Cs = [[F(1, 2), F(0)], [F(1, 4), F(1, 2)]] if mimo else [[F(1, 2), F(1, 4)]]
    A = [[F(0)] * n for _ in range(n)]
    B = [[F(0)] * io for _ in range(n)]
    C = [[F(0)] * n for _ in range(io)]
    for i in range(nb):
        for j in range(nb):
            A[i][j] = J[i][j]
    for i in range(ns):
        for j in range(ns):
            A[nb + i][nb + j] = As[i][j]
        for j in range(io):
            B[nb + i][j] = Bs[i][j]
    for i in range(io):
        for j in range(ns):
            C[i][nb + j] = Cs[i][j]
    for i in range(nb):
        for j in range(ns):
            if hide == "uncontrollable":  # x_b autonomous, seen at the output
                A[nb + j][i] = F(1, 8)
            else:  # x_b never seen, driven by u and x_s
                A[i][nb + j] = F(1, 8)
    for i in range(nb):
        for j in range(io):
            if hide == "uncontrollable":
                C[j][i] = F(1, 2)
            else:
                B[i][j] = F(1, 4)
    rng = random.Random(7919 * seed + 31 * len(name) + (hide == "unobservable") + 2 * mimo)
    L, U = identity(n), identity(n)
    for i in range(n):
        for j in range(i):
            L[i][j] = F(rng.choice((-1, 0, 1)))
            U[j][i] = F(rng.choice((-1, 0, 1)))
    S = matmul(L, U)
    Si = matmul(unit_triangular_inverse(U, False), unit_triangular_inverse(L, True))
    assert matmul(S, Si) == identity(n)
    Ap, Bp, Cp = matmul(matmul(S, A), Si), matmul(S, B), matmul(C, Si)
    Ac = [[F(1, 4), F(1, 8)], [F(0), F(-1, 8)]] if discrete else [[F(-3), F(1, 2)], [F(0), F(-4)]]
    Bc = [[F(1, 4), F(0)], [F(0), F(1, 8)]] if mimo else [[F(1, 4)], [F(1, 8)]]
    Cc = [[F(1, 8), F(0)], [F(1, 16), F(1, 4)]] if mimo else [[F(1, 8), F(1, 4)]]
    Dc = [[F(1, 16), F(0)], [F(0), F(1, 16)]] if mimo else [[F(1, 16)]]
    d = lambda M: [[exact_double(v) for v in row] for row in M]  # noqa: E731
    label = f"{name}-{hide}-{'mimo' if mimo else 'siso'}-{seed}"
    plant = {"type": "state_space", "A": d(Ap), "B": d(Bp), "C": d(Cp)}
    controller = {"type": "state_space", "A": d(Ac), "B": d(Bc), "C": d(Cc), "D": d(Dc)}
    case = {"name": "pyboundary-" + label}
    if discrete:
        case["sample_time"] = H
        plant["sample_time"] = H
        controller["sample_time"] = H
    case.update({"plant": plant, "controller": controller,
                 "interconnection": {"feedback_sign": 1}})
    if not discrete:
        case["discretization"] = {"plant": "zoh", "controller": "tustin"}
    return {"label": label, "discrete": discrete, "stable": stable, "case": case}


def family(seeds=5):
    return [loop(m, hide, mimo, seed) for m in MODES for hide in ("uncontrollable", "unobservable")
            for mimo in (False, True) for seed in range(seeds)]


def write(out_dir, seeds=5):
    """Writes OUT_DIR/LABEL.json for every loop and OUT_DIR/truth.txt (label, d|c, stable|unstable)."""
    os.makedirs(out_dir, exist_ok=True)
    lines = []
    for b in family(seeds):
        with open(os.path.join(out_dir, b["label"] + ".json"), "w") as f:
            json.dump(b["case"], f, indent=1)
        lines.append(f"{b['label']} {'d' if b['discrete'] else 'c'} "
                     f"{'stable' if b['stable'] else 'unstable'}\n")
    with open(os.path.join(out_dir, "truth.txt"), "w") as f:
        f.writelines(lines)


if __name__ == "__main__":
    write(sys.argv[1], int(sys.argv[2]) if len(sys.argv) > 2 else 5)
