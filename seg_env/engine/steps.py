"""The steps both falls share, written once: where a move goes, whether its cells are free,
the support of a resting particle, the rebound of a blocked one, the speed rule and the
wake-up of the particles above a vacated cell.

Scalar helpers (``neighbour``, ``after_move``, ``rebound_single``) take no arrays; those that
read the grid or the shape tables take them as plain arguments. Codes: :mod:`seg_env.codes`.
"""

from __future__ import annotations

import math

from numba import njit

from seg_env.codes import (
    DOWN2,
    DOWN_TURNS,
    FALL,
    LEFT,
    N_DIRECTIONS,
    NE,
    NW,
    REST,
    RIGHT,
    ROLL_CELLS,
    SE,
    SQRT3_HALF,
    SW,
    THIRD_PI,
    VOID,
    WALL,
    E,
    W,
)
from seg_env.engine.jit import LEAF
from seg_env.engine.rng import rand_below, rand_unit

ON_LATTICE_TOL = 1e-6  # |rebound angle - lattice angle| / 60 degrees below which it is on-lattice
STAY = -1  # rest_step: the particle stays at rest


@njit(**LEAF)
def neighbour(r, c, m):
    """Grid cell one move ``m`` (a direction, or DOWN2) from ``(r, c)``."""
    par = r & 1
    if m == E:
        return r, c + 1
    if m == W:
        return r, c - 1
    if m == NE:
        return r + 1, c + par
    if m == NW:
        return r + 1, c - 1 + par
    if m == SE:
        return r - 1, c + par
    if m == DOWN2:
        return r - 2, c
    return r - 1, c - 1 + par  # SW


@njit(**LEAF)
def edge_vacant(owner, r, c, par, t, m, lead, nlead):
    """True when every cell a move ``m`` enters is VOID."""
    n = nlead[t, par, m]
    if n == 1:  # a single-cell particle: the neighbour itself
        nr, nc = neighbour(r, c, m)
        return owner[nr, nc] == VOID
    for k in range(n):
        if owner[r + lead[t, par, m, k, 0], c + lead[t, par, m, k, 1]] != VOID:
            return False
    return True


@njit(**LEAF)
def edge_passable(owner, r, c, par, t, m, lead, nlead):
    """True when every cell a move ``m`` enters is VOID or a wall (the path of a drop may
    graze a wall: a grain slides down it)."""
    for k in range(nlead[t, par, m]):
        o = owner[r + lead[t, par, m, k, 0], c + lead[t, par, m, k, 1]]
        if o != VOID and o != WALL:
            return False
    return True


@njit(**LEAF)
def edge_unclaimed(stamp, now, r, c, par, t, m, lead, nlead):
    """True when no cell a move ``m`` enters was claimed in this sub-step."""
    n = nlead[t, par, m]
    if n == 1:
        nr, nc = neighbour(r, c, m)
        return stamp[nr, nc] != now
    for k in range(n):
        if stamp[r + lead[t, par, m, k, 0], c + lead[t, par, m, k, 1]] == now:
            return False
    return True


@njit(**LEAF)
def drop_free(owner, r, c, par, t, extent, lead, nlead):
    """Can the particle drop two rows straight down (DOWN2)? Its new cells must be VOID and
    the cells of its SW and SE steps, which it passes, VOID or wall."""
    if r + extent[t, par, 0] < 2:  # the floor is under it
        return False
    if nlead[t, par, DOWN2] == 1:  # a single cell: the cell two rows down, and the two it passes
        if owner[r - 2, c] != VOID:
            return False
        o = owner[r - 1, c - 1 + par]
        if o != VOID and o != WALL:
            return False
        o = owner[r - 1, c + par]
        return o == VOID or o == WALL
    return (
        edge_vacant(owner, r, c, par, t, DOWN2, lead, nlead)
        and edge_passable(owner, r, c, par, t, SW, lead, nlead)
        and edge_passable(owner, r, c, par, t, SE, lead, nlead)
    )


@njit(inline="always", **LEAF)
def flow_open(owner, r, c, par, t, lead, nlead):
    """1 when the particle could start a surface-flow roll to some side (:func:`flow_step`):
    its NE and E steps free, or its NW and W steps; else 0. A resting particle open to flow is
    never put to sleep, because whether it flows reads cells beyond its neighbours, which no
    vacated neighbour would wake it for; one that is not open sleeps until a neighbour moves."""
    if edge_vacant(owner, r, c, par, t, NE, lead, nlead) and edge_vacant(
        owner, r, c, par, t, E, lead, nlead
    ):
        return 1
    if edge_vacant(owner, r, c, par, t, NW, lead, nlead) and edge_vacant(
        owner, r, c, par, t, W, lead, nlead
    ):
        return 1
    return 0


