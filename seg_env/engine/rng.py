"""The per-lattice random stream: SplitMix64, a counter-based generator with one uint64 state.

Each lattice keeps its state in a ``(1,)`` uint64 array inside its state arrays, so a run is
bit-exact, many lattices can be stepped in one parallel call, and :class:`PyStream` (pure
Python, used by the reference implementation) draws exactly the same numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from seg_env.engine.jit import LEAF

GOLDEN = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
MASK = (1 << 64) - 1
UNIT = 1.0 / 9007199254740992.0  # 2**-53


def mix64(z: int) -> int:
    """SplitMix64's output function on a Python int."""
    z &= MASK
    z = ((z ^ (z >> 30)) * MIX1) & MASK
    z = ((z ^ (z >> 27)) * MIX2) & MASK
    return z ^ (z >> 31)


def seed_stream(seed: int, lattice: int = 0) -> np.ndarray:
    """Initial ``(1,)`` uint64 state of lattice number ``lattice`` of a run seeded ``seed``."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: got {seed!r}, expected a non-negative integer")
    return np.array([mix64(mix64(int(seed)) ^ mix64(GOLDEN * (int(lattice) + 1)))], np.uint64)


FORK = 0xD1B54A32D192ED03  # salt of forked streams


def _mix64_array(z: np.ndarray) -> np.ndarray:
    """:func:`mix64` of every element of a uint64 array (wrapping arithmetic)."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(MIX1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(MIX2)
    return z ^ (z >> np.uint64(31))


def fork_streams(source: int | np.integer, lattices: np.ndarray) -> np.ndarray:
    """Fresh stream states for the lattices numbered ``lattices``, derived from the state
    ``source`` of the stream they are forked from (uint64 ``(len(lattices),)``): the same
    source and index always give the same stream, different indices different ones."""
    index = np.asarray(lattices, np.uint64) + np.uint64(1)
    salted = np.uint64(mix64(int(source) ^ FORK))
    return _mix64_array(salted ^ _mix64_array(index * np.uint64(GOLDEN)))


@njit(**LEAF)
def next_u64(rng: np.ndarray) -> np.uint64:
    """Advance the stream and return 64 random bits."""
    s = rng[0] + np.uint64(GOLDEN)
    rng[0] = s
    z = (s ^ (s >> np.uint64(30))) * np.uint64(MIX1)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(MIX2)
    return z ^ (z >> np.uint64(31))


@njit(**LEAF)
def rand_below(rng: np.ndarray, n: int) -> int:
    """An integer in ``[0, n)`` (multiply-shift on the high 32 bits; n < 2**32)."""
    return np.int64(((next_u64(rng) >> np.uint64(32)) * np.uint64(n)) >> np.uint64(32))


@njit(**LEAF)
def rand_unit(rng: np.ndarray) -> float:
    """A float in ``[0, 1)`` with 53 random bits."""
    return np.float64(next_u64(rng) >> np.uint64(11)) * UNIT


class PyStream:
    """The same stream in plain Python, for the reference implementation and tests."""

    def __init__(self, state: int) -> None:
        self.state = int(state) & MASK

    def next_u64(self) -> int:
        self.state = (self.state + GOLDEN) & MASK
        return mix64(self.state)

    def rand_below(self, n: int) -> int:
        return ((self.next_u64() >> 32) * n) >> 32

    def rand_unit(self) -> float:
        return float(self.next_u64() >> 11) * UNIT
