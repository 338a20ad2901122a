"""The pour that makes a bed: particles dropped from the top, then the fall."""

from __future__ import annotations

import numpy as np
from numba import njit

from seg_env.codes import FALL, VOID
from seg_env.engine.cycle import substep_any
from seg_env.engine.rng import rand_below


@njit(cache=True)
def pour(queue, rate, top_row, inner_width, source, max_substeps, lat, tab, prm, scr):
    """Drop the particles of ``queue`` (ids, in order) from the top until all rest.

    Each sub-step up to ``rate`` particles are placed, in queue order, with their top cell on
    ``top_row`` or the row under it (at random: falls keep the row parity, and the lattice's
    mirror image swaps it) with its centre at a random column (uniform over the columns of
    the source ``source = (first, last)``, inner and 0-based, at which the disk fits between
    the walls); a draw
    that lands on an occupied cell is lost and the particle waits for the next sub-step.
    Returns ``(substeps, placed)``.
    """
    owner, counters, centre, kind, vdir, speed, rng = lat
    cells, ncells, lead, nlead, trail, ntrail, extent, mass, contact, ncontact, side = tab
    awake = scr[3]
    placed = 0
    n = 0
    awake[:] = 1
    heads = np.full((2, owner.shape[0]), -1, np.int32)
    tails = np.full((2, owner.shape[0]), -1, np.int32)
    woken = np.empty(6 * trail.shape[3], np.int32)
    while n < max_substeps:
        for _ in range(rate):
            if placed >= queue.shape[0]:
                break
            p = queue[placed]
            t = kind[p]
            start = top_row - rand_below(rng, 2)  # either row parity: the lattice's two
            r = start - extent[t, start & 1, 1]  # mirror images are poured alike
            par = r & 1
            lo = max(1 - extent[t, par, 2], source[0] + 1)
            hi = max(min(inner_width - extent[t, par, 3], source[1] + 1), lo)
            c = lo + rand_below(rng, hi - lo + 1)
            ok = True
            for k in range(ncells[t]):
                if owner[r + cells[t, par, k, 0], c + cells[t, par, k, 1]] != VOID:
                    ok = False
                    break
            if not ok:
                break
            for k in range(ncells[t]):
                owner[r + cells[t, par, k, 0], c + cells[t, par, k, 1]] = p
            centre[p, 0] = r
            centre[p, 1] = c
            vdir[p] = FALL
            speed[p] = 0
            awake[p] = 1
            placed += 1
        counters[1] += 1
        n_active, _ = substep_any(lat, tab, prm, scr, counters[1], heads, tails, woken)
        n += 1
        if placed >= queue.shape[0] and n_active == 0:
            break
    counters[2] += n
    return n, placed
