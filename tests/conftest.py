"""Shared fixtures: small scenarios, and one warm-up of the numba kernels per test session."""

from __future__ import annotations

import copy

import pytest

from seg_env import Simulation, load_scenario

#: A small mixed bed: fast enough for hypothesis, every species kind present.
SMALL_MIXED = {
    "name": "small_mixed",
    "container": {
        "width": 22,
        "height": 24,
        "headroom": 6,
        "profile": {"shape": "parabolic", "amplitude": 3, "edge_ratio": 0.34},
    },
    "particles": [
        {"species": "small", "count": 150},
        {"species": "medium", "count": 2},
        {"species": "large", "count": 1},
    ],
    "initial": {"method": "layered", "pour_rate": 6},
    "cycles": 20,
}


@pytest.fixture
def small_mixed() -> dict:
    """A fresh copy of the small mixed scenario mapping."""
    return copy.deepcopy(SMALL_MIXED)


@pytest.fixture(scope="session", autouse=True)
def warm_kernels() -> None:
    """Compile (or load from numba's cache) every kernel once, before any timed work."""
    sim = Simulation(load_scenario(copy.deepcopy(SMALL_MIXED)), seed=0)
    sim.run_cycle()
