"""One-pass numba measures of a lattice for the env's observations, rewards and info.

The same quantities as :mod:`seg_env.metrics` (which works on snapshots with numpy and is the
reference these are tested against), computed straight from the state arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from seg_env.codes import SMALL, VOID
from seg_env.engine.jit import KERNEL


@njit(**KERNEL)
def measure_bed(owner, centre, species, zone_of_column, n_zones, n_bands, bin_size,
                surface, top_owner, band_total, band_intruder, bin_total, bin_intruder,
                bin_particles, column_cells):  # fmt: skip
    """Fill the output arrays from ``owner`` (grid, walls included) and particle centres.

    - ``surface`` (W,): 1 + the top particle cell's inner row per inner column (0 if empty);
    - ``top_owner`` (W,): the particle holding that cell, -1 if none;
    - ``column_cells`` (W,): particle cells per inner column;
    - ``band_total`` / ``band_intruder`` (n_zones * n_bands,): particle / intruder cells in
      equal depth bands (floor first) below each column's surface, summed per zone;
    - ``bin_total`` / ``bin_intruder`` / ``bin_particles`` (square bins of ``bin_size`` cells
      below the highest surface, row-major): cells, intruder cells, particles by centre.
    Returns the number of bins used and Lacey's index over them (nan when undefined), computed
    as :func:`seg_env.metrics.lacey_index` does.
    """
    height = owner.shape[0] - 2
    width = owner.shape[1] - 2
    # the highest row that holds a particle cell: the empty rows above the bed are skipped a
    # row at a time (a maximum over the row, no branch per cell)
    highest = -1
    for r in range(height - 1, -1, -1):
        most = VOID
        for c in range(width):
            most = max(most, owner[r + 1, c + 1])
        if most >= 0:
            highest = r
            break
    top = 0
    for c in range(width):
        s = 0
        o = VOID
        for r in range(highest, -1, -1):
            q = owner[r + 1, c + 1]
            if q >= 0:
                s = r + 1
                o = q
                break
        surface[c] = s
        top_owner[c] = o
        if s > top:
            top = s
    band_total[:] = 0
    band_intruder[:] = 0
    nb_cols = (width + bin_size - 1) // bin_size
    nb_rows = (top + bin_size - 1) // bin_size
    n_bins = nb_cols * nb_rows
    bin_total[:n_bins] = 0
    bin_intruder[:n_bins] = 0
    bin_particles[:n_bins] = 0
    for c in range(width):
        depth = max(surface[c], 1)
        zone_base = zone_of_column[c] * n_bands
        bin_col = c // bin_size
        # row r's band is min(r * n_bands // depth, n_bands - 1) and its bin row r // bin_size,
        # both kept as running counters (no division per cell)
        band = 0
        scaled = 0  # r * n_bands
        bin_base = 0  # (r // bin_size) * nb_cols
        in_bin = 0  # r % bin_size
        cells = 0
        for r in range(surface[c]):
            while band < n_bands - 1 and (band + 1) * depth <= scaled:
                band += 1
            q = owner[r + 1, c + 1]
            if q >= 0:
                cells += 1
                k = zone_base + band
                b = bin_base + bin_col
                band_total[k] += 1
                bin_total[b] += 1
                if species[q] != SMALL:
                    band_intruder[k] += 1
                    bin_intruder[b] += 1
            scaled += n_bands
            in_bin += 1
            if in_bin == bin_size:
                in_bin = 0
                bin_base += nb_cols
        column_cells[c] = cells
    # each particle's bin by its centre: the bins of the rows and columns tabulated first, not
    # two integer divisions per particle (about 2 of this function's 12 us on mixing_medium)
    row_base = np.empty(nb_rows * bin_size, np.int64)
    for r in range(nb_rows * bin_size):
        row_base[r] = (r // bin_size) * nb_cols
    col_bin = np.empty(width, np.int64)
    for c in range(width):
        col_bin[c] = c // bin_size
    for p in range(centre.shape[0]):
        r = centre[p, 0] - 1
        c = centre[p, 1] - 1
        if 0 <= r < nb_rows * bin_size and 0 <= c < width:
            bin_particles[row_base[r] + col_bin[c]] += 1
    return n_bins, lacey(bin_total[:n_bins], bin_intruder[:n_bins], bin_particles[:n_bins])


@njit(**KERNEL)
def lacey(cells, intruder, particles):
    """Lacey's M = (s0^2 - s^2) / (s0^2 - sr^2) over the bins that hold particle cells."""
    total = 0.0
    intr = 0.0
    parts = 0.0
    used = 0
    for b in range(cells.shape[0]):
        if cells[b] > 0:
            total += cells[b]
            intr += intruder[b]
            parts += particles[b]
            used += 1
    if used == 0:
        return np.nan
    p_all = intr / total
    s0 = p_all * (1.0 - p_all)
    if s0 == 0.0:
        return np.nan
    s2 = 0.0
    for b in range(cells.shape[0]):
        if cells[b] > 0:
            s2 += cells[b] / total * (intruder[b] / cells[b] - p_all) ** 2
    sr = s0 / max(parts / used, 1.0)
    if s0 <= sr:
        return np.nan
    return (s0 - s2) / (s0 - sr)


@dataclass
class BedMeasures:
    """The outputs of :func:`measure_bed` for a batch of N lattices (leading axis), reused from
    cycle to cycle; ``n_bins`` and ``lacey`` per lattice."""

    surface: np.ndarray  # (N, W)
    top_owner: np.ndarray  # (N, W)
    column_cells: np.ndarray  # (N, W)
    band_total: np.ndarray  # (N, n_zones * n_bands)
    band_intruder: np.ndarray  # (N, n_zones * n_bands)
    bin_total: np.ndarray  # (N, bins)
    bin_intruder: np.ndarray  # (N, bins)
    bin_particles: np.ndarray  # (N, bins)
    n_bins: np.ndarray  # (N,)
    lacey: np.ndarray  # (N,)

    @classmethod
    def empty(cls, n: int, width: int, height: int, n_zones: int, n_bands: int,
              bin_size: int) -> BedMeasures:  # fmt: skip
        """Zeroed outputs for ``n`` lattices of ``width`` columns and ``height`` rows."""
        bins = (-(-width // bin_size)) * (-(-height // bin_size))

        def zeros(m: int) -> np.ndarray:
            return np.zeros((n, m), np.int64)

        return cls(zeros(width), zeros(width), zeros(width), zeros(n_zones * n_bands),
                   zeros(n_zones * n_bands), zeros(bins), zeros(bins), zeros(bins),
                   np.zeros(n, np.int64), np.full(n, np.nan))  # fmt: skip
