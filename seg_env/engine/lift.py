"""The lift of a tapping cycle: every lift made even (a vertical translation), then the bed
raised as a whole, from the top down in passes."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from seg_env.codes import REST, VOID
from seg_env.engine.jit import KERNEL, LEAF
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


TARGET_FREE = 0  # every target cell empty or the particle's own
TARGET_WAIT = 1  # held only by particles not yet lifted
TARGET_HELD = 2  # held by a wall, the lid or a particle already lifted, or beyond the grid


@njit(**LEAF)
def target_state(owner, pending, cells, ncells, extent, p, t, par, r, c, rows):
    """Whether particle ``p``'s cells ``rows`` higher are free, wait for particles still to
    be lifted, or are held for good (``TARGET_*``)."""
    if r + rows + extent[t, par, 1] >= owner.shape[0]:
        return TARGET_HELD
    state = TARGET_FREE
    for k in range(ncells[t]):
        o = owner[r + rows + cells[t, par, k, 0], c + cells[t, par, k, 1]]
        if o != VOID and o != p:
            if o < 0 or not pending[o]:
                return TARGET_HELD
            state = TARGET_WAIT
    return state


@njit(**LEAF)
def target_single(owner, pending, p, r, c, rows, top):
    """:func:`target_state` of a single-cell particle (its one cell is its centre; ``top``:
    its highest row after the lift). Two arrays, not five: each array handed to a helper
    costs the call a dozen words."""
    if top >= owner.shape[0]:
        return TARGET_HELD
    o = owner[r + rows, c]
    if o == VOID or o == p:
        return TARGET_FREE
    if o < 0 or not pending[o]:
        return TARGET_HELD
    return TARGET_WAIT


@njit(**LEAF)
def lift_to(owner, centre, vdir, speed, cells, ncells, p, t, par, r, c, rows):
    """Move particle ``p`` (kind ``t``, centre ``(r, c)``, row parity ``par``) up ``rows``."""
    for k in range(ncells[t]):
        owner[r + cells[t, par, k, 0], c + cells[t, par, k, 1]] = VOID
    for k in range(ncells[t]):
        owner[r + rows + cells[t, par, k, 0], c + cells[t, par, k, 1]] = p
    centre[p, 0] = r + rows
    vdir[p] = REST  # held: it falls once unsupported
    speed[p] = 0


@njit(**KERNEL)
def lift_bed(owner, centre, kind, vdir, speed, cells, ncells, extent, lift, order):
    """Lift every particle by ``lift[centre column - 1]`` rows (even numbers): the bed moved
    up as a whole, each particle a vertical translation (same column).

    Particles are taken by their lowest row, highest first (ties by id), in passes. A particle
    whose full lift lands on free cells moves; one whose target holds a particle not yet lifted
    waits for the next pass, since that one will move out of the way; one blocked by a particle
    already lifted (lifted less, or cut back), or by the lid, is cut back by two rows at a time
    to the largest lift that lands on free cells. A pass that moves nothing ends the waiting:
    what still waits is cut back in the same order. Under a uniform lift with headroom every
    particle moves by the same vector and nothing is cut back. Lifted particles are left at
    rest, speed 0: each falls as soon as nothing supports it. Returns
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
    pending = np.zeros(n, np.bool_)
    for i in range(total):
        pending[order[i]] = True
    n_lifted = 0
    rows_lost = 0
    n_pending = total
    waiting_ends = False
    while n_pending > 0:
        progress = False
        for i in range(total):
            p = order[i]
            if not pending[p]:
                continue
            r = centre[p, 0]
            c = centre[p, 1]
            t = kind[p]
            par = r & 1
            want = lift[c - 1]
            single = ncells[t] == 1  # its one cell: checked by target_single, moved here
            high = r + extent[t, par, 1]
            # the full lift first, then cut back two rows at a time to the largest that lands
            # on free cells; at the full lift a particle still to be lifted in the way makes
            # this one wait for the next pass (once the waiting ends, it counts as taken)
            got = 0
            waits = False
            rows = want
            while rows > 0:
                if single:
                    state = target_single(owner, pending, p, r, c, rows, high + rows)
                else:
                    state = target_state(owner, pending, cells, ncells, extent, p, t, par, r,
                                         c, rows)  # fmt: skip
                if state == TARGET_FREE:
                    got = rows
                    break
                if state == TARGET_WAIT and rows == want and not waiting_ends:
                    waits = True  # the particles in the way will still move
                    break
                rows -= 2
            if waits:
                continue
            if got > 0 and single:
                owner[r, c] = VOID
                owner[r + got, c] = p
                centre[p, 0] = r + got
                vdir[p] = REST  # held: it falls once unsupported
                speed[p] = 0
            elif got > 0:
                lift_to(owner, centre, vdir, speed, cells, ncells, p, t, par, r, c, got)
            pending[p] = False
            n_pending -= 1
            progress = True
            if got > 0:
                n_lifted += 1
            rows_lost += want - got
        if not progress:
            waiting_ends = True
    return n_lifted, rows_lost
