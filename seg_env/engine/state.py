"""State arrays of one lattice, and how a scenario's initial bed is made.

Grid layout (``owner`` shape ``(1 + height + headroom + 1, width + 2)``): row 0 is the floor
wall, rows ``1 .. height`` the container's inner rows, then ``headroom`` empty rows, then a lid
row of wall cells that only bounds the array (lifts are validated to stay below it). Columns
0 and ``width + 1`` are the side walls. Inner cell ``(i, j)`` is grid cell ``(i + 1, j + 1)``.
Row indices increase upward.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from seg_env.codes import BUILTIN_SPECIES, FALL, REST, VOID, WALL
from seg_env.engine.args import kernel_args
from seg_env.engine.cycle import settle as settle_kernel
from seg_env.engine.cycle import tap_cycle
from seg_env.engine.pour import pour
from seg_env.engine.rng import PyStream, seed_stream
from seg_env.engine.templates import ShapeTables, shape_tables
from seg_env.scenario import Dynamics, Scenario

STATE_FIELDS = {  # name -> dtype of the arrays that make up a lattice's exact state
    "owner": np.int32,
    "centre": np.int32,
    "kind": np.int32,
    "vdir": np.int32,
    "speed": np.int32,
    "rng": np.uint64,
    "counters": np.int64,
}


@dataclass
class LatticeState:
    """The exact state of one lattice; every field is a C-ordered numpy array."""

    owner: np.ndarray  # (H, W) int32: particle id, VOID -1, WALL -2
    centre: np.ndarray  # (N, 2) int32: grid (row, col) of each centre; row -1 until placed
    kind: np.ndarray  # (N,) int32: species id - 1
    vdir: np.ndarray  # (N,) int32: 0..5 lattice direction, 6 REST, 7 FALL
    speed: np.ndarray  # (N,) int32: cells of flight
    rng: np.ndarray  # (1,) uint64: SplitMix64 state
    counters: np.ndarray  # (3,) int64: cycle, sub-step stamp, sub-steps in all

    def copy(self) -> LatticeState:
        return LatticeState(**{k: getattr(self, k).copy() for k in STATE_FIELDS})


def particle_species(scenario: Scenario) -> np.ndarray:
    """The species id of every particle, in id order, int32."""
    ids = [g.species_id for g in scenario.particles for _ in range(g.count)]
    return np.array(ids, np.int32)


def checked_state(state: Mapping[str, np.ndarray], like: LatticeState | Mapping[str, np.ndarray],
                  ) -> dict[str, np.ndarray]:  # fmt: skip
    """The arrays of ``state`` (from ``get_state``) after checking them against the lattice
    ``like`` (same fields, dtypes, shapes and species); a ValueError names what differs."""
    arrays = {}
    for key, dtype in STATE_FIELDS.items():
        if not isinstance(state, Mapping) or key not in state:
            raise ValueError(f"state: missing {key!r}, expected the keys {list(STATE_FIELDS)}")
        value = np.asarray(state[key])
        mine = like[key] if isinstance(like, Mapping) else getattr(like, key)
        if value.shape != mine.shape or value.dtype != dtype:
            raise ValueError(
                f"state[{key!r}]: got {value.dtype}{value.shape}, expected "
                f"{np.dtype(dtype)}{mine.shape} (this scenario)"
            )
        arrays[key] = value
    kind = like["kind"] if isinstance(like, Mapping) else like.kind
    if not np.array_equal(arrays["kind"], kind):
        raise ValueError("state['kind']: got other species, expected this scenario's")
    return arrays


def species_r2(scenario: Scenario) -> tuple[int, ...]:
    """Squared radius of every species id 1..max (the shape-table order)."""
    by_id = {sid: r2 for sid, r2 in BUILTIN_SPECIES.values()}
    for g in scenario.particles:
        by_id[g.species_id] = g.r2
    return tuple(by_id[i] for i in range(1, max(by_id) + 1))


def empty_lattice(scenario: Scenario, seed: int) -> LatticeState:
    """The walled, empty container with every particle listed but not yet placed."""
    box = scenario.container
    owner = np.full((box.height + box.headroom + 2, box.width + 2), VOID, np.int32)
    owner[0, :] = WALL
    owner[-1, :] = WALL
    owner[:, 0] = WALL
    owner[:, -1] = WALL
    kind = np.concatenate(
        [np.full(g.count, g.species_id - 1, np.int32) for g in scenario.particles]
    )
    n = kind.shape[0]
    return LatticeState(
        owner=owner,
        centre=np.full((n, 2), -1, np.int32),
        kind=kind,
        vdir=np.full(n, REST, np.int32),
        speed=np.zeros(n, np.int32),
        rng=seed_stream(seed),
        counters=np.zeros(3, np.int64),
    )


class Workspace:
    """Scratch arrays and shape tables that go with a lattice (not part of its state)."""

    def __init__(self, scenario: Scenario, state: LatticeState) -> None:
        self.tables: ShapeTables = shape_tables(species_r2(scenario))
        self.stamp = np.zeros(state.owner.shape, np.int64)
        n = state.kind.shape[0]
        self.active = np.zeros(n, np.int32)
        self.move = np.zeros(n, np.int32)
        self.order = np.zeros(n, np.int32)
        self.awake = np.ones(n, np.uint8)
        self.flags = np.zeros(n, np.uint8)  # rigid fall: per-particle bits, 0 between sub-steps

    def fresh_stamp(self) -> None:
        """Forget the claims of earlier sub-steps (after a state was set)."""
        self.stamp[:] = 0


def place(state: LatticeState, tables: ShapeTables, p: int, row: int, col: int, what: str) -> None:
    """Put particle ``p`` with its centre on grid cell ``(row, col)``; ValueError on overlap."""
    t = int(state.kind[p])
    par = row & 1
    offsets = tables.cells[t, par, : tables.ncells[t]]
    rows = offsets[:, 0] + row
    cols = offsets[:, 1] + col
    h, w = state.owner.shape
    if rows.min() < 1 or rows.max() > h - 2 or cols.min() < 1 or cols.max() > w - 2:
        raise ValueError(f"{what}: got {(row - 1, col - 1)}, expected a centre inside the box")
    if np.any(state.owner[rows, cols] != VOID):
        raise ValueError(f"{what}: got {(row - 1, col - 1)}, expected a free place (overlap)")
    state.owner[rows, cols] = p
    state.centre[p] = (row, col)
    state.vdir[p] = FALL
    state.speed[p] = 0


def floor_positions(scenario: Scenario, tables: ShapeTables, kinds: list[int]) -> list:
    """Inner (row, col) centres for particles of ``kinds`` laid on the floor.

    They fill layers from the floor up, in order; within a layer they are spread evenly with
    equal gaps, at least one free column between neighbours and from the walls.
    """
    width = scenario.container.width
    layers: list[list[int]] = [[]]
    used = 1
    for t in kinds:
        span = int(tables.extent[t, 1, 3] - tables.extent[t, 1, 2]) + 2
        if layers[-1] and used + span > width:
            layers.append([])
            used = 1
        layers[-1].append(t)
        used += span
    positions = []
    base = 0
    for layer in layers:
        spans = [int(tables.extent[t, 1, 3] - tables.extent[t, 1, 2]) + 1 for t in layer]
        gap = (width - sum(spans)) / (len(layer) + 1)
        left = 0.0
        for t, span in zip(layer, spans, strict=True):
            left += gap
            row = base - int(tables.extent[t, 0, 0])  # inner row of the centre
            lo_col = int(tables.extent[t, (row + 1) & 1, 2])  # its grid row is row + 1
            positions.append((row, int(left) - lo_col))
            left += span
        base += max(int(tables.extent[t, 1, 1] - tables.extent[t, 1, 0]) + 2 for t in layer)
    return positions


def settle(
    state: LatticeState, work: Workspace, dyn: Dynamics, quiet_substeps: int, max_substeps: int
) -> tuple[int, int, bool]:
    """Sub-steps until the bed rests (see :func:`cycle.settle`): (sub-steps, moves, at rest)."""
    n, moves, at_rest = settle_kernel(
        quiet_substeps, max_substeps, *kernel_args(state, work, work.tables, dyn)
    )
    return int(n), int(moves), bool(at_rest)


def tap(
    state: LatticeState, work: Workspace, dyn: Dynamics, lift: np.ndarray
) -> tuple[int, int, bool, int, int]:
    """One cycle (see :func:`cycle.tap_cycle`): (sub-steps, moves, at rest, lifted, rows lost)."""
    n, moves, at_rest, lifted, lost = tap_cycle(lift, *kernel_args(state, work, work.tables, dyn))
    return int(n), int(moves), bool(at_rest), int(lifted), int(lost)


def _settle(state: LatticeState, work: Workspace, scenario: Scenario, cap: int) -> bool:
    return settle(state, work, scenario.dynamics, cap, cap)[2]


def _pour(state: LatticeState, work: Workspace, scenario: Scenario, queue: np.ndarray) -> None:
    init = scenario.initial
    top_row = state.owner.shape[0] - 2
    _, placed = pour(
        queue.astype(np.int32), init.pour_rate, top_row, scenario.container.width,
        init.source_columns(scenario.container.width), init.max_substeps,
        *kernel_args(state, work, work.tables, scenario.dynamics),
    )  # fmt: skip
    if placed < queue.shape[0]:
        raise ValueError(
            f"{scenario.source}: particles: got {scenario.n_particles} particles, expected a bed "
            f"that fits: only {placed} of the {queue.shape[0]} to pour were poured in "
            f"{init.max_substeps} sub-steps"
        )


def _shuffled(state: LatticeState, ids: np.ndarray) -> np.ndarray:
    """``ids`` in a random order drawn from the lattice's own stream (Fisher-Yates)."""
    stream = PyStream(int(state.rng[0]))
    out = ids.copy()
    for i in range(len(out) - 1, 0, -1):
        j = stream.rand_below(i + 1)
        out[i], out[j] = out[j], out[i]
    state.rng[0] = np.uint64(stream.state)
    return out


