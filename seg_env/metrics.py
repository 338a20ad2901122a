"""Measures of a bed, from a :meth:`Simulation.snapshot` (numpy only).

Heights are in rows above the floor (inner row 0 is height 0). Intruders are the particles of
every species other than ``small`` (species id 1).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from seg_env.codes import SMALL, SPECIES_VOID


def inner(species: np.ndarray) -> np.ndarray:
    """The container's inner cells and headroom of a grid array (walls and lid cut off)."""
    return species[1:-1, 1:-1]


def surface_height(snapshot: Mapping[str, Any]) -> np.ndarray:
    """Free-surface height per inner column: 1 + the top particle cell's row, 0 if empty.

    Shape ``(width,)`` int64.
    """
    occupied = inner(snapshot["species"]) > SPECIES_VOID
    rows = np.arange(occupied.shape[0])[:, None]
    return np.max(np.where(occupied, rows + 1, 0), axis=0)


def surface_owner(snapshot: Mapping[str, Any]) -> np.ndarray:
    """Id of the particle holding each column's top cell (-1 for an empty column)."""
    pid = inner(snapshot["particle_id"])
    top = surface_height(snapshot) - 1
    cols = np.arange(pid.shape[1])
    return np.where(top >= 0, pid[np.maximum(top, 0), cols], -1)


def intruder_ids(snapshot: Mapping[str, Any]) -> np.ndarray:
    """Ids of the particles that are not small."""
    return np.flatnonzero(snapshot["particle_species"] != SMALL)


def intruders_at_surface(snapshot: Mapping[str, Any]) -> np.ndarray:
    """Per intruder (in id order): does it hold the top cell of at least one column?"""
    shown = np.unique(surface_owner(snapshot))
    return np.isin(intruder_ids(snapshot), shown)


def centre_heights(snapshot: Mapping[str, Any]) -> np.ndarray:
    """Height of every particle's centre above the floor, rows; shape ``(N,)`` float64."""
    return snapshot["particle_centre"][:, 0].astype(np.float64) - 1.0


def bed_height(snapshot: Mapping[str, Any]) -> float:
    """Mean free-surface height, rows."""
    return float(np.mean(surface_height(snapshot)))


def segregation_index(snapshot: Mapping[str, Any]) -> float:
    """S = (<z>_intruders - <z>_small) / bed height; > 0 is the Brazil nut effect.

    ``nan`` when either group is empty.
    """
    z = centre_heights(snapshot)
    small = snapshot["particle_species"] == SMALL
    if small.all() or not small.any():
        return float("nan")
    return float((z[~small].mean() - z[small].mean()) / max(bed_height(snapshot), 1.0))


def intruder_diameter(snapshot: Mapping[str, Any]) -> int:
    """Widest row of any intruder, cells (1 if there are none)."""
    pid = inner(snapshot["particle_id"])
    widest = 1
    for p in intruder_ids(snapshot):
        rows = np.nonzero(pid == p)[0]
        if rows.size:
            widest = max(widest, int(np.bincount(rows).max()))
    return widest


def _bin_fractions(snapshot: Mapping[str, Any], bin_size: int | None):
    """Per bin below the surface: particle cells, intruder cells, particles."""
    sp = inner(snapshot["species"])
    pid = inner(snapshot["particle_id"])
    if bin_size is None:
        bin_size = 2 * intruder_diameter(snapshot)
    top = int(surface_height(snapshot).max())
    sp = sp[:top]
    pid = pid[:top]
    rows, cols = np.nonzero(sp > SPECIES_VOID)
    if rows.size == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    nb_c = -(-sp.shape[1] // bin_size)
    bins = (rows // bin_size) * nb_c + cols // bin_size
    nbins = int(bins.max()) + 1
    cells = np.bincount(bins, minlength=nbins).astype(float)
    intr = np.bincount(bins, weights=(sp[rows, cols] != SMALL), minlength=nbins)
    # a particle counts in the bin that holds its centre
    centre = snapshot["particle_centre"] - 1
    pb = (centre[:, 0] // bin_size) * nb_c + centre[:, 1] // bin_size
    parts = np.bincount(pb[(pb >= 0) & (pb < nbins)], minlength=nbins).astype(float)
    keep = cells > 0
    return cells[keep], intr[keep], parts[keep]


def lacey_index(snapshot: Mapping[str, Any], bin_size: int | None = None) -> float:
    """Lacey's mixing index M = (s0^2 - s^2) / (s0^2 - sr^2): 0 segregated, 1 random.

    Bins are squares of ``bin_size`` cells (default: two intruder diameters); fractions count
    cells. ``nan`` without intruders or small particles.
    """
    cells, intr, parts = _bin_fractions(snapshot, bin_size)
    if cells.size == 0:
        return float("nan")
    p_all = intr.sum() / cells.sum()
    s0 = p_all * (1.0 - p_all)
    if s0 == 0.0:
        return float("nan")
    phi = intr / cells
    s2 = float(np.sum(cells / cells.sum() * (phi - p_all) ** 2))
    sr = s0 / max(parts.mean(), 1.0)
    return float((s0 - s2) / (s0 - sr)) if s0 > sr else float("nan")


def rose_index(snapshot: Mapping[str, Any], bin_size: int | None = None) -> float:
    """Rose's mixing index M = 1 - s / s0 (bins as in :func:`lacey_index`)."""
    cells, intr, _ = _bin_fractions(snapshot, bin_size)
    if cells.size == 0:
        return float("nan")
    p_all = intr.sum() / cells.sum()
    s0 = p_all * (1.0 - p_all)
    if s0 == 0.0:
        return float("nan")
    s2 = float(np.sum(cells / cells.sum() * (intr / cells - p_all) ** 2))
    return float(1.0 - np.sqrt(s2) / np.sqrt(s0))


def packing_fraction(snapshot: Mapping[str, Any]) -> float:
    """Occupied fraction of the inner cells below each column's top two rows."""
    sp = inner(snapshot["species"])
    depth = surface_height(snapshot) - 2
    rows = np.arange(sp.shape[0])[:, None]
    below = rows < depth[None, :]
    if not below.any():
        return float("nan")
    return float(np.mean(sp[below] > SPECIES_VOID))


def first_and_all(at_surface: Sequence[Sequence[bool]]) -> tuple[int | None, int | None]:
    """T_first and T_all from per-cycle rows of :func:`intruders_at_surface`.

    Row ``k`` is the state after cycle ``k`` (row 0 may be the initial state, cycle 0). Returns
    the first index at which any / all intruders are at the surface, ``None`` if never.
    """
    t_first = t_all = None
    for k, row in enumerate(at_surface):
        row = np.asarray(row, bool)
        if t_first is None and row.any():
            t_first = k
        if row.size and row.all():
            t_all = k
            break
    return t_first, t_all
