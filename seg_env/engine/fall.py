"""The fall: one sub-step of either update (``dynamics.fall``). Both take the arrays and
parameters of :mod:`seg_env.engine.args` flat, in its order (the lattice's state, the shape
tables, the rule parameters, the scratch), then the sub-step's own: a tuple handed into the
per-particle loop costs numba's reference counting on every use (measured: half the run time).

- :func:`substep_rigid`, the default: particles move one at a time, lowest first, into cells
  free at that moment; straight down is a drop of two rows (a vertical lattice vector).
- :func:`substep`, the paper's synchronous update: moves claim cells vacant at the start of
  the sub-step; straight down is a random SW or SE step, or in ``synchronous_drop`` the drop
  of two rows when its way is open.
"""

from __future__ import annotations

from numba import njit

from seg_env.codes import (
    DOWN2,
    FALL,
    FALL_LOWEST_FIRST,
    FALL_SYNCHRONOUS_DROP,
    FALL_UNZIP,
    N_DIRECTIONS,
    REST,
    ROLL_CELLS,
    SE,
    SW,
    VOID,
    WALL,
)
from seg_env.engine.jit import LEAF
from seg_env.engine.rng import rand_below, rand_unit
from seg_env.engine.steps import (
    STAY,
    after_move,
    blocker_speed,
    collide,
    collide_single,
    drop_free,
    edge_unclaimed,
    edge_vacant,
    flow_open,
    flow_step,
    move_now,
    neighbour,
    rest_step,
    single_flow_gate,
    start_moving,
    wake_around,
)

MOVED, PENDING, VISITED, MARKED, STARTED = 1, 2, 4, 8, 16  # bits of ``flags`` in the rigid sub-step


@njit(inline="always", **LEAF)
def shuffled_candidates(owner, centre, kind, vdir, speed, rng, ncells, lead, nlead, extent,
                        contact, ncontact, side, window, drop, awake, active, now,
                        start):  # fmt: skip
    """Gather into ``active`` the awake particles (in id order) that move or would leave rest
    (:func:`rest_step`, :func:`flow_step`); a resting one that stays keeps its awake flag only
    when a side is open to flow (:func:`flow_open`, :func:`single_flow_gate`); shuffle;
    returns how many. ``start``: set a leaving particle going here (the synchronous
    update)."""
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
            if ncells[t] == 1:  # single cell: its SW and SE neighbours, read here (no helper)
                if owner[r - 1, c - 1 + par] != VOID and owner[r - 1, c + par] != VOID:
                    gate = single_flow_gate(owner, r, c, par, window)
                    if gate < 2:
                        awake[p] = gate  # asleep unless a side is open to flow
                        continue
                    step = flow_step(owner, p, r, c, par, t, window, drop, extent, lead,
                                     nlead)  # fmt: skip
                    if step == STAY:
                        continue
                else:
                    step = FALL
            else:
                step = rest_step(owner, p, r, c, par, t, now, lead, nlead, contact,
                                 ncontact, side, extent, window, drop)  # fmt: skip
                if step == STAY:
                    awake[p] = flow_open(owner, r, c, par, t, lead, nlead)
                    continue
            if start or step >= ROLL_CELLS:  # a flow roll starts here in either fall
                start_moving(vdir, speed, p, step)
        active[n] = p
        n += 1
    for i in range(n - 1, 0, -1):
        j = rand_below(rng, i + 1)
        tmp = active[i]
        active[i] = active[j]
        active[j] = tmp
    return n


