"""A plain per-cell implementation of the paper's equations (2)-(5): the oracle.

Deliberately naive: Python loops over every cell and neighbour, one uniform draw per cell
that could change. It shares nothing with sim.fire but the kernel layout of q (direction d
is the neighbour at OFFSETS[d]).
"""

from __future__ import annotations

import numpy as np

NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


def ignition_probability(burning, fuel, q, delta, i, j):
    """P(x) of equation (4) for cell (i, j)."""
    rows, cols = burning.shape
    if fuel[i, j] == 0:
        return 0.0
    if burning[i, j]:
        return float(delta[i, j])
    prod = 1.0
    for d, (dr, dc) in enumerate(NEIGHBOURS):
        ni, nj = i + dr, j + dc
        if 0 <= ni < rows and 0 <= nj < cols and burning[ni, nj]:
            prod *= q[d, i, j]  # (1 - p(x, x') B(x'))
    return float(delta[i, j] * (1.0 - prod))


def reference_step(burning, fuel, ignited, q, alpha, rng, delta=None, beta=None):
    rows, cols = burning.shape
    delta = np.ones((rows, cols)) if delta is None else delta
    beta = np.zeros((rows, cols), dtype=int) if beta is None else beta
    new_b = np.zeros_like(burning)
    new_f = fuel.copy()
    new_i = ignited.copy()
    for i in range(rows):
        for j in range(cols):
            p = ignition_probability(burning, fuel, q, delta, i, j)
            new_b[i, j] = p > 0 and rng.random() < p
            used = alpha if burning[i, j] else 0
            new_f[i, j] = max(0, int(fuel[i, j]) - used - int(beta[i, j]))
            new_i[i, j] = ignited[i, j] or new_b[i, j]
    return new_b, new_f, new_i