@njit(inline="always", **LEAF)
def single_flow_gate(owner, r, c, par, window):
    """For a held single-cell grain, before :func:`flow_step`: 0 when no side is open to flow
    (its upper and side neighbours on that side taken: it may sleep, :func:`flow_open`); 1
    when a side is open but the window's end on its own row is taken there (it cannot be
    steep now, but stays awake); 2 when :func:`flow_step` must decide."""
    gate = 0
    if owner[r + 1, c + par] == VOID and owner[r, c + 1] == VOID:
        gate = 1
        k = min(window, owner.shape[1] - 2 - c)
        if k > 0 and owner[r, c + k] == VOID:
            return 2
    if owner[r + 1, c - 1 + par] == VOID and owner[r, c - 1] == VOID:
        gate = 1
        k = min(window, c - 1)
        if k > 0 and owner[r, c - k] == VOID:
            return 2
    return gate


@njit(inline="always", **LEAF)
def surface_drop(owner, r_low, par, edge, k):
    """Rows of VOID cells from ``r_low`` down at ``k`` cell widths beyond a particle's edge
    column ``edge`` (``k`` < 0: toward the West), where its centre row has parity ``par``: how
    far below its lowest row the surface lies there. Rows of the other parity sit half a cell
    over; their cell half a width nearer the particle is read, on either side alike (so the
    rule has no handedness). The floor row is a wall, so the scan ends."""
    j = 0
    while True:
        row = r_low - j
        col = edge + k
        if (row & 1) != par:
            if k > 0 and par == 0:
                col -= 1
            elif k < 0 and par == 1:
                col += 1
        if owner[row, col] != VOID:
            return j
        j += 1


@njit(inline="always", **LEAF)
def roll_reach(owner, p, r, c, par, t, d, most, lead, nlead):
    """The fewest cells, up to ``most``, that particle ``p`` can roll ``d`` (E or W)
    along the surface so that it then falls (the downhill diagonal, SE after E or SW after W,
    VOID or its own cells from there); 0 when no such roll is free. A roll that left it
    supported would lower nothing, and could carry it back and forth over a ridge."""
    sign = 1 if d == E else -1
    down = SE if d == E else SW
    for n in range(1, most + 1):
        cc = c + sign * (n - 1)  # the centre before the n-th cell of the roll
        for k in range(nlead[t, par, d]):
            o = owner[r + lead[t, par, d, k, 0], cc + lead[t, par, d, k, 1]]
            if o != VOID and o != p:
                return 0
        cc += sign
        falls = True
        for k in range(nlead[t, par, down]):
            o = owner[r + lead[t, par, down, k, 0], cc + lead[t, par, down, k, 1]]
            if o != VOID and o != p:
                falls = False
                break
        if falls:
            return n
    return 0


@njit(**LEAF)
def flow_step(owner, p, r, c, par, t, window, drop, extent, lead, nlead):
    """Surface flow of a supported particle: STAY, or a roll E or W of ``n`` cells coded as
    the direction plus ``ROLL_CELLS * n`` (:func:`start_moving` decodes it). The falls
    decide it only when they gather their candidates at the start of a sub-step.

    It may roll East when its NE step is free (nothing rests on it on that side),
    ``k = min(window, columns to the wall)`` columns beyond its east edge the surface lies
    more than ``(k * drop) // window`` rows below its lowest cell (:func:`surface_drop`),
    steeper than the angle of repose, and a roll of at most ``window`` cells takes it to where
    it falls (:func:`roll_reach`). West likewise. When both sides qualify it rolls
    toward the steeper (drop / k), East on a tie when ``p`` is even. A grain it leaves behind
    on its other side loses a support and follows: an avalanche. No draw is made, and the
    outcome does not depend on the sub-step. ``window`` 0: no flow.
    """
    if window == 0:
        return STAY
    open_e = edge_vacant(owner, r, c, par, t, NE, lead, nlead)
    open_w = edge_vacant(owner, r, c, par, t, NW, lead, nlead)
    if not open_e and not open_w:
        return STAY
    low = r + extent[t, par, 0]
    # the edges at the centre row's half-width on both sides: the rows of the other parity
    # reach half a cell further on one side in grid columns, not in physical x
    half = min(extent[t, par, 3], -extent[t, par, 2])
    east_edge = c + half
    west_edge = c - half
    ke = min(window, owner.shape[1] - 2 - east_edge)
    kw = min(window, west_edge - 1)
    de = 0
    ne = 0
    if open_e and ke > 0:
        de = surface_drop(owner, low, par, east_edge, ke)
        if de > (ke * drop) // window:
            ne = roll_reach(owner, p, r, c, par, t, E, window, lead, nlead)
    dw = 0
    nw = 0
    if open_w and kw > 0:
        dw = surface_drop(owner, low, par, west_edge, -kw)
        if dw > (kw * drop) // window:
            nw = roll_reach(owner, p, r, c, par, t, W, window, lead, nlead)
    if ne == 0 and nw == 0:
        return STAY
    if nw == 0 or (ne > 0 and (de * kw > dw * ke or (de * kw == dw * ke and p % 2 == 0))):
        return E + ROLL_CELLS * ne
    return W + ROLL_CELLS * nw


