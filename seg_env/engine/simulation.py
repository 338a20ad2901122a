"""`Simulation`: one lattice of a scenario, stepped cycle by cycle."""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from seg_env.codes import SPECIES_VOID, SPECIES_WALL, VOID, WALL
from seg_env.engine.state import (
    STATE_FIELDS,
    LatticeState,
    checked_state,
    initial_lattice,
    particle_species,
    tap,
)
from seg_env.scenario import Scenario, load_scenario


@dataclass(frozen=True)
class CycleStats:
    """What one tapping cycle did."""

    cycle: int  # cycles completed, this one included
    substeps: int  # sub-steps of the fall
    moves: int  # particle moves (one particle, one cell) during the fall
    at_rest: bool  # the bed reached rest (an absorbing state) before the sub-step cap
    lifted: int  # particles the lift moved
    rows_lost: int  # rows of lift cut back because the cells above were taken


class Simulation:
    """The cellular automaton of one container.

    >>> sim = Simulation(load_scenario("fig14_medium"), seed=0)   # doctest: +SKIP
    >>> stats = sim.run_cycle()               # the scenario's own lift profile
    >>> snap = sim.snapshot()
    """

    def __init__(
        self, scenario: Scenario | str | os.PathLike | Mapping[str, Any], seed: int = 0
    ) -> None:
        self.scenario: Scenario = load_scenario(scenario)
        self.seed = seed
        self._state, self._work = initial_lattice(self.scenario, seed)
        self._particle_species = particle_species(self.scenario)
        self._default_lift = np.ascontiguousarray(self.scenario.lift_profile(), np.int64)

    # ------------------------------------------------------------------ stepping

    @property
    def cycle(self) -> int:
        """Cycles run so far."""
        return int(self._state.counters[0])

    @property
    def width(self) -> int:
        """Inner columns."""
        return self.scenario.container.width

    def default_lift(self) -> np.ndarray:
        """The scenario's lift profile per inner column, rows (a copy)."""
        return self._default_lift.copy()

    def check_lift(self, lift: Any) -> np.ndarray:
        """``lift`` as an int64 array of one whole number of rows per inner column."""
        arr = np.asarray(lift)
        headroom = self.scenario.container.headroom
        if arr.shape != (self.width,):
            raise ValueError(f"lift: got shape {arr.shape}, expected ({self.width},)")
        if arr.dtype.kind not in "iuf" or arr.dtype == np.bool_:
            raise ValueError(f"lift: got dtype {arr.dtype}, expected integers")
        if arr.dtype.kind == "f" and not np.all(np.isfinite(arr) & (arr == np.round(arr))):
            raise ValueError(f"lift: got {arr.tolist()}, expected whole numbers of rows")
        if arr.min() < 0 or arr.max() > headroom:
            raise ValueError(
                f"lift: got values in [{arr.min()}, {arr.max()}], expected rows in "
                f"[0, {headroom}] (the headroom)"
            )
        return np.ascontiguousarray(arr, dtype=np.int64)

    def run_cycle(self, lift: Any = None) -> CycleStats:
        """Lift the bed by ``lift`` (rows per inner column; default: the scenario's profile),
        then let it fall until it rests, is quiet for K sub-steps, or the cap is hit."""
        lift = self._default_lift if lift is None else self.check_lift(lift)
        n, moves, at_rest, lifted, lost = tap(self._state, self._work, self.scenario.dynamics, lift)
        return CycleStats(
            cycle=self.cycle,
            substeps=n,
            moves=moves,
            at_rest=at_rest,
            lifted=lifted,
            rows_lost=lost,
        )

    def run(self, cycles: int, lift: Any = None) -> list[CycleStats]:
        """Run ``cycles`` cycles with one lift profile."""
        return [self.run_cycle(lift) for _ in range(cycles)]

    # ------------------------------------------------------------------ reading

    def snapshot(self) -> dict[str, Any]:
        """Copies of what the lattice shows: see :func:`snapshot_of`."""
        return snapshot_of(self._state.owner, self._state.centre, self._particle_species,
                           self.cycle)  # fmt: skip

    @property
    def state(self) -> LatticeState:
        """The live state arrays (read them; change them through set_state)."""
        return self._state

    def get_state(self) -> dict[str, np.ndarray]:
        """A copy of the exact state: restoring it continues the run bit for bit."""
        return {k: getattr(self._state, k).copy() for k in STATE_FIELDS}

    def set_state(self, state: Mapping[str, np.ndarray]) -> None:
        """Restore a state from :meth:`get_state` (of a simulation of the same scenario)."""
        arrays = checked_state(state, self._state)
        for key, value in arrays.items():  # in place: views into batched arrays stay valid
            np.copyto(getattr(self._state, key), value)
        self._work.fresh_stamp()


def snapshot_of(owner: np.ndarray, centre: np.ndarray, species_of: np.ndarray,
                cycle: int) -> dict[str, Any]:  # fmt: skip
    """Copies of what a lattice shows (grid arrays include walls; row 0 is the floor).

    - ``species`` (H, W) int16: -1 wall, 0 void, 1 small, 2 medium, 3 large, 4.. further;
    - ``particle_id`` (H, W) int32: the particle on each cell, -1 where none;
    - ``particle_species`` (N,) int32 and ``particle_centre`` (N, 2) int32 (grid row, col);
    - ``cycle`` int.
    """
    species = np.where(owner >= 0, species_of[np.maximum(owner, 0)], SPECIES_VOID)
    species = np.where(owner == WALL, SPECIES_WALL, species).astype(np.int16)
    return {
        "species": species,
        "particle_id": np.where(owner >= 0, owner, VOID).astype(np.int32),
        "particle_species": np.array(species_of, np.int32),
        "particle_centre": centre.copy(),
        "cycle": int(cycle),
    }
