"""Discs onto the scenario's lattice: the snapshot of a DEM bed in the CA's format.

Coordinates. Lattice x, y are in spacings (:mod:`seg_env.lattice`: grid cell ``(row, col)``
sits at ``x = col + (row % 2) / 2``, ``y = row * sqrt(3) / 2``). A disc at ``(x, y)`` mm (x from
the left wall's face, y from the floor's face) is at lattice ``X0 + D x, Y0 + D y`` with
``D`` = :data:`D_LATTICE` spacings per mm. ``X0 = 0.75`` centres the inner columns (their
cells span 0.5 .. width + 0.5 on even rows, 1 .. width + 1 on odd rows); ``Y0`` puts a small
disc lying on the floor exactly on grid row 1.

Assignment (every count exact, no cell with two owners):

1. Intruders (species with more than one cell), lowest centre first (ties by id): each takes
   the lattice site nearest its centre where its whole disk template (``shape_tables``) lies
   on free inner or headroom cells. Sites are ranked by distance, then row, then column.
2. Small discs, lowest centre first (ties by id): each takes the free inner or headroom cell
   nearest its centre (same ranking), searching outward.

A disc above the headroom is placed in the highest free cells it is nearest to. The grid has
room for every small disc (a scenario holds at most width x height cells, and the grid has
width x (height + headroom)); an intruder that finds no site where its template fits raises
``RuntimeError``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from seg_env.codes import SPECIES_VOID, SPECIES_WALL, VOID, WALL
from seg_env.engine.state import empty_lattice, species_r2
from seg_env.engine.templates import shape_tables
from seg_env.lab.dem.params import D_LATTICE
from seg_env.scenario import Scenario

ROW = math.sqrt(3.0) / 2.0
X0 = 0.75  # lattice x of the left wall's face
Y0 = ROW - 0.5 * D_LATTICE  # lattice y of the floor's face (a small disc on it is on row 1)
_WINDOW = 3  # rows and columns searched around a disc before the whole grid
# Any cell outside the window is farther than this from the disc (the disc is within
# 1/sqrt(3) of the window's centre cell, the nearest site).
_WINDOW_REACH = min((_WINDOW + 1) * ROW, _WINDOW + 0.5) - 1.0 / math.sqrt(3.0)


def mm_to_lattice(x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
    """Lattice ``(x, y)`` in spacings of disc centres at ``(x, y)`` mm."""
    return X0 + D_LATTICE * np.asarray(x, np.float64), Y0 + D_LATTICE * np.asarray(y, np.float64)


def lattice_to_mm(centre: Any) -> tuple[np.ndarray, np.ndarray]:
    """``(x, y)`` mm of grid ``(row, col)`` cells, shape ``(N, 2)``: the inverse map."""
    c = np.asarray(centre, np.int64).reshape(-1, 2)
    xl = c[:, 1] + 0.5 * (c[:, 0] & 1)
    yl = c[:, 0] * ROW
    return (xl - X0) / D_LATTICE, (yl - Y0) / D_LATTICE


def _nearest_site(xl: float, yl: float, rows: int, cols: int) -> tuple[int, int]:
    """The inner or headroom cell nearest to lattice ``(xl, yl)`` (grid row, col), clipped."""
    best = None
    r0 = math.floor(yl / ROW)
    for r in (r0, r0 + 1):
        r = min(max(r, 1), rows - 2)
        c = min(max(math.floor(xl - 0.5 * (r & 1) + 0.5), 1), cols - 2)
        d2 = (c + 0.5 * (r & 1) - xl) ** 2 + (r * ROW - yl) ** 2
        if best is None or (d2, r, c) < best:
            best = (d2, r, c)
    return best[1], best[2]


def _ranked(owner: np.ndarray, r0: int, r1: int, c0: int, c1: int, xl: float, yl: float):
    """Free cells of rows r0..r1-1, cols c0..c1-1, by (distance^2, row, col): (d2, r, c)."""
    rr, cc = np.mgrid[r0:r1, c0:c1]
    free = owner[r0:r1, c0:c1] == VOID
    rr, cc = rr[free], cc[free]
    d2 = (cc + 0.5 * (rr & 1) - xl) ** 2 + (rr * ROW - yl) ** 2
    order = np.lexsort((cc, rr, d2))
    return d2[order], rr[order], cc[order]


def _free_cell(owner: np.ndarray, xl: float, yl: float) -> tuple[int, int]:
    """The free inner or headroom cell nearest to lattice ``(xl, yl)``."""
    h, w = owner.shape
    r, c = _nearest_site(xl, yl, h, w)
    if owner[r, c] == VOID:
        return r, c
    k = _WINDOW
    d2, rr, cc = _ranked(owner, max(r - k, 1), min(r + k + 1, h - 1),
                         max(c - k, 1), min(c + k + 1, w - 1), xl, yl)  # fmt: skip
    if d2.size and math.sqrt(d2[0]) < _WINDOW_REACH:
        return int(rr[0]), int(cc[0])
    d2, rr, cc = _ranked(owner, 1, h - 1, 1, w - 1, xl, yl)
    if not d2.size:
        raise RuntimeError("snapshot: got a full grid, expected a free cell for a small disc")
    return int(rr[0]), int(cc[0])


def _intruder_site(owner: np.ndarray, offsets, xl: float, yl: float) -> tuple[int, int] | None:
    """Nearest site to ``(xl, yl)`` where the template (per parity) fits on free cells."""
    h, w = owner.shape
    d2, rr, cc = _ranked(np.full_like(owner, VOID), 1, h - 1, 1, w - 1, xl, yl)
    for r, c in zip(rr.tolist(), cc.tolist(), strict=True):
        off = offsets[r & 1]
        rows = off[:, 0] + r
        cols = off[:, 1] + c
        if rows.min() < 1 or rows.max() > h - 2 or cols.min() < 1 or cols.max() > w - 2:
            continue
        if np.all(owner[rows, cols] == VOID):
            return r, c
    return None


def rasterise(scenario: Scenario, x: Any, y: Any, cycle: int = 0) -> dict[str, Any]:
    """The snapshot (:meth:`seg_env.Simulation.snapshot`'s format and grid) of discs whose
    centres are at ``(x, y)`` mm, in particle-id order (see the module docstring)."""
    state = empty_lattice(scenario, 0)
    tables = shape_tables(species_r2(scenario))
    owner = state.owner
    kind = state.kind
    n = kind.shape[0]
    x = np.asarray(x, np.float64)
    y = np.asarray(y, np.float64)
    if x.shape != (n,) or y.shape != (n,):
        raise ValueError(f"positions: got shapes {x.shape}, {y.shape}, expected ({n},)")
    xl, yl = mm_to_lattice(x, y)
    ncells = tables.ncells[kind]
    order = np.lexsort((np.arange(n), yl))
    for p in order[ncells[order] > 1].tolist():
        t = int(kind[p])
        offsets = [tables.cells[t, par, : tables.ncells[t]] for par in (0, 1)]
        site = _intruder_site(owner, offsets, float(xl[p]), float(yl[p]))
        if site is None:
            raise RuntimeError(f"snapshot: got no free site for intruder {p}, expected one")
        r, c = site
        off = offsets[r & 1]
        owner[off[:, 0] + r, off[:, 1] + c] = p
        state.centre[p] = (r, c)
    for p in order[ncells[order] == 1].tolist():
        r, c = _free_cell(owner, float(xl[p]), float(yl[p]))
        owner[r, c] = p
        state.centre[p] = (r, c)
    particle_species = (kind + 1).astype(np.int32)
    species = np.where(owner >= 0, particle_species[np.maximum(owner, 0)], SPECIES_VOID)
    species = np.where(owner == WALL, SPECIES_WALL, species).astype(np.int16)
    return {
        "species": species,
        "particle_id": np.where(owner >= 0, owner, VOID).astype(np.int32),
        "particle_species": particle_species,
        "particle_centre": state.centre.copy(),
        "cycle": int(cycle),
    }