@njit(**LEAF)
def substep(owner, counters, centre, kind, vdir, speed, rng, cells, ncells, lead, nlead, trail,
            ntrail, extent, mass, contact, ncontact, side, restitution, friction, max_speed,
            fall_mode, quiet_substeps, max_substeps, flow_window, flow_drop, intruder_lag,
            stamp, active, move, awake, order, flags, now):  # fmt: skip
    """One synchronous sub-step (the paper's update); returns ``(n_active, n_moved)``.

    1. The awake particles that move, or leave rest (:func:`rest_step`), are *active*.
    2. They are shuffled (this order breaks conflicts: each contender wins with equal chance).
    3. In that order each picks its move; a move is possible when every cell it enters was
       vacant at the start of the sub-step, and won when none was claimed earlier in this
       sub-step. A blocked move is a collision; a lost conflict leaves the particle as it was.
       FALL picks SW or SE at random when both are possible. ``synchronous_drop``
       (``FALL_SYNCHRONOUS_DROP``, an experiment: docs/model.md): FALL is first the drop of
       two rows when its way is open at the start of the sub-step (:func:`drop_free`); it
       claims its new cells, like every move here (a block of grains that falls together
       keeps its shape); with the drop blocked, as above.
    4. All won moves are applied, with the speed rule (:func:`after_move`).
    """
    n_active = shuffled_candidates(owner, centre, kind, vdir, speed, rng, ncells, lead, nlead,
                                   extent, contact, ncontact, side, flow_window, flow_drop, awake,
                                   active, now, True)  # fmt: skip
    drops = fall_mode == FALL_SYNCHRONOUS_DROP
    for i in range(n_active):
        p = active[i]
        move[i] = -1
        r = centre[p, 0]
        c = centre[p, 1]
        par = r & 1
        t = kind[p]
        d = vdir[p]
        single = ncells[t] == 1
        step = -1  # stays -1 when the move is blocked: a collision
        if d == FALL:
            if single:
                free_sw = owner[r - 1, c - 1 + par] == VOID
                free_se = owner[r - 1, c + par] == VOID
            else:
                free_sw = edge_vacant(owner, r, c, par, t, SW, lead, nlead)
                free_se = edge_vacant(owner, r, c, par, t, SE, lead, nlead)
            if drops and drop_free(owner, r, c, par, t, extent, lead, nlead):
                step = DOWN2
            elif free_sw and free_se:
                step = SW if rand_below(rng, 2) == 0 else SE
            elif free_sw:
                step = SW
            elif free_se:
                step = SE
            elif speed[p] == 0:  # blocked before it fell: at rest (what collide gives)
                vdir[p] = REST
                continue
        elif single:  # its one neighbour, read here (no helper handed arrays)
            nr, nc = neighbour(r, c, d)
            if owner[nr, nc] == VOID:
                step = d
        elif edge_vacant(owner, r, c, par, t, d, lead, nlead):
            step = d
        if step < 0:
            v = blocker_speed(p, d, owner, centre, kind, vdir, speed, lead, nlead)
            if single:
                impact = max(speed[p] - v, 0)
                vdir[p], speed[p] = collide_single(owner, kind, mass, rng, p, r, c, d, impact,
                                                   restitution, friction)  # fmt: skip
            else:
                collide(p, d, owner, centre, kind, vdir, speed, rng, lead, nlead, ncells, mass,
                        restitution, friction, v)  # fmt: skip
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
        if ncells[t] == 1:  # one cell: moved and its neighbours woken here (no helpers)
            nr, nc = neighbour(r, c, step)
            owner[r, c] = VOID
            owner[nr, nc] = p
            for e in range(N_DIRECTIONS):  # wake_around's six neighbours
                er, ec = neighbour(r, c, e)
                o = owner[er, ec]
                if o >= 0:
                    awake[o] = 1
            centre[p, 0] = nr
            centre[p, 1] = nc
            vdir[p], speed[p] = after_move(vdir[p], step, speed[p], max_speed)
        else:
            for k in range(ntrail[t, par, step]):
                vr = r + trail[t, par, step, k, 0]
                vc = c + trail[t, par, step, k, 1]
                owner[vr, vc] = VOID
                wake_around(owner, ncells, kind, awake, vr, vc)
            move_now(p, step, owner, centre, kind, vdir, speed, lead, nlead, trail, ntrail,
                     max_speed)  # fmt: skip
        n_moved += 1
    return n_active, n_moved


