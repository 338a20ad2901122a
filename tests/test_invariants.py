"""Particles are never created, destroyed or overlapped, whatever the lift profile (on test
seeds, seg_env.lab.seeds)."""

import copy

import numpy as np
import pytest
from helpers import SMALL_MIXED, check_invariants, reference_counts
from hypothesis import given, settings
from hypothesis import strategies as st

from seg_env import Simulation, load_scenario
from seg_env.scenario import FALL_MODES

WIDTH = SMALL_MIXED["container"]["width"]
HEADROOM = SMALL_MIXED["container"]["headroom"]
_START = {}


def start(seed: int) -> Simulation:
    """A settled small mixed bed (the initial beds are cached per seed)."""
    if seed not in _START:
        _START[seed] = Simulation(load_scenario(SMALL_MIXED), seed=seed)
    return copy.deepcopy(_START[seed])


lift_profiles = st.one_of(
    st.lists(st.integers(0, HEADROOM), min_size=WIDTH, max_size=WIDTH),
    st.sampled_from(
        [
            [HEADROOM] * WIDTH,  # everything as high as allowed
            [0] * WIDTH,
            [HEADROOM, 0] * (WIDTH // 2),  # alternating columns
            [0] * (WIDTH // 2) + [HEADROOM] * (WIDTH - WIDTH // 2),  # a step
            [1] * WIDTH,  # odd lifts are rounded to even ones at random
            [3] * WIDTH,
        ]
    ),
)


@settings(deadline=None, max_examples=60)
@given(seed=st.integers(1000, 1007), profiles=st.lists(lift_profiles, min_size=1, max_size=6))
def test_invariants_hold_after_every_cycle(seed, profiles):
    sim = start(seed)
    walls, cells = reference_counts(sim)
    check_invariants(sim, walls, cells)
    for lift in profiles:
        sim.run_cycle(np.array(lift))
        check_invariants(sim, walls, cells)


def test_invariants_over_a_long_run_of_the_paper_scenario():
    sim = Simulation("fig15_large", seed=1003)
    walls, cells = reference_counts(sim)
    rng = np.random.default_rng(0)
    for k in range(60):
        lift = rng.integers(0, sim.scenario.container.headroom + 1, sim.width) if k % 2 else None
        sim.run_cycle(lift)
        check_invariants(sim, walls, cells)


@pytest.mark.parametrize("fall", FALL_MODES)
@settings(deadline=None, max_examples=8)
@given(seed=st.integers(1000, 1003), profiles=st.lists(lift_profiles, min_size=1, max_size=5))
def test_invariants_hold_with_every_fall(fall, seed, profiles):
    data = copy.deepcopy(SMALL_MIXED)
    data["dynamics"] = {"fall": fall}
    sim = Simulation(load_scenario(data), seed=seed)
    walls, cells = reference_counts(sim)
    check_invariants(sim, walls, cells)
    for lift in profiles:
        stats = sim.run_cycle(np.array(lift))
        check_invariants(sim, walls, cells)
        assert stats.substeps < sim.scenario.dynamics.max_substeps
