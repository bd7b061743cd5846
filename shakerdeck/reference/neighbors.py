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
    while True:
        pi = np.empty(cap, dtype=np.int64)
        pj = np.empty(cap, dtype=np.int64)
        npair = _fill(x, radius, is_wall, skin, cidx, nc, start, order, pi, pj)
        if npair >= 0:
            return pi[:npair].copy(), pj[:npair].copy()
        cap *= 2


@njit(cache=True)
def _fill(x, radius, is_wall, skin, cidx, nc, start, order, pi, pj):
    """Write the pairs into pi, pj; returns their number, or -1 if the arrays are too short."""
    n = x.shape[0]
    cap = pi.shape[0]
    # atom data in cell order, so that the candidates of a cell are contiguous in memory
    sx = np.empty(n)
    sy = np.empty(n)
    sz = np.empty(n)
    sr = np.empty(n)
    sw = np.empty(n, dtype=np.bool_)
    for m in range(n):
        j = order[m]
        sx[m] = x[j, 0]
        sy[m] = x[j, 1]
        sz[m] = x[j, 2]
        sr[m] = radius[j]
        sw[m] = is_wall[j]
    npair = 0
    # only grains look for partners: a wall particle's pairs are found from the grain's side
    for i in range(n):
        if is_wall[i]:
            continue
        xi0 = x[i, 0]
        xi1 = x[i, 1]
        xi2 = x[i, 2]
        ri = radius[i] + skin
        zlo = -1 if nc[2] > 1 else 0
        zhi = 2 if nc[2] > 1 else 1
        for ox in range(-1, 2):
            cx = cidx[i, 0] + ox
            if cx < 0 or cx >= nc[0]:
                continue
            for oy in range(-1, 2):
                cy = cidx[i, 1] + oy
                if cy < 0 or cy >= nc[1]:
                    continue
                for oz in range(zlo, zhi):
                    cz = cidx[i, 2] + oz
                    if cz < 0 or cz >= nc[2]:
                        continue
                    k = (cx * nc[1] + cy) * nc[2] + cz
                    for m in range(start[k], start[k + 1]):
                        cut = ri + sr[m]
                        dx = sx[m] - xi0
                        dy = sy[m] - xi1
                        dz = sz[m] - xi2
                        if dx * dx + dy * dy + dz * dz < cut * cut:
                            j = order[m]
                            if j == i or (j < i and not sw[m]):
                                continue
                            if npair == cap:
                                return -1
                            pi[npair] = i
                            pj[npair] = j
                            npair += 1
    return npair


@njit(cache=True)
def build_pairs_z(x, radius, is_wall, skin, period):
    """Pairs as :func:`build_pairs` with z periodic of ``period`` (cm; 0: not periodic), and each pair's z shift.

    Returns ``(pi, pj, pz)``: the contact of a listed pair is between atom i and atom j moved by ``pz[k]`` (cm)
    along z, an image of j (0 without periodicity). Positions may be unwrapped (any z): each atom is wrapped
    into [0, period) for the search, atoms within the largest cut-off 2 r_max + skin of either face get an
    image beyond the other, and the shift is expressed for the unwrapped positions, so it stays valid while
    the atoms move between builds. A pair of grains is listed once (i < j, through whichever image touches);
    an atom and its own image are never a pair (the period is larger than any cut-off: checked).
    """
    n = x.shape[0]
    if period <= 0.0:
        pi, pj = build_pairs(x, radius, is_wall, skin)
        return pi, pj, np.zeros(pi.shape[0])
    rmax = 0.0
    for i in range(n):
        if radius[i] > rmax:
            rmax = radius[i]
    margin = 2.0 * rmax + skin
    if period <= margin:
        raise ValueError("the z period must exceed the largest cut-off 2 r_max + skin")
    k_img = np.empty(n)
    zw = np.empty(n)
    nghost = 0
    for i in range(n):
        k_img[i] = math.floor(x[i, 2] / period)
        zw[i] = x[i, 2] - k_img[i] * period
        if zw[i] < margin:
            nghost += 1
        if zw[i] > period - margin:
            nghost += 1
    m = n + nghost
    xa = np.empty((m, 3))
    ra = np.empty(m)
    wa = np.empty(m, dtype=np.bool_)
    orig = np.empty(m, dtype=np.int64)
    img = np.zeros(m)
    for i in range(n):
        xa[i, 0] = x[i, 0]
        xa[i, 1] = x[i, 1]
        xa[i, 2] = zw[i]
        ra[i] = radius[i]
        wa[i] = is_wall[i]
        orig[i] = i
    g = n
    for i in range(n):
        for s in (1.0, -1.0):
            if (s > 0.0 and zw[i] < margin) or (s < 0.0 and zw[i] > period - margin):
                xa[g, 0] = x[i, 0]
                xa[g, 1] = x[i, 1]
                xa[g, 2] = zw[i] + s * period
                ra[g] = radius[i]
                wa[g] = True  # images never search for partners: the grains of the box do
                orig[g] = i
                img[g] = s
                g += 1
    qi, qj = build_pairs(xa, ra, wa, skin)
    keep = 0
    pi = np.empty(qi.shape[0], dtype=np.int64)
    pj = np.empty(qi.shape[0], dtype=np.int64)
    pz = np.empty(qi.shape[0])
    for k in range(qi.shape[0]):
        i = qi[k]
        jj = qj[k]
        j = orig[jj]
        # an image: drop an atom's own, and keep a grain pair from its lower index only
        if jj >= n and (j == i or (not is_wall[j] and j < i)):
            continue
        pi[keep] = i
        pj[keep] = j
        pz[keep] = (img[jj] - k_img[j] + k_img[i]) * period
        keep += 1
    return pi[:keep].copy(), pj[:keep].copy(), pz[:keep].copy()