@njit(**LEAF)
def rest_step(owner, p, r, c, par, t, now, lead, nlead, contact, ncontact, side, extent,
              window, drop):  # fmt: skip
    """What a resting particle does: STAY (supported), FALL, or a roll E or W.

    A particle rests when its lower contacts hold it on both sides of its centre line (by
    particles or walls), unless the surface flows (:func:`flow_step`; ``window`` 0: not
    asked). For a multi-cell
    particle: the sub-steps read a single cell's two lower contacts, its SW and SE
    neighbours, themselves (no helper handed arrays), and call :func:`flow_step` when both are
    taken. A disk held on one side only, or on none (a grain under its centre), falls if its
    SW or SE step is free; when both are blocked it rolls one cell sideways toward its open
    side (a disk on a grain exactly under its centre tries East first when ``now + p`` is
    even, West first when odd, then the other side). A disk whose roll is blocked too is
    wedged and stays; whether it stays does not depend on ``now``, so a disk is woken only by
    a vacated cell.
    """
    left = False
    right = False
    for k in range(ncontact[t, par]):
        if owner[r + contact[t, par, k, 0], c + contact[t, par, k, 1]] != VOID:
            s = side[t, par, k]
            if s == LEFT:
                left = True
            elif s == RIGHT:
                right = True
    if left and right:
        return flow_step(owner, p, r, c, par, t, window, drop, extent, lead, nlead)
    if edge_vacant(owner, r, c, par, t, SW, lead, nlead) or edge_vacant(
        owner, r, c, par, t, SE, lead, nlead
    ):
        return FALL
    if left:
        roll = E
    elif right:
        roll = W
    else:  # on a grain under its centre: either side, the first by the parity of now + p
        roll = E if (now + p) % 2 == 0 else W
        if edge_vacant(owner, r, c, par, t, roll, lead, nlead):
            return roll
        roll = W if roll == E else E
    if edge_vacant(owner, r, c, par, t, roll, lead, nlead):
        return roll
    return STAY


@njit(**LEAF)
def start_moving(vdir, speed, p, step):
    """Set a resting particle going: FALL from speed 0, a one-cell roll (speed 1), or a
    surface-flow roll of ``n`` cells (speed ``n``, coded ``d + ROLL_CELLS * n`` by
    :func:`flow_step`)."""
    vdir[p] = step % ROLL_CELLS
    if step == FALL:
        speed[p] = 0
    elif step >= ROLL_CELLS:
        speed[p] = step // ROLL_CELLS
    else:
        speed[p] = 1


@njit(**LEAF)
def rebound_direction(ideal_turns, rng):
    """Rebound direction around the ideal one, ``ideal_turns`` in units of 60 degrees.

    On the lattice: the ideal direction with probability 1/2, each neighbouring one 1/4.
    Off the lattice: the two adjacent lattice directions, 1/2 each.
    """
    t = ideal_turns % float(N_DIRECTIONS)
    k0 = int(math.floor(t))
    frac = t - k0
    if frac < ON_LATTICE_TOL or frac > 1.0 - ON_LATTICE_TOL:
        k = (k0 + (1 if frac > 0.5 else 0)) % N_DIRECTIONS
        u = rand_below(rng, 4)
        if u < 2:
            return k
        if u == 2:
            return (k + 1) % N_DIRECTIONS
        return (k + N_DIRECTIONS - 1) % N_DIRECTIONS
    if rand_below(rng, 2) == 0:
        return k0 % N_DIRECTIONS
    return (k0 + 1) % N_DIRECTIONS


