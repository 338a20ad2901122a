"""The tapping cycle: the lift, then sub-steps of the fall until the bed rests."""

from __future__ import annotations

import numpy as np
from numba import njit

from seg_env.codes import FALL_LOWEST_FIRST, FALL_RIGID, FALL_UNZIP
from seg_env.engine.fall import substep, substep_rigid
from seg_env.engine.jit import KERNEL, LEAF
from seg_env.engine.lift import even_lift, lift_bed


@njit(inline="always", **KERNEL)
def substep_any(lat, tab, prm, scr, now, heads, tails, woken):
    """One sub-step of the update that ``prm``'s fall mode names (both rigid orders share
    :func:`substep_rigid`, and so does ``unzip``; both synchronous ones :func:`substep`)."""
    if prm[3] == FALL_RIGID or prm[3] == FALL_LOWEST_FIRST or prm[3] == FALL_UNZIP:
        return substep_rigid(*lat, *tab, *prm, *scr, now, heads, tails, woken)
    return substep(*lat, *tab, *prm, *scr, now)


@njit(**KERNEL)
def settle(quiet_substeps, max_substeps, lat, tab, prm, scr):
    """Sub-steps until no particle is active (at rest: absorbing), ``quiet_substeps`` sub-steps
    in a row move nothing, or ``max_substeps`` is reached; returns
    ``(substeps, moves, at_rest)``."""
    heads, tails, woken = queues(lat[0], tab)
    return settle_in(quiet_substeps, max_substeps, lat, tab, prm, scr, heads, tails, woken)


@njit(**KERNEL)
def queues(owner, tab):
    """The rigid fall's scratch: its queues by lowest row (``heads``, ``tails``: (2, H), -1)
    and the particles one move wakes (``woken``)."""
    heads = np.full((2, owner.shape[0]), -1, np.int32)
    tails = np.full((2, owner.shape[0]), -1, np.int32)
    woken = np.empty(6 * tab[4].shape[3], np.int32)
    return heads, tails, woken


@njit(**LEAF)
def settle_in(quiet_substeps, max_substeps, lat, tab, prm, scr, heads, tails, woken):
    """:func:`settle` with its scratch given: compiled without reference counting, which a
    kernel that allocates pays on every array of every sub-step's call."""
    counters = lat[1]
    awake = scr[3]
    quiet = 0
    moves = 0
    n = 0
    at_rest = False
    for p in range(awake.shape[0]):  # the lift (or a new state) may have changed any support
        awake[p] = 1
    while n < max_substeps:
        counters[1] += 1
        n_active, n_moved = substep_any(lat, tab, prm, scr, counters[1], heads, tails, woken)
        n += 1
        moves += n_moved
        if n_active == 0:
            at_rest = True
            break
        if n_moved == 0:
            quiet += 1
            if quiet >= quiet_substeps:
                break
        else:
            quiet = 0
    counters[2] += n
    return n, moves, at_rest


@njit(**KERNEL)
def tap_cycle(lift, lat, tab, prm, scr):
    """One tapping cycle: the lift made even (:func:`even_lift`, one draw when some lift is
    odd), :func:`lift_bed`, then :func:`settle`; counts the cycle. Returns
    ``(substeps, moves, at_rest, lifted, rows_lost)``."""
    owner, counters, centre, kind, vdir, speed, rng = lat
    cells, ncells = tab[0], tab[1]
    extent = tab[6]
    rows = np.empty_like(lift)
    even_lift(lift, rng, rows)
    lifted, rows_lost = lift_bed(owner, centre, kind, vdir, speed, cells, ncells, extent, rows,
                                 scr[4])  # fmt: skip
    heads, tails, woken = queues(owner, tab)
    n, moves, at_rest = settle_in(prm[4], prm[5], lat, tab, prm, scr, heads, tails, woken)
    counters[0] += 1
    return n, moves, at_rest, lifted, rows_lost