def initial_lattice(scenario: Scenario, seed: int) -> tuple[LatticeState, Workspace]:
    """A lattice with the scenario's initial bed made and at rest."""
    state = empty_lattice(scenario, seed)
    work = Workspace(scenario, state)
    cap = scenario.initial.max_substeps
    starts = np.cumsum([0] + [g.count for g in scenario.particles])
    method = scenario.initial.method
    to_pour: list[int] = []
    placements = []  # (particle id, inner row, inner col, field name)
    floor_ids: list[int] = []
    for gi, g in enumerate(scenario.particles):
        ids = list(range(starts[gi], starts[gi + 1]))
        if method == "explicit":
            for j, (p, (row, col)) in enumerate(zip(ids, g.positions, strict=True)):
                placements.append((p, row, col, f"particles[{gi}].positions[{j}]"))
        elif method == "layered" and g.r2 > 0:
            floor_ids.extend(ids)
        else:
            to_pour.extend(ids)
    if floor_ids:
        kinds = [int(state.kind[p]) for p in floor_ids]
        for p, (row, col) in zip(
            floor_ids, floor_positions(scenario, work.tables, kinds), strict=True
        ):
            placements.append((p, row, col, "particles (layered on the floor)"))
    for p, row, col, what in placements:
        place(state, work.tables, p, row + 1, col + 1, f"{scenario.source}: {what}")
    if method != "pour" and not _settle(state, work, scenario, cap):
        raise ValueError(
            f"{scenario.source}: initial.max_substeps: got {cap}, expected enough sub-steps "
            "for the placed particles to settle"
        )
    if to_pour:
        queue = np.array(to_pour, np.int32)
        if method == "pour":
            queue = _shuffled(state, queue)
        _pour(state, work, scenario, queue)
        if not _settle(state, work, scenario, cap):
            raise ValueError(
                f"{scenario.source}: initial.max_substeps: got {cap}, expected enough "
                "sub-steps for the poured bed to settle"
            )
    return state, work
