"""Lookup tables of the particle shapes, in the plain-array form the kernels read.

For every species (table index = species id - 1) and both parities of its centre row:

- ``cells[t, p, :ncells[t]]``: ``(drow, dcol)`` of the disk's cells around the centre;
- ``lead[t, p, d, :nlead[t, p, d]]``: cells a move in direction ``d`` enters (the translated
  disk minus the disk), relative to the current centre;
- ``trail[t, p, d, :ntrail[t, p, d]]``: cells it leaves (the disk minus the translated disk);
- ``extent[t, p]``: ``(min drow, max drow, min dcol, max dcol)``;
- ``mass[t]``: cells per particle (the mass used in collisions).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from seg_env.lattice import disk_offsets, step_offset


@dataclass(frozen=True)
class ShapeTables:
    """Shape lookup tables; see the module docstring for the layout."""

    r2: tuple[int, ...]
    cells: np.ndarray  # (T, 2, Cmax, 2) int32
    ncells: np.ndarray  # (T,) int32
    lead: np.ndarray  # (T, 2, 6, Lmax, 2) int32
    nlead: np.ndarray  # (T, 2, 6) int32
    trail: np.ndarray  # (T, 2, 6, Lmax, 2) int32
    ntrail: np.ndarray  # (T, 2, 6) int32
    extent: np.ndarray  # (T, 2, 4) int32
    mass: np.ndarray  # (T,) float64


@lru_cache(maxsize=32)
def shape_tables(r2: tuple[int, ...]) -> ShapeTables:
    """Tables for species whose squared radii are ``r2`` (species id i+1 has ``r2[i]``)."""
    n = len(r2)
    disks = [[disk_offsets(r, p) for p in (0, 1)] for r in r2]
    cmax = max(len(d[0]) for d in disks)
    ncells = np.array([len(d[0]) for d in disks], np.int32)
    cells = np.zeros((n, 2, cmax, 2), np.int32)
    extent = np.zeros((n, 2, 4), np.int32)
    edges: dict[tuple[int, int, int], tuple[list, list]] = {}
    for t in range(n):
        for p in (0, 1):
            disk = disks[t][p]
            cells[t, p, : len(disk)] = disk
            extent[t, p] = (disk[:, 0].min(), disk[:, 0].max(), disk[:, 1].min(), disk[:, 1].max())
            here = {tuple(c) for c in disk.tolist()}
            for d in range(6):
                drow, dcol = step_offset(d, p)
                # the disk around the moved centre uses the other row parity when drow is odd
                moved_disk = disks[t][(p + drow) & 1]
                there = {(r + drow, c + dcol) for r, c in moved_disk.tolist()}
                edges[t, p, d] = (sorted(there - here), sorted(here - there))
    lmax = max(max(len(a), len(b)) for a, b in edges.values())
    lead = np.zeros((n, 2, 6, lmax, 2), np.int32)
    trail = np.zeros((n, 2, 6, lmax, 2), np.int32)
    nlead = np.zeros((n, 2, 6), np.int32)
    ntrail = np.zeros((n, 2, 6), np.int32)
    for (t, p, d), (enter, leave) in edges.items():
        nlead[t, p, d] = len(enter)
        ntrail[t, p, d] = len(leave)
        lead[t, p, d, : len(enter)] = enter
        trail[t, p, d, : len(leave)] = leave
    return ShapeTables(
        r2=tuple(r2),
        cells=cells,
        ncells=ncells,
        lead=lead,
        nlead=nlead,
        trail=trail,
        ntrail=ntrail,
        extent=extent,
        mass=ncells.astype(np.float64),
    )
