"""Kernels over a batch of lattices: one parallel numba call steps or measures them all.

Every state and scratch array has a leading lattice axis; lattice ``i`` is exactly the
single-lattice arrays of :mod:`seg_env.engine.cycle` (each with its own random stream), in the
blocks of :mod:`seg_env.engine.args`, so a batch gives the same results as stepping the
lattices one by one.
"""

from __future__ import annotations

from numba import njit, prange

from seg_env.engine.cycle import tap_cycle
from seg_env.engine.jit import KERNEL
from seg_env.engine.measures import measure_bed


@njit(parallel=True, **KERNEL)
def tap_batch(lift, mask, out, lat, tab, prm, scr):
    """One tapping cycle of every lattice ``i`` with ``mask[i]``, in parallel; ``out[i]`` gets
    ``(substeps, moves, at_rest, lifted, rows_lost)``. ``lat`` and ``scr`` hold the batched
    arrays (leading lattice axis) of :mod:`seg_env.engine.args`, and ``prm`` one array per rule
    parameter (:func:`seg_env.engine.args.batch_parameters`): each lattice has its own."""
    owner, counters, centre, kind, vdir, speed, rng = lat
    stamp, active, move, awake, order, flags = scr
    restitution, friction, max_speed, fall, quiet, max_substeps, window, drop, lag = prm
    for i in prange(owner.shape[0]):
        if mask[i]:
            n, moves, at_rest, lifted, lost = tap_cycle(
                lift[i],
                (owner[i], counters[i], centre[i], kind[i], vdir[i], speed[i], rng[i]),
                tab,
                (restitution[i], friction[i], max_speed[i], fall[i], quiet[i],
                 max_substeps[i], window[i], drop[i], lag[i]),
                (stamp[i], active[i], move[i], awake[i], order[i], flags[i]),
            )  # fmt: skip
            out[i, 0] = n
            out[i, 1] = moves
            out[i, 2] = 1 if at_rest else 0
            out[i, 3] = lifted
            out[i, 4] = lost


@njit(parallel=True, **KERNEL)
def measure_batch(mask, owner, centre, species, zone_of_column, n_zones, n_bands, bin_size,
                  surface, top_owner, band_total, band_intruder, bin_total, bin_intruder,
                  bin_particles, column_cells, n_bins, lacey):  # fmt: skip
    """:func:`measure_bed` of every lattice ``i`` with ``mask[i]``, in parallel; ``n_bins[i]``
    and ``lacey[i]`` get its bin count and Lacey index."""
    for i in prange(owner.shape[0]):
        if not mask[i]:
            continue
        n_bins[i], lacey[i] = measure_bed(
            owner[i], centre[i], species, zone_of_column, n_zones, n_bands, bin_size,
            surface[i], top_owner[i], band_total[i], band_intruder[i], bin_total[i],
            bin_intruder[i], bin_particles[i], column_cells[i],
        )  # fmt: skip
