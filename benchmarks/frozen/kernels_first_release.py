# FROZEN COPY, for `make bench` only: the engine kernels of the first release (commit
# 84f4653), before the even lift, the straight drop and the support of disks.
# benchmarks/engine.py times today's default fall against this one on the same scene. Not
# imported by seg_env; not to be edited.
"""Numba kernels of one lattice: the sub-step (fall, move, collide), the settle loop, the lift
and the pour. Plain functions over arrays, so a ``prange`` loop over lattices can call them.

Arrays of one lattice (see :mod:`seg_env.engine.state`):

- ``owner`` : (H, W) int32, particle id per cell, VOID (-1) or WALL (-2);
- ``stamp`` : (H, W) int64, scratch: the sub-step number in which a cell was claimed;
- ``centre`` : (N, 2) int32, grid (row, col) of each particle's centre, row -1 if not placed;
- ``kind`` : (N,) int32, shape-table index (species id - 1);
- ``vdir`` : (N,) int32, velocity direction: 0..5 lattice directions, REST (6) or FALL (7);
- ``speed`` : (N,) int32, cells of flight (see docs/model.md);
- ``rng`` : (1,) uint64, the lattice's SplitMix64 state;
- ``counters`` : (3,) int64, [cycle, sub-step stamp, sub-steps in all].

Shape tables (``cells``, ``ncells``, ``lead``, ``nlead``, ``trail``, ``ntrail``, ``extent``,
``mass``) are described in :mod:`seg_env.engine.templates`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

GOLDEN = 0x9E3779B97F4A7C15  # the first release's stream (seg_env/engine/rng.py then)
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
UNIT = 1.0 / 9007199254740992.0


@njit(cache=True)
def next_u64(rng):
    s = rng[0] + np.uint64(GOLDEN)
    rng[0] = s
    z = (s ^ (s >> np.uint64(30))) * np.uint64(MIX1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(MIX2)
    return z ^ (z >> np.uint64(31))


@njit(cache=True)
def rand_below(rng, n):
    return np.int64(((next_u64(rng) >> np.uint64(32)) * np.uint64(n)) >> np.uint64(32))


@njit(cache=True)
def rand_unit(rng):
    return np.float64(next_u64(rng) >> np.uint64(11)) * UNIT


VOID = -1
WALL = -2
E, NE, NW, W, SW, SE, REST, FALL = 0, 1, 2, 3, 4, 5, 6, 7
SQRT3_HALF = math.sqrt(3.0) / 2.0
THIRD_PI = math.pi / 3.0
FALL_SYNCHRONOUS, FALL_RIGID = 0, 1  # dynamics.fall
ON_LATTICE_TOL = 1e-6  # |rebound angle - lattice angle| / 60 degrees below which it is on-lattice


@njit(cache=True)
def neighbour(r, c, d):
    """Grid cell one step from ``(r, c)`` in lattice direction ``d``."""
    par = r & 1
    if d == E:
        return r, c + 1
    if d == W:
        return r, c - 1
    if d == NE:
        return r + 1, c + par
    if d == NW:
        return r + 1, c - 1 + par
    if d == SE:
        return r - 1, c + par
    return r - 1, c - 1 + par  # SW


@njit(cache=True)
def edge_vacant(owner, r, c, par, t, d, lead, nlead):
    """True when every cell a move of direction ``d`` enters is VOID."""
    n = nlead[t, par, d]
    if n == 1:  # a single-cell particle: the neighbour itself
        nr, nc = neighbour(r, c, d)
        return owner[nr, nc] == VOID
    for k in range(n):
        if owner[r + lead[t, par, d, k, 0], c + lead[t, par, d, k, 1]] != VOID:
            return False
    return True


@njit(cache=True)
def edge_unclaimed(stamp, now, r, c, par, t, d, lead, nlead):
    """True when no cell a move of direction ``d`` enters was claimed in this sub-step."""
    n = nlead[t, par, d]
    if n == 1:
        nr, nc = neighbour(r, c, d)
        return stamp[nr, nc] != now
    for k in range(n):
        if stamp[r + lead[t, par, d, k, 0], c + lead[t, par, d, k, 1]] == now:
            return False
    return True


@njit(cache=True)
def rebound_direction(ideal_turns, rng):
    """Rebound direction around the ideal one, ``ideal_turns`` in units of 60 degrees.

    On the lattice: the ideal direction with probability 1/2, each neighbouring one 1/4.
    Off the lattice: the two adjacent lattice directions, 1/2 each.
    """
    t = ideal_turns % 6.0
    k0 = int(math.floor(t))
    frac = t - k0
    if frac < ON_LATTICE_TOL or frac > 1.0 - ON_LATTICE_TOL:
        k = (k0 + (1 if frac > 0.5 else 0)) % 6
        u = rand_below(rng, 4)
        if u < 2:
            return k
        if u == 2:
            return (k + 1) % 6
        return (k + 5) % 6
    if rand_below(rng, 2) == 0:
        return k0 % 6
    return (k0 + 1) % 6


@njit(cache=True)
def rebound_single(s, m_self, m_other, wall, d, restitution, friction, rng):
    """:func:`collide` for a single-cell particle, from the heaviest blocker's mass (``wall``:
    a wall blocks it); returns the new ``(direction, speed)`` with the same draws."""
    m_min = m_self if (wall or m_other >= m_self) else m_other
    new_speed = int(math.floor(s * restitution * m_min / m_self))
    if new_speed <= 0 or rand_unit(rng) < friction:
        return REST, 0
    if d == FALL:  # straight up is off the lattice: NE or NW
        return (NE if rand_below(rng, 2) == 0 else NW), new_speed
    k = (d + 3) % 6  # head-on: straight back, or either neighbouring direction
    u = rand_below(rng, 4)
    if u < 2:
        return k, new_speed
    if u == 2:
        return (k + 1) % 6, new_speed
    return (k + 5) % 6, new_speed


@njit(cache=True, inline="always")
def collide(p, d, owner, centre, kind, vdir, speed, rng, lead, nlead, ncells, mass,
            restitution, friction):  # fmt: skip
    """Velocity change of particle ``p`` whose move ``d`` (a direction or FALL) is blocked.

    Speed: ``floor(speed * restitution * min(m_self, m_other) / m_self)`` where ``m_other`` is
    the heaviest particle among the blocking cells (a wall is infinitely heavy). A speed of 0,
    or the friction branch (probability ``friction``), brings the particle to rest. Otherwise
    the direction rebounds (see :func:`rebound_direction`) off the contact normal: the mean
    offset of the blocking cells from the centre.
    """
    r = centre[p, 0]
    c = centre[p, 1]
    par = r & 1
    t = kind[p]
    m_self = mass[t]
    m_other = 0.0
    wall = False
    sum_x2 = 0  # doubled physical x offsets of the blocking cells
    sum_y = 0  # row offsets of the blocking cells
    first = SW if d == FALL else d
    last = SE if d == FALL else d
    for e in range(first, last + 1):
        for k in range(nlead[t, par, e]):
            dr = lead[t, par, e, k, 0]
            dc = lead[t, par, e, k, 1]
            o = owner[r + dr, c + dc]
            if o == VOID:
                continue
            if o == WALL:
                wall = True
            elif mass[kind[o]] > m_other:
                m_other = mass[kind[o]]
            sum_x2 += 2 * dc + ((r + dr) & 1) - par
            sum_y += dr
    m_min = m_self if (wall or m_other >= m_self) else m_other
    new_speed = int(math.floor(speed[p] * restitution * m_min / m_self))
    if new_speed <= 0 or rand_unit(rng) < friction:
        vdir[p] = REST
        speed[p] = 0
        return
    incoming = 4.5 if d == FALL else float(d)  # straight down is 270 degrees
    if ncells[t] == 1:
        ideal = incoming + 3.0  # head-on: straight back
    else:
        normal = math.atan2(sum_y * SQRT3_HALF, sum_x2 * 0.5) / THIRD_PI
        ideal = 2.0 * normal - incoming + 3.0
    vdir[p] = rebound_direction(ideal, rng)
    speed[p] = new_speed


@njit(cache=True)
def after_step(d, s, max_speed):
    """Direction and speed after one step: going down gains a unit of speed (up to
    ``max_speed``), going up or sideways loses one, and at zero the particle turns to FALL."""
    if d == FALL or d == SW or d == SE:
        return d, min(s + 1, max_speed)
    if s - 1 <= 0:
        return FALL, 0
    return d, s - 1


@njit(cache=True)
def wake_above(owner, awake, r, c):
    """Mark for a support check the particles on the NE and NW neighbours of a vacated cell:
    the only ones whose SW or SE move that cell can free."""
    par = r & 1
    o = owner[r + 1, c + par]
    if o >= 0:
        awake[o] = 1
    o = owner[r + 1, c - 1 + par]
    if o >= 0:
        awake[o] = 1


@njit(cache=True, inline="always")
def shuffled_candidates(owner, centre, kind, vdir, speed, rng, ncells, lead, nlead, awake, active,
                        start_falling):  # fmt: skip
    """Gather into ``active`` the awake particles (in id order) that move or have lost their
    support, clear the flag of the resting supported ones, shuffle; returns how many.
    ``start_falling``: turn an unsupported resting particle to FALL (speed 0) here."""
    n_awake = 0
    for p in range(centre.shape[0]):  # branch-free gather of the awake ids, in id order
        active[n_awake] = p
        n_awake += awake[p]
    n = 0
    for i in range(n_awake):
        p = active[i]
        r = centre[p, 0]
        if r < 0:
            awake[p] = 0
            continue
        if vdir[p] == REST:
            c = centre[p, 1]
            par = r & 1
            t = kind[p]
            if ncells[t] == 1:  # single cell: its SW and SE neighbours, side by side
                supported = owner[r - 1, c - 1 + par] != VOID and owner[r - 1, c + par] != VOID
            else:
                supported = not edge_vacant(owner, r, c, par, t, SW, lead, nlead) and not (
                    edge_vacant(owner, r, c, par, t, SE, lead, nlead)
                )
            if supported:
                awake[p] = 0
                continue
            if start_falling:
                vdir[p] = FALL
                speed[p] = 0
        active[n] = p
        n += 1
    for i in range(n - 1, 0, -1):
        j = rand_below(rng, i + 1)
        tmp = active[i]
        active[i] = active[j]
        active[j] = tmp
    return n


@njit(cache=True, inline="always")
def substep(owner, stamp, now, centre, kind, vdir, speed, rng, cells, ncells, lead, nlead,
            trail, ntrail, mass, restitution, friction, max_speed, active, move,
            awake):  # fmt: skip
    """One synchronous sub-step; returns ``(n_active, n_moved)``.

    ``awake`` (N,) uint8 marks the particles to look at: every moving one and every resting one
    whose support may have changed (set by :func:`wake_above`; any superset gives the same
    result, so it is scratch, not state).

    1. In id order, each resting particle checks its support (both its SW and SE moves are
       blocked); an unsupported one starts to fall. Moving particles are *active*.
    2. The active particles are shuffled (this order breaks conflicts, each contender for a
       site winning with equal probability).
    3. In that order each picks its move; a move is possible when every cell it enters was
       vacant at the start of the sub-step, and won when none of them was claimed earlier in
       this sub-step. A blocked move is a collision; a lost conflict leaves the particle as it
       was. FALL picks SW or SE at random when both are possible.
    4. All won moves are applied; speeds follow gravity (up and sideways lose one per step,
       down gains one up to ``max_speed``; an upward or sideways particle turns to FALL at 0).
    """
    n_active = shuffled_candidates(owner, centre, kind, vdir, speed, rng, ncells, lead, nlead,
                                   awake, active, True)  # fmt: skip
    for i in range(n_active):
        p = active[i]
        move[i] = -1
        r = centre[p, 0]
        c = centre[p, 1]
        par = r & 1
        t = kind[p]
        d = vdir[p]
        single = ncells[t] == 1
        if d == FALL:
            if single:
                free_sw = owner[r - 1, c - 1 + par] == VOID
                free_se = owner[r - 1, c + par] == VOID
            else:
                free_sw = edge_vacant(owner, r, c, par, t, SW, lead, nlead)
                free_se = edge_vacant(owner, r, c, par, t, SE, lead, nlead)
            if free_sw and free_se:
                step = SW if rand_below(rng, 2) == 0 else SE
            elif free_sw:
                step = SW
            elif free_se:
                step = SE
            elif speed[p] == 0:  # blocked before it fell: at rest (what collide gives)
                vdir[p] = REST
                continue
            elif single:
                o1 = owner[r - 1, c - 1 + par]
                o2 = owner[r - 1, c + par]
                m1 = mass[kind[o1]] if o1 >= 0 else 0.0
                m2 = mass[kind[o2]] if o2 >= 0 else 0.0
                vdir[p], speed[p] = rebound_single(speed[p], mass[t], max(m1, m2),
                                                   o1 == WALL or o2 == WALL, d, restitution,
                                                   friction, rng)  # fmt: skip
                continue
            else:
                collide(p, d, owner, centre, kind, vdir, speed, rng, lead, nlead, ncells, mass,
                        restitution, friction)  # fmt: skip
                continue
        elif single:
            nr, nc = neighbour(r, c, d)
            o1 = owner[nr, nc]
            if o1 != VOID:
                m1 = mass[kind[o1]] if o1 >= 0 else 0.0
                vdir[p], speed[p] = rebound_single(speed[p], mass[t], m1, o1 == WALL, d,
                                                   restitution, friction, rng)  # fmt: skip
                continue
            step = d
        elif edge_vacant(owner, r, c, par, t, d, lead, nlead):
            step = d
        else:
            collide(p, d, owner, centre, kind, vdir, speed, rng, lead, nlead, ncells, mass,
                    restitution, friction)  # fmt: skip
            continue
        if single:
            nr, nc = neighbour(r, c, step)
            if stamp[nr, nc] != now:
                stamp[nr, nc] = now
                move[i] = step
        elif edge_unclaimed(stamp, now, r, c, par, t, step, lead, nlead):
            for k in range(nlead[t, par, step]):
                stamp[r + lead[t, par, step, k, 0], c + lead[t, par, step, k, 1]] = now
            move[i] = step
    n_moved = 0
    for i in range(n_active):
        step = move[i]
        if step < 0:
            continue
        p = active[i]
        r = centre[p, 0]
        c = centre[p, 1]
        par = r & 1
        t = kind[p]
        nr, nc = neighbour(r, c, step)  # the centre is the disk's own cell (0, 0)
        if ncells[t] == 1:
            owner[r, c] = VOID
            owner[nr, nc] = p
            above = owner[r + 1, c + par]  # wake the particles on the NE and NW neighbours
            if above >= 0:
                awake[above] = 1
            above = owner[r + 1, c - 1 + par]
            if above >= 0:
                awake[above] = 1
        else:
            for k in range(ntrail[t, par, step]):
                vr = r + trail[t, par, step, k, 0]
                vc = c + trail[t, par, step, k, 1]
                owner[vr, vc] = VOID
                wake_above(owner, awake, vr, vc)
            for k in range(nlead[t, par, step]):
                owner[r + lead[t, par, step, k, 0], c + lead[t, par, step, k, 1]] = p
        centre[p, 0] = nr
        centre[p, 1] = nc
        vdir[p], speed[p] = after_step(vdir[p], speed[p], max_speed)
        n_moved += 1
    return n_active, n_moved


@njit(cache=True)
def move_now(p, step, owner, centre, kind, vdir, speed, ncells, lead, nlead, trail, ntrail,
             max_speed):  # fmt: skip
    """Apply one step of particle ``p`` at once, with the speed rule of :func:`substep`."""
    r = centre[p, 0]
    c = centre[p, 1]
    par = r & 1
    t = kind[p]
    nr, nc = neighbour(r, c, step)
    for k in range(ntrail[t, par, step]):
        owner[r + trail[t, par, step, k, 0], c + trail[t, par, step, k, 1]] = VOID
    for k in range(nlead[t, par, step]):
        owner[r + lead[t, par, step, k, 0], c + lead[t, par, step, k, 1]] = p
    centre[p, 0] = nr
    centre[p, 1] = nc
    vdir[p], speed[p] = after_step(vdir[p], speed[p], max_speed)


MOVED, PENDING, VISITED, MARKED = 1, 2, 4, 8  # bits of ``flags`` in the rigid sub-step


@njit(cache=True)
def substep_rigid(owner, now, centre, kind, vdir, speed, rng, ncells, lead, nlead, trail,
                  ntrail, extent, mass, restitution, friction, max_speed, fall_jitter, active,
                  link, awake, flags, heads, tails, woken):  # fmt: skip
    """The ``rigid`` fall (``dynamics.fall``), a documented departure: particles move one at a
    time, lowest first, into cells free at that moment, so a particle follows the ones below
    and beside it in the same sub-step and a lifted bed falls back as a block. Straight down is
    SW on even sub-steps and SE on odd ones, the same for every particle (so the block keeps
    its shape), except that with probability ``fall_jitter`` a falling particle picks SW or SE
    at random. Returns ``(n_active, n_moved)``.

    1. Candidates (:func:`shuffled_candidates`): the awake particles that move or have lost
       their support, shuffled. None: the bed is at rest and nothing is drawn.
    2. They are queued by lowest row, in the shuffled order.
    3. Rows are taken lowest first, each queue first in, first out. A particle moves at most
       once per sub-step. When it moves, the particles on the neighbours of the cells it left
       (not moved, not queued) are queued in id order: at or above the current row in this
       pass, below it in the next one. Passes repeat while a queue is left.
    4. Collisions, in the order the particles were first taken, for those that did not move.

    ``link``, ``flags``, ``heads``/``tails`` ((2, H), all -1 between sub-steps) and
    ``woken`` are scratch; ``awake`` is left marking every particle that moved or collided.
    The queues are linked lists (``heads``, ``tails`` per pass and row, ``link`` per particle),
    written out here rather than in helpers: a helper handed arrays pays numba's reference
    counting on every call, which was a third of the run time.
    """
    n_cand = shuffled_candidates(owner, centre, kind, vdir, speed, rng, ncells, lead, nlead,
                                 awake, active, False)  # fmt: skip
    if n_cand == 0:
        return 0, 0
    which = 0
    for i in range(n_cand):
        p = active[i]
        low = centre[p, 0] + extent[kind[p], centre[p, 0] & 1, 0]
        link[p] = -1
        flags[p] |= PENDING
        if heads[which, low] < 0:
            heads[which, low] = p
        else:
            link[tails[which, low]] = p
        tails[which, low] = p
    n_visited = 0  # the visiting order overwrites active: every candidate is queued already
    n_moved = 0
    height = owner.shape[0]
    while True:
        later = 0
        for row in range(height):
            while heads[which, row] >= 0:
                p = heads[which, row]
                heads[which, row] = link[p]
                if link[p] < 0:
                    tails[which, row] = -1
                flags[p] &= ~PENDING
                if (flags[p] & VISITED) == 0:
                    flags[p] |= VISITED
                    active[n_visited] = p
                    n_visited += 1
                r = centre[p, 0]
                c = centre[p, 1]
                par = r & 1
                t = kind[p]
                d = vdir[p]
                single = ncells[t] == 1
                if single:
                    free_sw = owner[r - 1, c - 1 + par] == VOID
                    free_se = owner[r - 1, c + par] == VOID
                else:
                    free_sw = edge_vacant(owner, r, c, par, t, SW, lead, nlead)
                    free_se = edge_vacant(owner, r, c, par, t, SE, lead, nlead)
                if d == REST:
                    if not free_sw and not free_se:
                        continue
                    vdir[p] = FALL
                    speed[p] = 0
                    d = FALL
                if d == FALL:
                    if free_sw and free_se:
                        if fall_jitter > 0.0 and (
                            fall_jitter >= 1.0 or rand_unit(rng) < fall_jitter
                        ):
                            step = SW if rand_below(rng, 2) == 0 else SE
                        else:
                            step = SW if now % 2 == 0 else SE
                    elif free_sw:
                        step = SW
                    elif free_se:
                        step = SE
                    else:
                        continue
                elif single:
                    nr, nc = neighbour(r, c, d)
                    if owner[nr, nc] != VOID:
                        continue
                    step = d
                elif edge_vacant(owner, r, c, par, t, d, lead, nlead):
                    step = d
                else:
                    continue
                if single:
                    nr, nc = neighbour(r, c, step)
                    owner[r, c] = VOID
                    owner[nr, nc] = p
                    centre[p, 0] = nr
                    centre[p, 1] = nc
                    vdir[p], speed[p] = after_step(d, speed[p], max_speed)
                else:
                    move_now(p, step, owner, centre, kind, vdir, speed, ncells, lead, nlead,
                             trail, ntrail, max_speed)  # fmt: skip
                flags[p] |= MOVED
                n_moved += 1
                # queue, in id order, the particles beside the cells just left (not moved, not
                # queued): their support or their way may be free now; at or above this row in
                # this pass, below it in the next
                k = 0
                for j in range(1 if single else ntrail[t, par, step]):
                    vr = r if single else r + trail[t, par, step, j, 0]
                    vc = c if single else c + trail[t, par, step, j, 1]
                    for e in range(6):
                        er, ec = neighbour(vr, vc, e)
                        o = owner[er, ec]
                        if o >= 0 and o != p and (flags[o] & (MOVED | PENDING | MARKED)) == 0:
                            flags[o] |= MARKED
                            woken[k] = o
                            k += 1
                for i in range(1, k):  # insertion sort: few ids
                    v = woken[i]
                    j = i - 1
                    while j >= 0 and woken[j] > v:
                        woken[j + 1] = woken[j]
                        j -= 1
                    woken[j + 1] = v
                for i in range(k):
                    o = woken[i]
                    low = centre[o, 0] + extent[kind[o], centre[o, 0] & 1, 0]
                    q = which if low >= row else 1 - which
                    later += q != which
                    link[o] = -1
                    flags[o] = (flags[o] & ~MARKED) | PENDING
                    if heads[q, low] < 0:
                        heads[q, low] = o
                    else:
                        link[tails[q, low]] = o
                    tails[q, low] = o
        if later == 0:
            break
        which = 1 - which
    n_active = n_moved
    for i in range(n_visited):
        p = active[i]
        moved = (flags[p] & MOVED) != 0
        flags[p] = 0
        if moved:
            awake[p] = 1
            continue
        if vdir[p] == REST:
            awake[p] = 0  # supported: nothing under it left after it was taken
            continue
        n_active += 1
        awake[p] = 1
        d = vdir[p]
        t = kind[p]
        if d == FALL and speed[p] == 0:
            vdir[p] = REST
        elif ncells[t] == 1:  # blocked (else it would have been queued again): its blockers
            r = centre[p, 0]
            c = centre[p, 1]
            if d == FALL:
                o1 = owner[r - 1, c - 1 + (r & 1)]
                o2 = owner[r - 1, c + (r & 1)]
            else:
                nr, nc = neighbour(r, c, d)
                o1 = owner[nr, nc]
                o2 = VOID
            m1 = mass[kind[o1]] if o1 >= 0 else 0.0
            m2 = mass[kind[o2]] if o2 >= 0 else 0.0
            vdir[p], speed[p] = rebound_single(speed[p], mass[t], max(m1, m2),
                                               o1 == WALL or o2 == WALL, d, restitution,
                                               friction, rng)  # fmt: skip
        else:
            collide(p, d, owner, centre, kind, vdir, speed, rng, lead, nlead, ncells, mass,
                    restitution, friction)  # fmt: skip
    return n_active, n_moved


@njit(cache=True)
def settle(owner, stamp, counters, centre, kind, vdir, speed, rng, cells, ncells, lead, nlead,
           trail, ntrail, extent, mass, restitution, friction, max_speed, fall_mode, fall_jitter,
           quiet_substeps, max_substeps, active, move, awake, flags):  # fmt: skip
    """Sub-steps until no particle is active (at rest: absorbing), ``quiet_substeps`` sub-steps
    in a row move nothing, or ``max_substeps`` is reached; returns
    ``(substeps, moves, at_rest)``."""
    quiet = 0
    moves = 0
    n = 0
    at_rest = False
    awake[:] = 1  # the lift (or a new state) may have changed any support
    heads = np.full((2, owner.shape[0]), -1, np.int32)  # rigid fall: queues by lowest row
    tails = np.full((2, owner.shape[0]), -1, np.int32)
    woken = np.empty(6 * trail.shape[3], np.int32)
    while n < max_substeps:
        counters[1] += 1
        if fall_mode == FALL_RIGID:
            n_active, n_moved = substep_rigid(owner, counters[1], centre, kind, vdir, speed, rng,
                                              ncells, lead, nlead, trail, ntrail, extent, mass,
                                              restitution, friction, max_speed, fall_jitter,
                                              active, move, awake, flags, heads, tails,
                                              woken)  # fmt: skip
        else:
            n_active, n_moved = substep(owner, stamp, counters[1], centre, kind, vdir, speed,
                                        rng, cells, ncells, lead, nlead, trail, ntrail, mass,
                                        restitution, friction, max_speed, active, move,
                                        awake)  # fmt: skip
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


@njit(cache=True)
def lift_bed(owner, centre, kind, vdir, speed, cells, ncells, extent, lift, shift, order):
    """Lift every particle by ``lift[centre column - 1]`` rows, from the top of the bed down.

    Particles are taken by their lowest row, highest first (ties by id), so anything resting
    on a particle has moved before it. Each lift is cut back to the largest that lands on free
    cells inside the grid. An odd lift also moves half a cell sideways: East for ``shift`` = 1,
    West for -1. Lifted particles are left at rest, speed 0:
    each falls as soon as nothing supports it. Returns ``(n_lifted, rows_lost)``.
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
        want = lift[c - 1]
        got = 0
        for rows in range(want, 0, -1):
            a = -(rows // 2) if rows % 2 == 0 else (shift - rows) // 2
            nr = r + rows
            nc = c + ((r & 1) + 2 * a + rows - (nr & 1)) // 2
            npar = nr & 1
            if nr + extent[t, npar, 1] >= height:
                continue
            ok = True
            for k in range(ncells[t]):
                o = owner[nr + cells[t, npar, k, 0], nc + cells[t, npar, k, 1]]
                if o != VOID and o != p:
                    ok = False
                    break
            if ok:
                par = r & 1
                for k in range(ncells[t]):
                    owner[r + cells[t, par, k, 0], c + cells[t, par, k, 1]] = VOID
                for k in range(ncells[t]):
                    owner[nr + cells[t, npar, k, 0], nc + cells[t, npar, k, 1]] = p
                centre[p, 0] = nr
                centre[p, 1] = nc
                vdir[p] = REST  # held: it falls once unsupported
                speed[p] = 0
                got = rows
                break
        if got > 0:
            n_lifted += 1
        rows_lost += want - got
    return n_lifted, rows_lost


@njit(cache=True)
def pour(owner, stamp, counters, centre, kind, vdir, speed, rng, cells, ncells, lead, nlead,
         trail, ntrail, extent, mass, restitution, friction, max_speed, fall_mode, fall_jitter,
         queue, rate, top_row, inner_width, max_substeps, active, move, awake,
         flags):  # fmt: skip
    """Drop the particles of ``queue`` (ids, in order) from the top until all rest.

    Each sub-step up to ``rate`` particles are placed, in queue order, with their top cell on
    ``top_row`` at a random column (uniform over the columns where the disk fits between the
    walls); a draw that lands on an occupied cell is lost and the particle waits for the next
    sub-step. Returns ``(substeps, placed)``.
    """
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
            r = top_row - extent[t, top_row & 1, 1]
            par = r & 1
            lo = 1 - extent[t, par, 2]
            hi = inner_width - extent[t, par, 3]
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
        if fall_mode == FALL_RIGID:
            n_active, _ = substep_rigid(owner, counters[1], centre, kind, vdir, speed, rng,
                                        ncells, lead, nlead, trail, ntrail, extent, mass,
                                        restitution, friction, max_speed, fall_jitter, active,
                                        move, awake, flags, heads, tails, woken)  # fmt: skip
        else:
            n_active, _ = substep(owner, stamp, counters[1], centre, kind, vdir, speed, rng,
                                  cells, ncells, lead, nlead, trail, ntrail, mass, restitution,
                                  friction, max_speed, active, move, awake)  # fmt: skip
        n += 1
        if placed >= queue.shape[0] and n_active == 0:
            break
    counters[2] += n
    return n, placed


@njit(cache=True)
def tap_cycle(owner, stamp, counters, centre, kind, vdir, speed, rng, cells, ncells, lead, nlead,
              trail, ntrail, extent, mass, restitution, friction, max_speed, fall_mode,
              fall_jitter, quiet_substeps, max_substeps, lift, active, move, awake, order,
              flags):  # fmt: skip
    """One tapping cycle: :func:`lift_bed` (half-cell shift East on even cycles, West on odd
    ones), then :func:`settle`; counts the cycle. Returns
    ``(substeps, moves, at_rest, lifted, rows_lost)``."""
    shift = 1 if counters[0] % 2 == 0 else -1
    lifted, rows_lost = lift_bed(owner, centre, kind, vdir, speed, cells, ncells, extent, lift,
                                 shift, order)  # fmt: skip
    n, moves, at_rest = settle(owner, stamp, counters, centre, kind, vdir, speed, rng, cells,
                               ncells, lead, nlead, trail, ntrail, extent, mass, restitution,
                               friction, max_speed, fall_mode, fall_jitter, quiet_substeps,
                               max_substeps, active, move, awake, flags)  # fmt: skip
    counters[0] += 1
    return n, moves, at_rest, lifted, rows_lost
