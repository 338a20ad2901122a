"""`DemSimulation`: a scenario's bed as pymunk discs in a kinematic container, tapped."""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

try:
    import pymunk
    import pymunk.batch as batch
except ImportError as err:  # pragma: no cover - the optional extra is missing
    raise ImportError("seg_env.lab.dem needs pymunk: pip install 'seg_env[dem]'") from err

from seg_env.codes import SMALL
from seg_env.lab.dem.params import (
    D_LATTICE,
    G_MM,
    MAX_PACKING,
    ROW_MM,
    SMALL_DIAMETER,
    DemCycle,
    DemParams,
    DemPositions,
    intruder_diameter,
    lift_mm,
)
from seg_env.lab.dem.raster import lattice_to_mm, rasterise
from seg_env.scenario import Scenario, load_scenario

WALL_THICKNESS = 2.0  # mm, radius of the container's segments (thick: nothing tunnels)
POUR_GAP = 0.2  # mm between discs of the dilute column a bed is poured from
WALL_MARGIN = 10.0  # mm of side wall above the headroom (or the pour column)
HASH_CELL = 2.0  # mm, cell of pymunk's spatial hash (fastest of 1-3 mm for fig14_medium)
_FIELDS = batch.BodyFields.BODY_ID | batch.BodyFields.VELOCITY | batch.BodyFields.ANGULAR_VELOCITY
_POS = batch.BodyFields.BODY_ID | batch.BodyFields.POSITION


