"""One-pass numba measures of a lattice for the env's observations, rewards and info.

The same quantities as :mod:`seg_env.metrics` (which works on snapshots with numpy and is the
reference these are tested against), computed straight from the state arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from seg_env.codes import SMALL, VOID


@njit(cache=True)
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
    top = 0
    for c in range(width):
        s = 0
        o = VOID
        cells = 0
        for r in range(height - 1, -1, -1):
            q = owner[r + 1, c + 1]
            if q >= 0:
                if s == 0:
                    s = r + 1
                    o = q
                cells += 1
        surface[c] = s
        top_owner[c] = o
        column_cells[c] = cells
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
        zone = zone_of_column[c]
        for r in range(surface[c]):
            q = owner[r + 1, c + 1]
            if q < 0:
                continue
            big = species[q] != SMALL
            k = zone * n_bands + min((r * n_bands) // depth, n_bands - 1)
            band_total[k] += 1
            b = (r // bin_size) * nb_cols + c // bin_size
            bin_total[b] += 1
            if big:
                band_intruder[k] += 1
                bin_intruder[b] += 1
    for p in range(centre.shape[0]):
        r = centre[p, 0] - 1
        c = centre[p, 1] - 1
        if 0 <= r < nb_rows * bin_size and 0 <= c < width:
            bin_particles[(r // bin_size) * nb_cols + c // bin_size] += 1
    return n_bins, lacey(bin_total[:n_bins], bin_intruder[:n_bins], bin_particles[:n_bins])


@njit(cache=True)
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
    """Measures of one bed, computed by :func:`measure_bed` (arrays are reused)."""

    surface: np.ndarray
    top_owner: np.ndarray
    column_cells: np.ndarray
    band_total: np.ndarray
    band_intruder: np.ndarray
    bin_total: np.ndarray
    bin_intruder: np.ndarray
    bin_particles: np.ndarray
    n_bins: int = 0
    lacey: float = float("nan")


class BedMeter:
    """Measures a lattice of fixed shape, with preallocated outputs."""

    def __init__(self, species: np.ndarray, width: int, height: int, n_zones: int,
                 n_bands: int, bin_size: int) -> None:  # fmt: skip
        self.species = np.ascontiguousarray(species, np.int32)
        self.zone_of_column = np.minimum((np.arange(width) * n_zones) // width, n_zones - 1)
        self.n_zones, self.n_bands, self.bin_size = n_zones, n_bands, bin_size
        n_bins = (-(-width // bin_size)) * (-(-height // bin_size))
        self.out = BedMeasures(
            surface=np.zeros(width, np.int64),
            top_owner=np.zeros(width, np.int64),
            column_cells=np.zeros(width, np.int64),
            band_total=np.zeros(n_zones * n_bands, np.int64),
            band_intruder=np.zeros(n_zones * n_bands, np.int64),
            bin_total=np.zeros(n_bins, np.int64),
            bin_intruder=np.zeros(n_bins, np.int64),
            bin_particles=np.zeros(n_bins, np.int64),
        )
        self.small = self.species == SMALL
        self.intruders = np.flatnonzero(~self.small)

    def measure(self, owner: np.ndarray, centre: np.ndarray) -> BedMeasures:
        o = self.out
        n_bins, lacey_m = measure_bed(owner, centre, self.species, self.zone_of_column,
                                      self.n_zones, self.n_bands, self.bin_size, o.surface,
                                      o.top_owner, o.band_total, o.band_intruder, o.bin_total,
                                      o.bin_intruder, o.bin_particles,
                                      o.column_cells)  # fmt: skip
        o.n_bins, o.lacey = int(n_bins), float(lacey_m)
        return o

    def segregation_index(self, centre: np.ndarray, m: BedMeasures) -> float:
        """S, as :func:`seg_env.metrics.segregation_index`."""
        if self.intruders.size == 0 or not self.small.any():
            return float("nan")
        z = centre[:, 0].astype(np.float64) - 1.0
        bed = max(float(m.surface.mean()), 1.0)
        return float((z[~self.small].mean() - z[self.small].mean()) / bed)

    def at_surface(self, m: BedMeasures) -> np.ndarray:
        """Per intruder (id order): does it hold some column's top cell?"""
        shown = np.zeros(self.species.shape[0] + 1, bool)
        shown[m.top_owner] = True  # -1 (empty column) lands on the spare last slot
        return shown[self.intruders]

    def lacey_index(self, m: BedMeasures) -> float:
        """Lacey's index of the measured bed (see :func:`lacey`)."""
        return m.lacey
