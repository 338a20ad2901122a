"""The cellular-automaton engine: state arrays, numba kernels and :class:`Simulation`."""

from seg_env.engine.simulation import CycleStats, Simulation

__all__ = ["CycleStats", "Simulation"]
