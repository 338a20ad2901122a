"""Shared fixtures: small scenarios, and one warm-up of the numba kernels per test session."""

from __future__ import annotations

import copy
import os
import tempfile

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # pygame windows without a display
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
# the user folder (seg_env.resources.user_dir) of a test session is its own, never the user's
os.environ["SEG_ENV_HOME"] = tempfile.mkdtemp(prefix="seg_env_home_")

from helpers import SMALL_MIXED  # noqa: E402

from seg_env import Simulation, load_scenario  # noqa: E402


@pytest.fixture
def small_mixed() -> dict:
    """A fresh copy of the small mixed scenario mapping."""
    return copy.deepcopy(SMALL_MIXED)


@pytest.fixture(scope="session", autouse=True)
def warm_kernels() -> None:
    """Compile (or load from numba's cache) every kernel once, before any timed work."""
    sim = Simulation(load_scenario(copy.deepcopy(SMALL_MIXED)), seed=0)
    sim.run_cycle()