@njit(**LEAF)
def rebound_single(s, m_self, m_other, wall, d, restitution, friction, rng):
    """:func:`collide` for a single-cell particle, from the heaviest blocker's mass (``wall``:
    a wall blocks it); returns the new ``(direction, speed)`` with the same draws."""
    m_min = m_self if (wall or m_other >= m_self) else m_other
    new_speed = int(math.floor(s * restitution * m_min / m_self))
    if new_speed <= 0 or rand_unit(rng) < friction:
        return REST, 0
    if d == FALL:  # straight up is off the lattice: NE or NW
        return (NE if rand_below(rng, 2) == 0 else NW), new_speed
    k = (d + N_DIRECTIONS // 2) % N_DIRECTIONS  # head-on: straight back, or a neighbour
    u = rand_below(rng, 4)
    if u < 2:
        return k, new_speed
    if u == 2:
        return (k + 1) % N_DIRECTIONS, new_speed
    return (k + N_DIRECTIONS - 1) % N_DIRECTIONS, new_speed


@njit(**LEAF)
def blocker_speed(p, d, owner, centre, kind, vdir, speed, lead, nlead):
    """The fastest downward speed among the particles that block the downward move ``d``
    (FALL, SW or SE) of particle ``p``; 0 for any other move, or when walls and particles at
    rest or going up block it. A grain landing on a grain that falls with it hits it only at
    the difference of their speeds (:func:`collide`)."""
    if d != FALL and d != SW and d != SE:
        return 0
    r = centre[p, 0]
    c = centre[p, 1]
    par = r & 1
    t = kind[p]
    first = SW if d == FALL else d
    last = SE if d == FALL else d
    v = 0
    for e in range(first, last + 1):
        for k in range(nlead[t, par, e]):
            o = owner[r + lead[t, par, e, k, 0], c + lead[t, par, e, k, 1]]
            if o >= 0 and (vdir[o] == FALL or vdir[o] == SW or vdir[o] == SE) and speed[o] > v:
                v = speed[o]
    return v


@njit(**LEAF)
def collide_single(owner, kind, mass, rng, p, r, c, d, impact, restitution, friction):
    """:func:`collide` of a single-cell particle ``p`` at ``(r, c)`` hitting its blockers (SW
    and SE for FALL) at speed ``impact`` (its speed less :func:`blocker_speed`, at least 0);
    returns its new ``(direction, speed)``. Four arrays, not seven: each array handed to a
    helper costs the call a dozen words."""
    if d == FALL:
        o1 = owner[r - 1, c - 1 + (r & 1)]
        o2 = owner[r - 1, c + (r & 1)]
    else:
        nr, nc = neighbour(r, c, d)
        o1 = owner[nr, nc]
        o2 = VOID
    m1 = mass[kind[o1]] if o1 >= 0 else 0.0
    m2 = mass[kind[o2]] if o2 >= 0 else 0.0
    return rebound_single(impact, mass[kind[p]], max(m1, m2), o1 == WALL or o2 == WALL, d,
                          restitution, friction, rng)  # fmt: skip


@njit(inline="always", **LEAF)
def collide(p, d, owner, centre, kind, vdir, speed, rng, lead, nlead, ncells, mass,
            restitution, friction, v_block):  # fmt: skip
    """Velocity change of particle ``p`` whose move ``d`` (a direction or FALL) is blocked.

    Speed: ``floor(impact * restitution * min(m_self, m_other) / m_self)`` where ``m_other``
    is the heaviest particle among the blocking cells (a wall is infinitely heavy) and the
    impact speed is the particle's speed less ``v_block`` (:func:`blocker_speed`), at least 0.
    A speed of 0,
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
    new_speed = int(math.floor(max(speed[p] - v_block, 0) * restitution * m_min / m_self))
    if new_speed <= 0 or rand_unit(rng) < friction:
        vdir[p] = REST
        speed[p] = 0
        return
    incoming = DOWN_TURNS if d == FALL else float(d)
    if ncells[t] == 1:
        ideal = incoming + N_DIRECTIONS / 2.0  # head-on: straight back
    else:
        normal = math.atan2(sum_y * SQRT3_HALF, sum_x2 * 0.5) / THIRD_PI
        ideal = 2.0 * normal - incoming + N_DIRECTIONS / 2.0
    vdir[p] = rebound_direction(ideal, rng)
    speed[p] = new_speed


@njit(**LEAF)
def after_move(d, step, s, max_speed):
    """Direction and speed after a move: going down gains a unit of speed per row (up to
    ``max_speed``), going up or sideways loses one, and at zero the particle turns to FALL."""
    if step == DOWN2:
        return d, min(s + 2, max_speed)
    if d == FALL or d == SW or d == SE:
        return d, min(s + 1, max_speed)
    if s - 1 <= 0:
        return FALL, 0
    return d, s - 1


@njit(**LEAF)
def move_now(p, step, owner, centre, kind, vdir, speed, lead, nlead, trail, ntrail, max_speed):
    """Apply one move of a multi-cell particle ``p`` at once, with the speed rule."""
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
    vdir[p], speed[p] = after_move(vdir[p], step, speed[p], max_speed)


@njit(**LEAF)
def wake_around(owner, ncells, kind, awake, r, c):
    """Mark for a rest check the particles on the six neighbours of a vacated cell: those
    above it (NE, NW: their SW or SE step, their lower contacts), beside it (E, W: a roll) and
    below it (SE, SW: now on the surface, they may flow)."""
    for e in range(N_DIRECTIONS):
        er, ec = neighbour(r, c, e)
        o = owner[er, ec]
        if o >= 0:
            awake[o] = 1