class DemSimulation:
    """Discs of one scenario in a container that is lifted, withdrawn and held still.

    >>> sim = DemSimulation("fig14_medium", seed=0)   # doctest: +SKIP
    >>> stats = sim.run_cycle(3)                      # a tap of 3 rows (2.47 mm)
    >>> snap = sim.snapshot()                         # the CA's snapshot format
    """

    def __init__(
        self,
        scenario: Scenario | str | os.PathLike | Mapping[str, Any],
        seed: int = 0,
        params: DemParams = DemParams(),  # noqa: B008 - frozen, so shared safely
        wall_friction: float | None = None,
    ) -> None:
        self.scenario: Scenario = load_scenario(scenario)
        if not isinstance(params, DemParams):
            raise ValueError(f"dem.params: got {params!r}, expected a DemParams")
        if wall_friction is not None:
            params = dataclasses.replace(params, wall_friction=wall_friction)
        self.params = params
        self.seed = seed
        self._rng = np.random.default_rng(seed)
        box = self.scenario.container
        self.width_mm = box.width / D_LATTICE  # 55 columns: 52.4 mm
        self.inner_height_mm = box.height * ROW_MM
        self.headroom_mm = box.headroom * ROW_MM
        self.species = np.concatenate(
            [np.full(g.count, g.species_id, np.int32) for g in self.scenario.particles]
        )
        self.radius = self._radii()
        self._check_fit()
        self._cycle = 0
        self._z = 0.0  # the container's height above its rest position, mm
        self.steps = 0  # pymunk steps in all
        self.sim_time = 0.0  # simulated seconds in all
        start = time.perf_counter()
        x, y = self._initial_positions()
        self._build_space(x, y)
        self.preparation = self._settle_bed(start)

    # ------------------------------------------------------------------ the bed

    def _radii(self) -> np.ndarray:
        spread = self.params.size_spread
        radius = np.empty(self.species.shape[0])
        at = 0
        for g in self.scenario.particles:
            if g.r2 == 0:
                radius[at : at + g.count] = (
                    0.5 * SMALL_DIAMETER * (1.0 + self._rng.uniform(-spread, spread, g.count))
                )
            else:
                radius[at : at + g.count] = 0.5 * intruder_diameter(g.cells)
            at += g.count
        return radius

    def _check_fit(self) -> None:
        src = f"{self.scenario.source}: "
        widest = int(np.argmax(self.radius))
        if 2.0 * self.radius[widest] >= self.width_mm:
            raise ValueError(
                f"{src}container.width: got {self.width_mm:.2f} mm, expected more than the "
                f"widest disc, {2.0 * self.radius[widest]:.2f} mm"
            )
        area = float(np.sum(np.pi * self.radius**2))
        room = self.width_mm * (self.inner_height_mm + self.headroom_mm)
        if area > MAX_PACKING * room:
            raise ValueError(
                f"{src}container: got {self.width_mm:.1f} x "
                f"{self.inner_height_mm + self.headroom_mm:.1f} mm (width x (height + "
                f"headroom)), expected room for {area:.0f} mm^2 of discs at a packing of "
                f"{MAX_PACKING} (at least {area / MAX_PACKING:.0f} mm^2)"
            )

    def _build_space(self, x: np.ndarray, y: np.ndarray) -> None:
        """The space: the container (its walls WALL_MARGIN above the headroom or the pour
        column, whichever is higher) and the discs at ``(x, y)`` mm."""
        p = self.params
        space = pymunk.Space()
        space.gravity = (0.0, -G_MM)
        space.iterations = p.iterations
        space.collision_slop = p.collision_slop
        self.space = space
        # pymunk mixes two shapes' coefficients by their product: give grains the square
        # root of the grain-grain value, and the container the rest of its own value.
        root_e = math.sqrt(p.restitution)
        root_u = math.sqrt(p.grain_friction)
        self.box = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        space.add(self.box)
        t, w = WALL_THICKNESS, self.width_mm
        top = max(self.inner_height_mm + self.headroom_mm, float(np.max(y + self.radius)))
        self.wall_top = top + WALL_MARGIN
        floor = pymunk.Segment(self.box, (-t, -t), (w + t, -t), t)
        left = pymunk.Segment(self.box, (-t, -t), (-t, self.wall_top), t)
        right = pymunk.Segment(self.box, (w + t, -t), (w + t, self.wall_top), t)
        # the lid (the CA's lattice has one above its headroom): only a disc thrown higher
        # than the walls meets it, as under a strong sine drive with glass's restitution
        lid = pymunk.Segment(self.box, (-t, self.wall_top + t), (w + t, self.wall_top + t), t)
        container = ((floor, p.floor_friction, 1), (left, p.wall_friction, 2),
                     (right, p.wall_friction, 2), (lid, p.wall_friction, 2))  # fmt: skip
        for shape, mu, kind in container:
            shape.elasticity = root_e
            shape.friction = mu / root_u if root_u > 0 else 0.0
            shape.collision_type = kind
        space.add(floor, left, right, lid)
        if root_u == 0.0 and (p.floor_friction > 0 or p.wall_friction > 0):
            for kind, mu in ((1, p.floor_friction), (2, p.wall_friction)):
                space.on_collision(kind, None, pre_solve=_set_friction(mu))
        self.bodies: list[pymunk.Body] = []
        mass = np.pi * self.radius**2
        self._mass = mass
        self._moment = 0.5 * mass * self.radius**2
        for r, m, i, u, v in zip(self.radius.tolist(), mass.tolist(), self._moment.tolist(),
                                 x.tolist(), y.tolist(), strict=True):  # fmt: skip
            body = pymunk.Body(m, i)
            body.position = (u, v)
            shape = pymunk.Circle(body, r)
            shape.elasticity = root_e
            shape.friction = root_u
            space.add(body, shape)
            self.bodies.append(body)
        self._index = {b.id: k for k, b in enumerate(self.bodies)}
        self._ids = np.zeros(0, np.uintp)
        self._perm = np.zeros(0, np.int64)
        self._buf = batch.Buffer()
        # at rest: mean kinetic energy per disc below that of a bare small disc at rest_speed
        self.rest_energy = 0.5 * (np.pi / 4.0) * SMALL_DIAMETER**2 * p.rest_speed**2
        # a uniform grid for the broad phase: half the cost of pymunk's default tree here
        space.use_spatial_hash(HASH_CELL, 10 * len(self.bodies) + 100)

    def _initial_positions(self) -> tuple[np.ndarray, np.ndarray]:
        """Centres, mm, of the bed before it settles: the scenario's lattice sites
        (``explicit``), intruders on the floor under a pour column (``layered``), or all
        discs in a pour column in a random order (``pour``)."""
        n = self.species.shape[0]
        method = self.scenario.initial.method
        x = np.zeros(n)
        y = np.zeros(n)
        if method == "explicit":
            grid = np.array([(r + 1, c + 1) for g in self.scenario.particles
                             for r, c in g.positions])  # fmt: skip
            return lattice_to_mm(grid)
        if method == "layered":
            base = self._lay_on_floor(np.flatnonzero(self.species != SMALL), x, y)
            to_pour = self._rng.permutation(np.flatnonzero(self.species == SMALL))
        else:
            base = 0.0
            to_pour = self._rng.permutation(n)
        if to_pour.size:
            self._pour_column(to_pour, base + POUR_GAP, x, y)
        return x, y

    def _settle_bed(self, start: float) -> DemCycle:
        """Let the placed discs fall through a drag (``pour_drag``) until at rest or
        ``pour_cap``, then hold without drag until at rest again (or ``pour_cap``)."""
        self.space.damping = math.exp(-self.params.pour_drag)
        self._hold(self.params.pour_cap)
        self.space.damping = 1.0
        held, rest, _, _ = self._hold(self.params.pour_cap)
        return DemCycle(0, self.sim_time, held, time.perf_counter() - start, rest, self.steps)

    def _lay_on_floor(self, ids: np.ndarray, x: np.ndarray, y: np.ndarray) -> float:
        """Intruders on the floor in layers, spread with equal gaps; returns the top, mm."""
        w = self.width_mm
        layers: list[list[int]] = [[]]
        for p in ids.tolist():
            used = sum(2.0 * self.radius[q] for q in layers[-1]) + 2.0 * self.radius[p]
            if layers[-1] and w - used < (len(layers[-1]) + 2) * SMALL_DIAMETER:
                layers.append([])
            layers[-1].append(p)
        base = 0.0
        for layer in layers:
            if not layer:
                continue
            diameters = [2.0 * self.radius[p] for p in layer]
            gap = (w - sum(diameters)) / (len(layer) + 1)
            left = 0.0
            for p, dia in zip(layer, diameters, strict=True):
                left += gap
                x[p], y[p] = left + 0.5 * dia, base + 0.5 * dia
                left += dia
            base += max(diameters) + POUR_GAP
        return base

    def _pour_column(self, ids: np.ndarray, base: float, x: np.ndarray, y: np.ndarray) -> None:
        """Discs ``ids`` (in pour order) at random x in rows of a dilute column above
        ``base`` mm: each takes the first of 20 random places in its row that is clear by
        POUR_GAP, else starts a new row."""
        w = self.width_mm
        row: list[tuple[float, float]] = []  # (x, radius) of the current row
        height = 0.0
        for p in ids.tolist():
            r = float(self.radius[p])
            placed = False
            for u in self._rng.uniform(r + POUR_GAP, w - r - POUR_GAP, 20).tolist():
                if all(abs(u - ox) >= r + orad + POUR_GAP for ox, orad in row):
                    placed = True
                    break
            if not placed:
                base += height + POUR_GAP
                row, height = [], 0.0
                u = float(self._rng.uniform(r + POUR_GAP, w - r - POUR_GAP))
            row.append((u, r))
            height = max(height, 2.0 * r)
            x[p], y[p] = u, base + r

    # ------------------------------------------------------------------ stepping

    def _step(self, n: int = 1) -> None:
        for _ in range(n):
            self.space.step(self.params.dt)
        self.steps += n
        self.sim_time += n * self.params.dt

    def _drive(self, z_of_t: Callable[[float], float], duration: float) -> int:
        """Move the container along ``z_of_t`` (mm above rest) for ``duration`` s; it ends
        exactly at ``z_of_t(duration)``, still. Returns the steps taken."""
        dt = self.params.dt
        n = max(1, math.ceil(duration / dt - 1e-9))
        z = self._z
        for k in range(1, n + 1):
            z_next = z_of_t(min(k * dt, duration))
            self.box.velocity = (0.0, (z_next - z) / dt)
            self._step()
            z = z_next
        self.box.velocity = (0.0, 0.0)
        self.box.position = (0.0, z)
        self._z = z
        return n

    def _hold(self, cap: float) -> tuple[float, bool, int, float]:
        """Hold the container still until the bed is at rest or ``cap`` s have passed:
        (seconds held, at rest, steps, mean kinetic energy per disc)."""
        k = self.params.check_every
        n_cap = max(1, math.ceil(cap / self.params.dt - 1e-9))
        steps = 0
        energy = math.inf
        while steps < n_cap:
            chunk = min(k, n_cap - steps)
            self._step(chunk)
            steps += chunk
            energy = self.kinetic_energy()
            if energy < self.rest_energy:
                return steps * self.params.dt, True, steps, energy
        return steps * self.params.dt, False, steps, energy

    def run_cycle(self, h: float) -> DemCycle:
        """One cycle of lift ``h`` rows (``lift_mm(h)`` = 0.825 h mm): in ``tap`` mode the
        container rises (ramped or rigidly), withdraws at ``withdraw_accel`` g, and is held
        still until the bed rests or ``hold_cap``; in ``sine`` mode it makes one period of
        ``z = A (1 - cos wt)``, ``2A = lift_mm(h)``, ``A w^2 = gamma g``, and no hold. ``h = 0``
        is the hold alone."""
        if isinstance(h, bool) or not isinstance(h, (int, float, np.integer, np.floating)) or \
                not 0 <= h < math.inf:  # fmt: skip
            raise ValueError(f"h: got {h!r}, expected a number of rows >= 0")
        p = self.params
        start = time.perf_counter()
        steps0, t0 = self.steps, self.sim_time
        lift = lift_mm(h)
        held, rest = 0.0, False
        if lift > 0 and p.mode == "sine":
            amp = 0.5 * lift
            omega = math.sqrt(p.gamma * G_MM / amp)
            self._drive(lambda t: amp * (1.0 - math.cos(omega * t)), 2.0 * math.pi / omega)
            self.box.position = (0.0, 0.0)
            self._z = 0.0
            rest = self.kinetic_energy() < self.rest_energy
        else:
            if lift > 0:
                self._lift(lift)
                a = p.withdraw_accel * G_MM
                self._drive(lambda t: lift - 0.5 * a * t * t, math.sqrt(2.0 * lift / a))
                self.box.position = (0.0, 0.0)
                self._z = 0.0
            held, rest, _, _ = self._hold(p.hold_cap)
        self._cycle += 1
        return DemCycle(self._cycle, self.sim_time - t0, held, time.perf_counter() - start,
                        rest, self.steps - steps0)  # fmt: skip

    def _lift(self, lift: float) -> None:
        p = self.params
        if p.lift == "rigid":  # the quasi-static limit: bed and container move as one
            self.box.position = (0.0, self._z + lift)
            for body in self.bodies:
                body.position = (body.position.x, body.position.y + lift)
            self._z += lift
            self.space.reindex_shapes_for_body(self.box)
            return
        a, v = p.lift_accel * G_MM, p.lift_speed
        z0 = self._z
        if lift <= v * v / a:  # accelerate, then brake
            ta = math.sqrt(lift / a)
            total, v = 2.0 * ta, a * ta
        else:  # accelerate, cruise at lift_speed, brake
            ta = v / a
            total = lift / v + ta

        def z_of_t(t: float) -> float:
            if t <= ta:
                return z0 + 0.5 * a * t * t
            if t >= total - ta:
                return z0 + lift - 0.5 * a * (total - t) ** 2
            return z0 + 0.5 * a * ta * ta + v * (t - ta)

        self._drive(z_of_t, total)

    def run(self, cycles: int, h: float) -> list[DemCycle]:
        """``cycles`` cycles of lift ``h``."""
        return [self.run_cycle(h) for _ in range(cycles)]

    # ------------------------------------------------------------------ reading

    @property
    def cycle(self) -> int:
        """Cycles run so far."""
        return self._cycle

    def _read(self, fields: Any) -> np.ndarray:
        """Records of every disc from pymunk's batch API, in particle-id order."""
        self._buf.clear()
        batch.get_space_bodies(self.space, fields, self._buf)
        ids = np.frombuffer(self._buf.int_buf(), np.uintp)
        if not np.array_equal(ids, self._ids):
            self._ids = ids.copy()
            where = [self._index.get(int(i), -1) for i in ids.tolist()]
            self._perm = np.argsort(np.array(where))[len(ids) - len(self.bodies) :]
        rec = np.frombuffer(self._buf.float_buf(), np.float64).reshape(len(ids), -1)
        return rec[self._perm]

    def kinetic_energy(self) -> float:
        """Mean kinetic energy per disc (translation and rotation), mass mm^2 x (mm/s)^2."""
        rec = self._read(_FIELDS)
        total = self._mass @ (rec[:, 0] ** 2 + rec[:, 1] ** 2) + self._moment @ rec[:, 2] ** 2
        return 0.5 * float(total) / len(self.bodies)

    def positions(self) -> DemPositions:
        """Centres (mm: x from the left wall's face, y from the floor's face), radii and
        species of every disc, in particle-id order."""
        rec = self._read(_POS)
        return DemPositions(rec[:, 0].copy(), rec[:, 1] - self._z, self.radius.copy(),
                            self.species.copy())  # fmt: skip

    def set_positions(self, x: Any, y: Any) -> None:
        """Put the discs' centres at ``(x, y)`` mm (particle-id order), at rest; no steps."""
        x = np.asarray(x, np.float64)
        y = np.asarray(y, np.float64)
        n = len(self.bodies)
        if x.shape != (n,) or y.shape != (n,):
            raise ValueError(f"positions: got shapes {x.shape}, {y.shape}, expected ({n},)")
        for body, u, v in zip(self.bodies, x.tolist(), (y + self._z).tolist(), strict=True):
            body.position = (u, v)
            body.velocity = (0.0, 0.0)
            body.angular_velocity = 0.0
            body.angle = 0.0
            self.space.reindex_shapes_for_body(body)

    def snapshot(self) -> dict[str, Any]:
        """The bed rasterised onto the scenario's lattice, in the format and grid of
        :meth:`seg_env.Simulation.snapshot` (:mod:`seg_env.lab.dem.raster` gives the rule)."""
        pos = self.positions()
        return rasterise(self.scenario, pos.x, pos.y, self._cycle)


def _set_friction(mu: float) -> Callable[..., None]:
    def pre_solve(arbiter: Any, space: Any, data: Any) -> None:
        arbiter.friction = mu

    return pre_solve
