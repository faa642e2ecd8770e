#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_fragility (corpus/fragility/*.bin): small loops in the
target's byte layout (see fuzz_fragility.cpp). Run once by hand; the output is committed."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def enc(v):
    q = int(round(v * 4096))
    assert -32768 <= q <= 32767, v
    return struct.pack("<h", q)


def loop(np_, m, p, nc, discrete, plant, controller):
    """plant/controller: (A, B, C, D) as lists of rows; encoded column by column."""
    out = bytes([np_ - 1, m - 1, p - 1, nc, 1 if discrete else 0])
    for A, B, C, D in (plant, controller):
        for M in (A, B, C, D):
            rows = len(M)
            cols = len(M[0]) if rows else 0
            for j in range(cols):
                for i in range(rows):
                    out += enc(M[i][j])
    return out


SEEDS = {
    # first-order plant 1/(s + 1), static gain 0.5
    "static_siso": loop(1, 1, 1, 0, False, ([[-1]], [[1]], [[1]], [[0]]), ([], [], [], [[0.5]])),
    # double integrator with a lead controller (stable loop, nc = 1)
    "double_integrator_lead": loop(
        2, 1, 1, 1, False,
        ([[0, 1], [0, 0]], [[0], [1]], [[1, 0]], [[0]]),
        ([[-6]], [[1]], [[-7]], [[-3]])),
    # defective closed loop: plant Jordan block, zero controller gain
    "defective": loop(
        2, 1, 1, 1, False,
        ([[-1, 1], [0, -1]], [[0], [1]], [[1, 0]], [[0]]),
        ([[-2]], [[1]], [[0]], [[0]])),
    # pole on the boundary: integrator, no feedback
    "boundary_integrator": loop(1, 1, 1, 1, False, ([[0]], [[1]], [[1]], [[0]]),
                                ([[-1]], [[1]], [[0]], [[0]])),
    # unstable loop
    "unstable": loop(1, 1, 1, 1, False, ([[1]], [[1]], [[1]], [[0]]),
                     ([[-1]], [[1]], [[1]], [[0]])),
    # discrete 2x2 MIMO, h = 0.1, controller order 2
    "discrete_mimo": loop(
        2, 2, 2, 2, True,
        ([[0.9, 0.1], [0, 0.8]], [[0.1, 0], [0, 0.1]], [[1, 0], [0, 1]], [[0, 0], [0, 0]]),
        ([[0.5, 0], [0.1, 0.4]], [[0.2, 0], [0, 0.2]], [[-0.5, 0], [0, -0.5]],
         [[-0.1, 0], [0, -0.1]])),
    # discrete loop with a repeated (semisimple) closed-loop eigenvalue
    "discrete_repeated": loop(
        2, 1, 1, 1, True,
        ([[0.5, 0], [0, 0.5]], [[1], [1]], [[1, -1]], [[0]]),
        ([[0.5]], [[1]], [[0]], [[0]])),
    # third-order controller on a fourth-order plant
    "order_4_3": loop(
        4, 1, 1, 3, False,
        ([[-1, 1, 0, 0], [0, -2, 1, 0], [0, 0, -3, 1], [0, 0, 0, -4]], [[0], [0], [0], [1]],
         [[1, 0, 0, 0]], [[0]]),
        ([[-5, 1, 0], [0, -6, 1], [0, 0, -7]], [[0], [0], [1]], [[1, 1, 1]], [[0]])),
}

if __name__ == "__main__":
    d = os.path.join(HERE, "corpus", "fragility")
    os.makedirs(d, exist_ok=True)
    for name, data in SEEDS.items():
        with open(os.path.join(d, name + ".bin"), "wb") as f:
            f.write(data)
