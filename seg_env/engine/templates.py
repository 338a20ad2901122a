"""Lookup tables of the particle shapes, in the plain-array form the kernels read.

For every species (table index = species id - 1) and both parities of its centre row:

- ``cells[t, p, :ncells[t]]``: ``(drow, dcol)`` of the disk's cells around the centre;
- ``lead[t, p, m, :nlead[t, p, m]]``: cells a move ``m`` enters (the translated disk minus the
  disk), relative to the current centre; moves are the six directions and DOWN2 (two rows
  straight down, :mod:`seg_env.codes`);
- ``trail[t, p, m, :ntrail[t, p, m]]``: cells it leaves (the disk minus the translated disk);
- ``extent[t, p]``: ``(min drow, max drow, min dcol, max dcol)``;
- ``mass[t]``: cells per particle (the mass used in collisions);
- ``contact[t, p, :ncontact[t, p]]``: the lower contacts, the cells below the centre row that
  an SW or an SE step would enter (the cells the disk's lower edge rests on), and
  ``side[t, p, k]``: LEFT, CENTRE or RIGHT, the sign of the contact's x offset from the centre
  line. A disk rests only when held on both sides (docs/model.md, Support).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from seg_env.codes import CENTRE, LEFT, N_MOVES, RIGHT, SE, SW
from seg_env.lattice import disk_offsets, step_offset


@dataclass(frozen=True)
class ShapeTables:
    """Shape lookup tables; see the module docstring for the layout."""

    r2: tuple[int, ...]
    cells: np.ndarray  # (T, 2, Cmax, 2) int32
    ncells: np.ndarray  # (T,) int32
    lead: np.ndarray  # (T, 2, N_MOVES, Lmax, 2) int32
    nlead: np.ndarray  # (T, 2, N_MOVES) int32
    trail: np.ndarray  # (T, 2, N_MOVES, Lmax, 2) int32
    ntrail: np.ndarray  # (T, 2, N_MOVES) int32
    extent: np.ndarray  # (T, 2, 4) int32
    mass: np.ndarray  # (T,) float64
    contact: np.ndarray  # (T, 2, Kmax, 2) int32
    ncontact: np.ndarray  # (T, 2) int32
    side: np.ndarray  # (T, 2, Kmax) int32

    def arrays(self) -> tuple[np.ndarray, ...]:
        """The tables in the order the kernels take them (:mod:`seg_env.engine.args`)."""
        return (self.cells, self.ncells, self.lead, self.nlead, self.trail, self.ntrail,
                self.extent, self.mass, self.contact, self.ncontact, self.side)  # fmt: skip


def doubled_x(drow: int, dcol: int, parity: int) -> int:
    """Twice the physical x offset of cell ``(drow, dcol)`` from a centre on a row of
    ``parity`` (offset rows: odd rows sit half a cell to the right)."""
    return 2 * dcol + ((parity + drow) & 1) - parity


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
    contacts: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
    for t in range(n):
        for p in (0, 1):
            disk = disks[t][p]
            cells[t, p, : len(disk)] = disk
            extent[t, p] = (disk[:, 0].min(), disk[:, 0].max(), disk[:, 1].min(), disk[:, 1].max())
            here = {tuple(c) for c in disk.tolist()}
            for m in range(N_MOVES):
                drow, dcol = step_offset(m, p)
                # the disk around the moved centre uses the other row parity when drow is odd
                moved_disk = disks[t][(p + drow) & 1]
                there = {(r + drow, c + dcol) for r, c in moved_disk.tolist()}
                edges[t, p, m] = (sorted(there - here), sorted(here - there))
            below = set()
            for m in (SW, SE):
                for r, c in edges[t, p, m][0]:
                    if r < 0:
                        below.add((r, c))
            contacts[t, p] = []
            for r, c in sorted(below):
                x2 = doubled_x(r, c, p)
                contacts[t, p].append((r, c, LEFT if x2 < 0 else (RIGHT if x2 > 0 else CENTRE)))
    lmax = max(max(len(a), len(b)) for a, b in edges.values())
    lead = np.zeros((n, 2, N_MOVES, lmax, 2), np.int32)
    trail = np.zeros((n, 2, N_MOVES, lmax, 2), np.int32)
    nlead = np.zeros((n, 2, N_MOVES), np.int32)
    ntrail = np.zeros((n, 2, N_MOVES), np.int32)
    for (t, p, m), (enter, leave) in edges.items():
        nlead[t, p, m] = len(enter)
        ntrail[t, p, m] = len(leave)
        lead[t, p, m, : len(enter)] = enter
        trail[t, p, m, : len(leave)] = leave
    kmax = max(len(v) for v in contacts.values())
    contact = np.zeros((n, 2, kmax, 2), np.int32)
    ncontact = np.zeros((n, 2), np.int32)
    side = np.zeros((n, 2, kmax), np.int32)
    for (t, p), items in contacts.items():
        ncontact[t, p] = len(items)
        for k, (r, c, s) in enumerate(items):
            contact[t, p, k] = (r, c)
            side[t, p, k] = s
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
        contact=contact,
        ncontact=ncontact,
        side=side,
    )
