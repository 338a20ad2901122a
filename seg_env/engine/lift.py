"""The lift of a tapping cycle: every lift made even (a vertical translation), then the bed
raised from the top down."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from seg_env.codes import REST, VOID
from seg_env.engine.jit import KERNEL
from seg_env.engine.rng import rand_unit


@njit(**KERNEL)
def even_lift(lift, rng, out):
    """Write into ``out`` the lift of each column rounded to an even number of rows:
    ``2 * floor(lift / 2 + u)``, with one uniform ``u`` drawn for all columns, and only when
    some lift is odd (an even lift is kept as it is). The mean over ``u`` is the lift itself,
    every column of one cycle rounds the same way (so differences between columns are kept
    within a row), and every lift is a vertical translation of the lattice."""
    odd = False
    for j in range(lift.shape[0]):
        out[j] = lift[j]
        if lift[j] % 2 != 0:
            odd = True
    if odd:
        u = rand_unit(rng)
        for j in range(lift.shape[0]):
            out[j] = 2 * int(math.floor(lift[j] / 2.0 + u))
    return odd


@njit(**KERNEL)
def lift_bed(owner, centre, kind, vdir, speed, cells, ncells, extent, lift, order):
    """Lift every particle by ``lift[centre column - 1]`` rows (even numbers), from the top
    of the bed down.

    Particles are taken by their lowest row, highest first (ties by id), so anything resting
    on a particle has moved before it. Each lift is a vertical translation (same column), cut
    back by two rows at a time to the largest that lands on free cells inside the grid. Lifted
    particles are left at rest, speed 0: each falls as soon as nothing supports it. Returns
    ``(n_lifted, rows_lost)``.
    """
    height = owner.shape[0]
    n = centre.shape[0]
    # counting sort of the placed particles by lowest row, descending
    counts = np.zeros(height + 1, np.int64)
    for p in range(n):
        r = centre[p, 0]
        if r >= 0:
            counts[r + extent[kind[p], r & 1, 0]] += 1
    start = np.zeros(height + 1, np.int64)
    total = 0
    for row in range(height, -1, -1):
        start[row] = total
        total += counts[row]
    for p in range(n):
        r = centre[p, 0]
        if r >= 0:
            b = r + extent[kind[p], r & 1, 0]
            order[start[b]] = p
            start[b] += 1
    n_lifted = 0
    rows_lost = 0
    for i in range(total):
        p = order[i]
        r = centre[p, 0]
        c = centre[p, 1]
        t = kind[p]
        par = r & 1
        want = lift[c - 1]
        got = 0
        for rows in range(want, 0, -2):
            nr = r + rows  # an even lift keeps the row parity and the column
            if nr + extent[t, par, 1] >= height:
                continue
            ok = True
            for k in range(ncells[t]):
                o = owner[nr + cells[t, par, k, 0], c + cells[t, par, k, 1]]
                if o != VOID and o != p:
                    ok = False
                    break
            if ok:
                for k in range(ncells[t]):
                    owner[r + cells[t, par, k, 0], c + cells[t, par, k, 1]] = VOID
                for k in range(ncells[t]):
                    owner[nr + cells[t, par, k, 0], c + cells[t, par, k, 1]] = p
                centre[p, 0] = nr
                vdir[p] = REST  # held: it falls once unsupported
                speed[p] = 0
                got = rows
                break
        if got > 0:
            n_lifted += 1
        rows_lost += want - got
    return n_lifted, rows_lost