@njit(**LEAF)
def substep_rigid(owner, counters, centre, kind, vdir, speed, rng, cells, ncells, lead, nlead,
                  trail, ntrail, extent, mass, contact, ncontact, side, restitution, friction,
                  max_speed, fall_mode, quiet_substeps, max_substeps, flow_window,
                  flow_drop, intruder_lag, stamp, active, link, awake, order, flags, now, heads,
                  tails, woken):  # fmt: skip
    """The ``rigid`` fall (the default; a documented departure): returns
    ``(n_active, n_moved)``.

    1. Candidates (:func:`shuffled_candidates`): the awake particles that move or leave rest,
       shuffled. None: the bed is at rest and nothing is drawn.
    2. They are queued by lowest row, in the shuffled order.
    3. Rows are taken lowest first, each queue first in, first out. A particle moves at most
       once per sub-step, into cells free at that moment. FALL is the drop of two rows when its
       way is open; with the drop blocked, the one free diagonal, or either at random when
       both are free (a grain landing on the top of another). When it
       moves, the particles on the neighbours of the cells it left (not moved, not queued) are
       queued in id order: at or above the current row in this pass, below it in the next.
       Passes repeat while a queue is left. ``lowest_first`` (``FALL_LOWEST_FIRST``, an
       experiment: docs/model.md) has one pass: a particle queued below the current row is
       taken next, so the lowest queued particle always moves first. ``unzip``
       (``FALL_UNZIP``, an experiment: docs/model.md) starts a bed from the bottom up: a
       particle that leaves rest in this sub-step may enter only cells that were vacant at its
       start (those left in it are stamped with ``now``), so a resting layer follows the one
       under it a sub-step later; once moving it follows at once, as in ``rigid``.
    4. Collisions, in the order the particles were first taken, for those that did not move.

    ``flags``, ``heads``/``tails`` ((2, H), all -1 between sub-steps), ``move`` (the queue
    links) and ``woken`` are scratch; ``awake`` is left marking every particle that moved or
    collided. The queues are linked lists written out here: a helper handed arrays pays
    numba's reference counting on every call.
    """
    n_cand = shuffled_candidates(owner, centre, kind, vdir, speed, rng, ncells, lead, nlead,
                                 extent, contact, ncontact, side, flow_window, flow_drop, awake,
                                 active, now, False)  # fmt: skip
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
    exact = fall_mode == FALL_LOWEST_FIRST  # one pass, always the lowest queued row next
    unzip = fall_mode == FALL_UNZIP  # a particle leaving rest enters only cells vacant at start
    while True:
        later = 0
        row = 0
        while row < height:
            if heads[which, row] < 0:
                row += 1
                continue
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
            single = ncells[t] == 1
            # the way down: the SW and SE steps, and the drop of two rows straight down
            if single:  # read here: a helper handed arrays pays reference counting
                o_sw = owner[r - 1, c - 1 + par]
                o_se = owner[r - 1, c + par]
                free_sw = o_sw == VOID
                free_se = o_se == VOID
                if vdir[p] == REST:
                    if not free_sw and not free_se:  # held (flows start at gathering)
                        continue
                    vdir[p] = FALL
                    speed[p] = 0
                    flags[p] |= STARTED
                starting = unzip and (flags[p] & STARTED) != 0
                if starting:  # the cells left in this sub-step are not open to it yet
                    free_sw = free_sw and stamp[r - 1, c - 1 + par] != now
                    free_se = free_se and stamp[r - 1, c + par] != now
                drop = (r >= 2 and owner[r - 2, c] == VOID and (free_sw or o_sw == WALL)
                        and (free_se or o_se == WALL)
                        and not (starting and stamp[r - 2, c] == now))  # fmt: skip
            else:
                if vdir[p] == REST:
                    go = rest_step(owner, p, r, c, par, t, now, lead, nlead, contact,
                                   ncontact, side, extent, 0, 0)  # fmt: skip
                    if go == STAY:
                        continue
                    start_moving(vdir, speed, p, go)
                    flags[p] |= STARTED
                starting = unzip and (flags[p] & STARTED) != 0
                free_sw = edge_vacant(owner, r, c, par, t, SW, lead, nlead)
                free_se = edge_vacant(owner, r, c, par, t, SE, lead, nlead)
                drop = vdir[p] == FALL and drop_free(owner, r, c, par, t, extent, lead, nlead)
                if starting:  # the cells left in this sub-step are not open to it yet
                    sw_old = edge_unclaimed(stamp, now, r, c, par, t, SW, lead, nlead)
                    se_old = edge_unclaimed(stamp, now, r, c, par, t, SE, lead, nlead)
                    free_sw = free_sw and sw_old
                    free_se = free_se and se_old
                    drop = drop and sw_old and se_old and edge_unclaimed(
                        stamp, now, r, c, par, t, DOWN2, lead, nlead)  # fmt: skip
            d = vdir[p]
            if d == FALL:  # straight down, or a diagonal (landing on a grain)
                if drop:
                    step = DOWN2
                elif free_sw and free_se:
                    step = SW if rand_below(rng, 2) == 0 else SE
                elif free_sw:
                    step = SW
                elif free_se:
                    step = SE
                else:
                    continue
                if intruder_lag > 0.0 and not single and rand_unit(rng) < intruder_lag:
                    flags[p] |= MOVED  # it lags: a sub-step of flight held where it is
                    n_moved += 1
                    continue
            elif single:
                nr, nc = neighbour(r, c, d)
                if owner[nr, nc] != VOID:
                    continue
                step = d
            elif edge_vacant(owner, r, c, par, t, d, lead, nlead) and not (
                starting and not edge_unclaimed(stamp, now, r, c, par, t, d, lead, nlead)
            ):
                step = d
            else:
                continue
            if single:
                nr, nc = neighbour(r, c, step)
                owner[r, c] = VOID
                owner[nr, nc] = p
                centre[p, 0] = nr
                centre[p, 1] = nc
                vdir[p], speed[p] = after_move(d, step, speed[p], max_speed)
            else:
                move_now(p, step, owner, centre, kind, vdir, speed, lead, nlead, trail,
                         ntrail, max_speed)  # fmt: skip
            flags[p] |= MOVED
            n_moved += 1
            # queue, in id order, the particles beside the cells just left (not moved, not
            # queued): their support or their way may be free now; at or above this row in
            # this pass, below it in the next
            k = 0
            back = row
            for j in range(1 if single else ntrail[t, par, step]):
                vr = r if single else r + trail[t, par, step, j, 0]
                vc = c if single else c + trail[t, par, step, j, 1]
                if unzip:
                    stamp[vr, vc] = now
                for e in range(N_DIRECTIONS):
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
                q = which if (low >= row or exact) else 1 - which
                later += q != which
                back = min(back, low)
                link[o] = -1
                flags[o] = (flags[o] & ~MARKED) | PENDING
                if heads[q, low] < 0:
                    heads[q, low] = o
                else:
                    link[tails[q, low]] = o
                tails[q, low] = o
            if exact:
                row = back  # lowest_first: a particle woken below goes next
        if later == 0:
            break
        which = 1 - which
    for i in range(n_visited):  # the blockers' speeds before any collision of this sub-step
        p = active[i]
        d = vdir[p]
        if (flags[p] & MOVED) != 0 or d == REST:
            continue
        if ncells[kind[p]] != 1:
            link[p] = blocker_speed(p, d, owner, centre, kind, vdir, speed, lead, nlead)
            continue
        v = 0  # blocker_speed of a single cell: its SW and SE neighbours, read here
        if d == FALL or d == SW or d == SE:
            r = centre[p, 0]
            c = centre[p, 1]
            par = r & 1
            if d != SE:
                o = owner[r - 1, c - 1 + par]
                if o >= 0 and (vdir[o] == FALL or vdir[o] == SW or vdir[o] == SE):
                    v = speed[o]
            if d != SW:
                o = owner[r - 1, c + par]
                if o >= 0 and (vdir[o] == FALL or vdir[o] == SW or vdir[o] == SE):
                    v = max(v, speed[o])
        link[p] = v
    n_active = n_moved
    for i in range(n_visited):
        p = active[i]
        moved = (flags[p] & MOVED) != 0
        flags[p] = 0
        if moved:
            awake[p] = 1
            continue
        if vdir[p] == REST:  # stays: asleep unless a side is open to flow (flow_open)
            r = centre[p, 0]
            c = centre[p, 1]
            par = r & 1
            if ncells[kind[p]] == 1:  # the gate's 0 (closed) or 1/2 (open to flow)
                awake[p] = min(single_flow_gate(owner, r, c, par, flow_window), 1)
            else:
                awake[p] = flow_open(owner, r, c, par, kind[p], lead, nlead)
            continue
        n_active += 1
        awake[p] = 1
        d = vdir[p]
        if d == FALL and speed[p] == 0:
            vdir[p] = REST
        elif ncells[kind[p]] == 1:  # blocked (else it would have been queued again)
            vdir[p], speed[p] = collide_single(owner, kind, mass, rng, p, centre[p, 0],
                                               centre[p, 1], d, max(speed[p] - link[p], 0),
                                               restitution, friction)  # fmt: skip
        else:
            collide(p, d, owner, centre, kind, vdir, speed, rng, lead, nlead, ncells, mass,
                    restitution, friction, link[p])  # fmt: skip
        link[p] = -1
    return n_active, n_moved
