"""A slow, obvious pure-Python version of the sub-steps, the support rule and the lift, for
testing the kernels.

It keeps each particle as a set of cells, computes disks, moves and contacts from the lattice
geometry directly (no lookup tables), and draws from the same SplitMix64 stream in the same
order.
"""

from __future__ import annotations

import heapq
import itertools
import math

import numpy as np

from seg_env.codes import (
    DOWN2,
    DOWN_TURNS,
    FALL,
    N_DIRECTIONS,
    NE,
    NW,
    REST,
    ROLL_CELLS,
    SE,
    SW,
    VOID,
    WALL,
    E,
    W,
)
from seg_env.engine.args import repose_window
from seg_env.engine.rng import PyStream
from seg_env.engine.state import LatticeState
from seg_env.lattice import AXIAL_STEPS, disk_axial, translate

STAY = -1


class ReferenceLattice:
    """Python objects built from a :class:`LatticeState`; :meth:`to_state` converts back."""

    def __init__(self, state: LatticeState, r2: tuple[int, ...], restitution: float,
                 friction: float, max_speed: int, angle_of_repose: float,
                 intruder_lag: float = 0.0) -> None:  # fmt: skip
        self.height, self.width = state.owner.shape
        self.walls = {tuple(c) for c in np.argwhere(state.owner == WALL).tolist()}
        self.r2 = r2
        self.kind = [int(k) for k in state.kind]
        self.centre = [tuple(int(v) for v in c) for c in state.centre]
        self.vdir = [int(v) for v in state.vdir]
        self.speed = [int(v) for v in state.speed]
        self.stream = PyStream(int(state.rng[0]))
        self.counters = [int(v) for v in state.counters]
        self.restitution = restitution
        self.friction = friction
        self.max_speed = max_speed
        self.intruder_lag = intruder_lag
        self.flow_window, self.flow_drop = repose_window(angle_of_repose)
        self.occupant: dict[tuple[int, int], int] = {}
        for p, c in enumerate(self.centre):
            if c[0] >= 0:
                for cell in self.cells_at(p, c):
                    self.occupant[cell] = p

    # geometry -------------------------------------------------------------------------------
    def cells_at(self, p: int, centre: tuple[int, int]) -> set[tuple[int, int]]:
        return {translate(centre[0], centre[1], int(a), int(b)) for a, b in
                disk_axial(self.r2[self.kind[p]])}  # fmt: skip

    def stepped(self, centre: tuple[int, int], d: int) -> tuple[int, int]:
        a, b = AXIAL_STEPS[d]
        return translate(centre[0], centre[1], int(a), int(b))

    def entered(self, p: int, d: int) -> set[tuple[int, int]]:
        here = self.cells_at(p, self.centre[p])
        return self.cells_at(p, self.stepped(self.centre[p], d)) - here

    def blocked_by(self, cell: tuple[int, int]) -> int:
        if cell in self.walls:
            return WALL
        return self.occupant.get(cell, VOID)

    def free(self, p: int, d: int) -> bool:
        return all(self.blocked_by(c) == VOID for c in self.entered(p, d))

    def x2(self, cell: tuple[int, int]) -> int:
        """Twice the physical x of a cell."""
        return 2 * cell[1] + (cell[0] & 1)

    def rest_step(self, p: int, now: int, flow: bool = True) -> int:
        """STAY, FALL, a roll E / W, or (``flow``) a surface-flow roll: held on both sides of
        the centre line by the cells below the centre row that an SW or SE step enters."""
        row = self.centre[p][0]
        x0 = self.x2(self.centre[p])
        below = {c for d in (SW, SE) for c in self.entered(p, d) if c[0] < row}
        held = [self.x2(c) - x0 for c in below if self.blocked_by(c) != VOID]
        if any(x < 0 for x in held) and any(x > 0 for x in held):
            return self.flow_step(p) if flow else STAY
        if self.free(p, SW) or self.free(p, SE):
            return FALL
        if len(disk_axial(self.r2[self.kind[p]])) == 1:
            return STAY  # (a single cell held on both sides is caught above)
        if any(x < 0 for x in held):
            sides = [E]
        elif any(x > 0 for x in held):
            sides = [W]
        else:
            sides = [E, W] if (now + p) % 2 == 0 else [W, E]
        return next((d for d in sides if self.free(p, d)), STAY)

    def flow_step(self, p: int) -> int:
        """Surface flow of a supported particle: a roll E (W) with its NE (NW) step free
        toward a side where, ``k = min(W, columns to the wall)`` columns beyond its edge, the
        surface lies more than ``(k * d) // W`` rows below its lowest cell, of the fewest
        cells (up to W) after which it falls (coded E or W plus ROLL_CELLS per cell); with
        both sides, toward the steeper (drop / k), East on a tie when ``p``
        is even."""
        if self.flow_window == 0:
            return STAY
        cells = self.cells_at(p, self.centre[p])
        low = min(r for r, _ in cells)
        inner = self.width - 2
        slope = {}
        col0 = self.centre[p][1]
        half = min(max(c for _, c in cells) - col0, col0 - min(c for _, c in cells))
        for d, up, edge, sign in ((E, NE, col0 + half, 1), (W, NW, col0 - half, -1)):
            k = min(self.flow_window, inner - edge if sign > 0 else edge - 1)
            if k <= 0 or not self.free(p, up):
                continue
            par = self.centre[p][0] & 1
            depth = 0
            while True:  # other-parity rows: the cell half a width nearer the particle
                row = low - depth
                col = edge + sign * k
                if (row & 1) != par and ((sign > 0 and par == 0) or (sign < 0 and par == 1)):
                    col -= sign
                if self.blocked_by((row, col)) != VOID:
                    break
                depth += 1
            reach = self.roll_reach(p, d)
            if depth > (k * self.flow_drop) // self.flow_window and reach > 0:
                slope[d] = (depth, k, reach)
        if not slope:
            return STAY
        if len(slope) == 2:
            (de, ke, _), (dw, kw, _) = slope[E], slope[W]
            d = E if de * kw > dw * ke or (de * kw == dw * ke and p % 2 == 0) else W
        else:
            d = next(iter(slope))
        return d + ROLL_CELLS * slope[d][2]

    def roll_reach(self, p: int, d: int) -> int:
        """The fewest cells (up to W) of a free roll ``d`` after which ``p``'s
        downhill diagonal (SE after E, SW after W) holds only VOID or its own cells; 0."""
        here = self.cells_at(p, self.centre[p])
        at = self.centre[p]
        for n in range(1, self.flow_window + 1):
            nxt = self.stepped(at, d)
            if any(self.blocked_by(c) not in (VOID, p) for c in self.cells_at(p, nxt) - here):
                return 0
            at, here = nxt, here | self.cells_at(p, nxt)
            there = self.cells_at(p, at)
            down = self.cells_at(p, self.stepped(at, SE if d == E else SW)) - there
            if all(self.blocked_by(c) in (VOID, p) for c in down):
                return n
        return 0

    def start(self, p: int, step: int) -> None:
        """Set ``p`` going: FALL at speed 0, a roll of one cell, or a flow roll of
        ``step // ROLL_CELLS`` cells."""
        self.vdir[p] = step % ROLL_CELLS
        self.speed[p] = 0 if step == FALL else max(1, step // ROLL_CELLS)

    def can_drop(self, p: int) -> bool:
        """Two rows straight down: new cells VOID, the cells of the SW and SE steps it passes
        VOID or wall, and not through the floor."""
        if self.lowest(p) < 2:
            return False
        passed = self.entered(p, SW) | self.entered(p, SE)
        return self.free(p, DOWN2) and all(self.blocked_by(c) in (VOID, WALL) for c in passed)

    # rules ----------------------------------------------------------------------------------
    def rebound(self, ideal: float) -> int:
        t = ideal % float(N_DIRECTIONS)
        k0 = math.floor(t)
        frac = t - k0
        if frac < 1e-6 or frac > 1.0 - 1e-6:
            k = (k0 + (1 if frac > 0.5 else 0)) % N_DIRECTIONS
            u = self.stream.rand_below(4)
            n = N_DIRECTIONS
            return k if u < 2 else ((k + 1) % n if u == 2 else (k + n - 1) % n)
        return k0 % N_DIRECTIONS if self.stream.rand_below(2) == 0 else (k0 + 1) % N_DIRECTIONS

    def blocker_speed(self, p: int, d: int) -> int:
        """The fastest downward speed among the particles blocking a downward move."""
        if d not in (FALL, SW, SE):
            return 0
        cells = [c for e in ((SW, SE) if d == FALL else (d,)) for c in self.entered(p, e)]
        owners = [self.blocked_by(c) for c in cells]
        return max([self.speed[o] for o in owners if o >= 0 and self.vdir[o] in (FALL, SW, SE)],
                   default=0)  # fmt: skip

    def collide(self, p: int, d: int, v_block: int | None = None) -> None:
        """Rebound off the blockers; the impact speed is the speed less the blockers' downward
        speed (``v_block``, from the current state when not given)."""
        if v_block is None:
            v_block = self.blocker_speed(p, d)
        mass = [len(disk_axial(r)) for r in self.r2]
        m_self = mass[self.kind[p]]
        row, col = self.centre[p]
        blockers = []
        for e in (SW, SE) if d == FALL else (d,):
            blockers += [(c, self.blocked_by(c)) for c in self.entered(p, e)]
        blockers = [(c, o) for c, o in blockers if o != VOID]
        wall = any(o == WALL for _, o in blockers)
        m_other = max([mass[self.kind[o]] for _, o in blockers if o >= 0], default=0.0)
        m_min = m_self if (wall or m_other >= m_self) else m_other
        impact = max(self.speed[p] - v_block, 0)
        new_speed = int(math.floor(impact * self.restitution * m_min / m_self))
        if new_speed <= 0 or self.stream.rand_unit() < self.friction:
            self.vdir[p], self.speed[p] = REST, 0
            return
        incoming = DOWN_TURNS if d == FALL else float(d)
        if mass[self.kind[p]] == 1:
            ideal = incoming + N_DIRECTIONS / 2.0
        else:
            # physical offsets (x doubled, y in rows) of the blocking cells from the centre
            x2 = sum(2 * (c[1] - col) + (c[0] & 1) - (row & 1) for c, _ in blockers)
            y = sum(c[0] - row for c, _ in blockers)
            normal = math.atan2(y * (math.sqrt(3.0) / 2.0), x2 * 0.5) / (math.pi / 3.0)
            ideal = 2.0 * normal - incoming + N_DIRECTIONS / 2.0
        self.vdir[p], self.speed[p] = self.rebound(ideal), new_speed

    def substep(self, drops: bool = False) -> tuple[int, int]:
        """The synchronous update; ``drops``: ``synchronous_drop``, where FALL is first the
        drop of two rows when its way is open, claiming its new cells."""
        self.counters[1] += 1
        active = []
        for p in range(len(self.centre)):
            if self.centre[p][0] < 0:
                continue
            if self.vdir[p] == REST:
                step = self.rest_step(p, self.counters[1])
                if step == STAY:
                    continue
                self.start(p, step)
            active.append(p)
        for i in range(len(active) - 1, 0, -1):
            j = self.stream.rand_below(i + 1)
            active[i], active[j] = active[j], active[i]
        claimed: set[tuple[int, int]] = set()
        moves = []
        for p in active:
            d = self.vdir[p]
            if d == FALL:
                sw, se = self.free(p, SW), self.free(p, SE)
                if drops and self.can_drop(p):
                    step = DOWN2
                elif sw and se:
                    step = SW if self.stream.rand_below(2) == 0 else SE
                elif sw or se:
                    step = SW if sw else SE
                else:
                    self.collide(p, d)
                    continue
            elif self.free(p, d):
                step = d
            else:
                self.collide(p, d)
                continue
            cells = self.entered(p, step)
            if not cells & claimed:
                claimed |= cells
                moves.append((p, step))
        for p, step in moves:
            self._apply(p, step)
        self.counters[2] += 1
        return len(active), len(moves)

    def fall_step(self, p: int, closed: set[tuple[int, int]] = frozenset()) -> int:
        """The rigid fall's move of a FALL particle, or -1 when it has landed; ``closed``:
        cells it may not enter or pass (``unzip``'s cells left in this sub-step)."""

        def open_(d: int) -> bool:  # no cell of the move is closed
            return not closed or not self.entered(p, d) & closed

        sw = self.free(p, SW) and open_(SW)
        se = self.free(p, SE) and open_(SE)
        if self.can_drop(p) and open_(DOWN2) and open_(SW) and open_(SE):
            return DOWN2
        if sw and se:
            return SW if self.stream.rand_below(2) == 0 else SE
        if sw or se:
            return SW if sw else SE
        return -1

    def step(self, fall: str) -> tuple[int, int]:
        """One sub-step of ``dynamics.fall``'s update."""
        if fall in ("synchronous", "synchronous_drop"):
            return self.substep(drops=fall == "synchronous_drop")
        return self.substep_rigid(lowest_first=fall == "lowest_first", unzip=fall == "unzip")

    def substep_rigid(self, lowest_first: bool = False, unzip: bool = False) -> tuple[int, int]:
        """The ``rigid`` fall: one at a time, lowest first, from a queue keyed by (pass, lowest
        row, order of queueing); a move queues the particles beside the cells it left.
        ``lowest_first``: one pass, so the lowest queued particle always goes next.
        ``unzip``: a particle that leaves rest in this sub-step may not enter (or pass) the
        cells left in it."""
        self.counters[1] += 1
        now = self.counters[1]
        candidates = []
        for p in range(len(self.centre)):
            if self.centre[p][0] < 0:
                continue
            if self.vdir[p] == REST:
                step = self.rest_step(p, now)
                if step == STAY:
                    continue
                if step >= ROLL_CELLS:  # a flow roll starts at gathering
                    self.start(p, step)
            candidates.append(p)
        if not candidates:
            self.counters[2] += 1
            return 0, 0
        for i in range(len(candidates) - 1, 0, -1):
            j = self.stream.rand_below(i + 1)
            candidates[i], candidates[j] = candidates[j], candidates[i]
        queue: list[tuple[int, int, int, int]] = []
        queued: set[int] = set()
        arrival = itertools.count()

        def push(q: int, pass_: int) -> None:
            heapq.heappush(queue, (pass_, self.lowest(q), next(arrival), q))
            queued.add(q)

        for p in candidates:
            push(p, 0)
        moved: set[int] = set()
        visited: list[int] = []
        started: set[int] = set()  # left rest in this sub-step's queue
        vacated: set[tuple[int, int]] = set()  # cells left in this sub-step
        while queue:
            pass_, row, _, p = heapq.heappop(queue)
            queued.discard(p)
            if p not in visited:
                visited.append(p)
            if self.vdir[p] == REST:
                go = self.rest_step(p, now, flow=False)  # flows start only at gathering
                if go == STAY:
                    continue
                self.start(p, go)
                started.add(p)
            closed = vacated if unzip and p in started else frozenset()
            d = self.vdir[p]
            if d == FALL:
                step = self.fall_step(p, closed)
                if step < 0:
                    continue
                if (self.intruder_lag > 0 and len(disk_axial(self.r2[self.kind[p]])) > 1
                        and self.stream.rand_unit() < self.intruder_lag):  # fmt: skip
                    moved.add(p)  # it lags: a sub-step of flight held where it is
                    continue
            elif self.free(p, d) and (not closed or not self.entered(p, d) & closed):
                step = d
            else:
                continue
            left = self.cells_at(p, self.centre[p])
            self._apply(p, step)
            moved.add(p)
            left -= self.cells_at(p, self.centre[p])
            if unzip:
                vacated |= left
            touching = {self.blocked_by(self.stepped(cell, e)) for cell in left
                        for e in range(N_DIRECTIONS)}  # fmt: skip
            for q in sorted(o for o in touching if o >= 0 and o != p and o not in moved
                            and o not in queued):  # fmt: skip
                push(q, pass_ if (self.lowest(q) >= row or lowest_first) else pass_ + 1)
        active = len(moved)
        before = {p: self.blocker_speed(p, self.vdir[p]) for p in visited
                  if p not in moved and self.vdir[p] != REST}  # fmt: skip
        for p in visited:
            if p in moved or self.vdir[p] == REST:
                continue
            active += 1
            if self.vdir[p] == FALL and self.speed[p] == 0:
                self.vdir[p] = REST
            else:
                self.collide(p, self.vdir[p], before[p])
        self.counters[2] += 1
        return active, len(moved)

    def lowest(self, p: int) -> int:
        return min(r for r, _ in self.cells_at(p, self.centre[p]))

    def _apply(self, p: int, step: int) -> None:
        for c in self.cells_at(p, self.centre[p]):
            del self.occupant[c]
        self.centre[p] = self.stepped(self.centre[p], step)
        for c in self.cells_at(p, self.centre[p]):
            self.occupant[c] = p
        if step == DOWN2:
            self.speed[p] = min(self.speed[p] + 2, self.max_speed)
        elif self.vdir[p] in (FALL, SW, SE):
            self.speed[p] = min(self.speed[p] + 1, self.max_speed)
        else:
            self.speed[p] -= 1
            if self.speed[p] <= 0:
                self.vdir[p], self.speed[p] = FALL, 0

    def lift(self, lift: np.ndarray) -> None:
        """Every lift made even, ``2 * floor(L / 2 + u)`` with one draw ``u`` when some lift is
        odd; then in passes from the top down (lowest row, highest first; ties by id), each
        particle raised straight up: at once where its cells are free, after the particles in
        its way have moved where they have not, cut back two rows at a time where a lifted
        particle, a wall or the lid is in its way (or when a pass moves nothing)."""
        lift = [int(v) for v in lift]
        if any(v % 2 for v in lift):
            u = self.stream.rand_unit()
            lift = [2 * math.floor(v / 2.0 + u) for v in lift]
        placed = [p for p in range(len(self.centre)) if self.centre[p][0] >= 0]
        lowest = {p: self.lowest(p) for p in placed}
        order = sorted(placed, key=lambda q: (-lowest[q], q))
        pending = set(order)

        def target_cells(p: int, rows: int) -> tuple[tuple[int, int], set] | None:
            target = translate(self.centre[p][0], self.centre[p][1], -(rows // 2), rows)
            cells = self.cells_at(p, target)
            return None if any(r >= self.height for r, _ in cells) else (target, cells)

        def move(p: int, target: tuple[int, int], cells: set) -> None:
            for c in self.cells_at(p, self.centre[p]):
                del self.occupant[c]
            for c in cells:
                self.occupant[c] = p
            self.centre[p] = target
            self.vdir[p], self.speed[p] = REST, 0

        waiting_ends = False
        while pending:
            progress = False
            for p in order:
                if p not in pending:
                    continue
                want = lift[self.centre[p][1] - 1]
                first = want
                if want > 0 and not waiting_ends:
                    first = want - 2
                    aim = target_cells(p, want)
                    if aim is not None:
                        blockers = {self.blocked_by(c) for c in aim[1]} - {VOID, p}
                        if not blockers:
                            move(p, *aim)
                            pending.discard(p)
                            progress = True
                            continue
                        if all(q >= 0 and q in pending for q in blockers):
                            continue  # wait for the particles in the way
                for rows in range(first, 0, -2):  # cut back, two rows at a time
                    aim = target_cells(p, rows)
                    if aim is not None and all(self.blocked_by(c) in (VOID, p) for c in aim[1]):
                        move(p, *aim)
                        break
                pending.discard(p)
                progress = True
            if not progress:
                waiting_ends = True

    def pour(
        self,
        queue: list[int],
        rate: int,
        top_row: int,
        inner_width: int,
        source: tuple[int, int],
        max_substeps: int,
        fall: str,
    ) -> tuple[int, int]:
        """Drop ``queue``'s particles from the top, ``rate`` per sub-step, until all rest: the
        top cell on ``top_row`` or the row under it (one draw), the centre in a column of the
        source (inner, 0-based ``(first, last)``) where the disk fits between the walls (one
        draw); a drop onto a taken cell waits for the next sub-step."""
        placed = n = 0
        while n < max_substeps:
            for _ in range(rate):
                if placed >= len(queue):
                    break
                p = queue[placed]
                start = top_row - self.stream.rand_below(2)
                reach = max(int(b) for _, b in disk_axial(self.r2[self.kind[p]]))
                row = start - reach
                cols = [c for _, c in self.cells_at(p, (row, 0))]
                lo = max(1 - min(cols), source[0] + 1)
                hi = max(min(inner_width - max(cols), source[1] + 1), lo)
                col = lo + self.stream.rand_below(hi - lo + 1)
                cells = self.cells_at(p, (row, col))
                if any(self.blocked_by(c) != VOID for c in cells):
                    break
                for c in cells:
                    self.occupant[c] = p
                self.centre[p] = (row, col)
                self.vdir[p], self.speed[p] = FALL, 0
                placed += 1
            active, _ = self.step(fall)
            n += 1
            if placed >= len(queue) and active == 0:
                break
        return n, placed

    def to_state(self) -> LatticeState:
        owner = np.full((self.height, self.width), VOID, np.int32)
        for r, c in self.walls:
            owner[r, c] = WALL
        for (r, c), p in self.occupant.items():
            owner[r, c] = p
        return LatticeState(
            owner=owner,
            centre=np.array(self.centre, np.int32).reshape(-1, 2),
            kind=np.array(self.kind, np.int32),
            vdir=np.array(self.vdir, np.int32),
            speed=np.array(self.speed, np.int32),
            rng=np.array([self.stream.state], np.uint64),
            counters=np.array(self.counters, np.int64),
        )
