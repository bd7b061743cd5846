"""Cell lists and Verlet pair lists for the reference integrator (numba).

Pairs within R_i + R_j + skin are listed once (i the grain; i < j for two grains); wall–wall pairs are left
out (their motion is prescribed, their mutual force is never needed). The list is rebuilt when an atom has
moved more than skin/2 since the last build, which keeps every contact in the list.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

MAX_CELLS = 4_000_000


@njit(cache=True)
def build_pairs(x, radius, is_wall, skin):
    """Pairs (two int arrays) closer than R_i + R_j + skin, from a cell list over the atoms' extent."""
    n = x.shape[0]
    rmax = 0.0
    lo = np.empty(3)
    hi = np.empty(3)
    for d in range(3):
        lo[d] = np.inf
        hi[d] = -np.inf
    for i in range(n):
        if radius[i] > rmax:
            rmax = radius[i]
        for d in range(3):
            v = x[i, d]
            if v < lo[d]:
                lo[d] = v
            if v > hi[d]:
                hi[d] = v
    cell = 2.0 * rmax + skin
    nc = np.ones(3, dtype=np.int64)
    for d in range(3):
        nc[d] = max(1, math.floor((hi[d] - lo[d]) / cell) + 1)
    while nc[0] * nc[1] * nc[2] > max(200_000, 8 * n):
        cell *= 1.5
        for d in range(3):
            nc[d] = max(1, math.floor((hi[d] - lo[d]) / cell) + 1)
    ncell = nc[0] * nc[1] * nc[2]
    # counting sort of the atoms by cell: cell k holds order[start[k]:start[k + 1]]
    cell_of = np.empty(n, dtype=np.int64)
    cidx = np.empty((n, 3), dtype=np.int64)
    start = np.zeros(ncell + 1, dtype=np.int64)
    for i in range(n):
        for d in range(3):
            c = int((x[i, d] - lo[d]) / cell)
            if c >= nc[d]:
                c = nc[d] - 1
            cidx[i, d] = c
        k = (cidx[i, 0] * nc[1] + cidx[i, 1]) * nc[2] + cidx[i, 2]
        cell_of[i] = k
        start[k + 1] += 1
    for k in range(ncell):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        k = cell_of[i]
        order[fill[k]] = i
        fill[k] += 1
    cap = 8 * n + 16
    pi = np.empty(cap, dtype=np.int64)
    pj = np.empty(cap, dtype=np.int64)
    npair = 0
    # only grains look for partners: a wall particle's pairs are found from the grain's side
    for i in range(n):
        if is_wall[i]:
            continue
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        ri = radius[i] + skin
        for ox in range(-1, 2):
            cx = cidx[i, 0] + ox
            if cx < 0 or cx >= nc[0]:
                continue
            for oy in range(-1, 2):
                cy = cidx[i, 1] + oy
                if cy < 0 or cy >= nc[1]:
                    continue
                for oz in range(-1, 2):
                    cz = cidx[i, 2] + oz
                    if cz < 0 or cz >= nc[2]:
                        continue
                    k = (cx * nc[1] + cy) * nc[2] + cz
                    for m in range(start[k], start[k + 1]):
                        j = order[m]
                        if j == i or (j < i and not is_wall[j]):
                            continue
                        cut = ri + radius[j]
                        dx = x[j, 0] - xi0
                        dy = x[j, 1] - xi1
                        dz = x[j, 2] - xi2
                        if dx * dx + dy * dy + dz * dz < cut * cut:
                            if npair == cap:
                                cap *= 2
                                pi2 = np.empty(cap, dtype=np.int64)
                                pj2 = np.empty(cap, dtype=np.int64)
                                pi2[:npair] = pi[:npair]
                                pj2[:npair] = pj[:npair]
                                pi = pi2
                                pj = pj2
                            if is_wall[j] or i < j:
                                pi[npair] = i
                                pj[npair] = j
                            else:
                                pi[npair] = j
                                pj[npair] = i
                            npair += 1
    return pi[:npair].copy(), pj[:npair].copy()
