"""Triangular-lattice geometry: directions, offset-row coordinates and disk templates.

The lattice has horizontal rows. Cells are stored in offset-row ("odd-r") layout: the cell at
``(row, col)`` sits at physical position ``x = col + (row % 2) / 2``, ``y = row * sqrt(3) / 2``
(unit spacing between neighbours). Row indices increase upward.

A lattice translation is written in axial components ``(a, b)``: ``a`` steps East plus ``b``
steps North-East, i.e. a physical displacement ``(a + b / 2, b * sqrt(3) / 2)``. Translating a
cell changes its row by ``b`` and its column by ``(p + 2a + b - p') / 2`` where ``p`` and ``p'``
are the old and new row parities, so a translation is a rigid motion whatever the parity.
"""

from __future__ import annotations

import numpy as np

from seg_env.codes import DIRECTION_NAMES, DOWN2, FALL, NE, NW, REST, SE, SW, E, W

__all__ = ["AXIAL_STEPS", "DIRECTION_NAMES", "DOWN2", "FALL", "REST", "E", "NE", "NW", "SE",
           "SW", "W"]  # fmt: skip

# Axial components (a, b) of each move of the shape tables: the unit step in each of the six
# directions (codes E..SE), then DOWN2, two rows straight down.
AXIAL_STEPS = np.array(
    [[1, 0], [0, 1], [-1, 1], [-1, 0], [0, -1], [1, -1], [1, -2]], dtype=np.int64
)


def translate(row: int, col: int, a: int, b: int) -> tuple[int, int]:
    """Offset-row cell reached from ``(row, col)`` by the axial translation ``(a, b)``."""
    new_row = row + b
    twice = (row & 1) + 2 * a + b - (new_row & 1)
    return new_row, col + twice // 2


def physical_position(row: float, col: float) -> tuple[float, float]:
    """Physical ``(x, y)`` of an offset-row cell, neighbour spacing 1."""
    return col + 0.5 * (int(row) & 1), row * np.sqrt(3.0) / 2.0


def disk_axial(r2: int) -> np.ndarray:
    """Axial offsets ``(a, b)`` of every site within squared distance ``r2`` of the origin.

    The squared distance of ``(a, b)`` is ``a*a + a*b + b*b``. Sorted by ``(b, a)`` so the order
    is fixed. Shape ``(n, 2)`` int64.
    """
    if r2 < 0 or int(r2) != r2:
        raise ValueError(f"r2: got {r2!r}, expected a non-negative integer")
    reach = int(np.ceil(np.sqrt(4.0 * r2 / 3.0))) + 1
    sites = [
        (a, b)
        for b in range(-reach, reach + 1)
        for a in range(-2 * reach, 2 * reach + 1)
        if a * a + a * b + b * b <= r2
    ]
    sites.sort(key=lambda s: (s[1], s[0]))
    return np.array(sites, dtype=np.int64).reshape(-1, 2)


def disk_offsets(r2: int, parity: int) -> np.ndarray:
    """Offset-row ``(drow, dcol)`` of the disk cells around a centre on a row of ``parity``.

    Shape ``(n, 2)`` int64, same order as :func:`disk_axial`.
    """
    out = np.empty_like(disk_axial(r2))
    for i, (a, b) in enumerate(disk_axial(r2)):
        row, col = translate(parity, 0, int(a), int(b))
        out[i] = (row - parity, col)
    return out


def disk_row_widths(r2: int) -> list[int]:
    """Number of cells in each row of the disk, bottom to top."""
    rows = disk_axial(r2)[:, 1]
    return [int(np.sum(rows == b)) for b in range(int(rows.min()), int(rows.max()) + 1)]


def step_offset(direction: int, parity: int) -> tuple[int, int]:
    """Offset-row ``(drow, dcol)`` of one move (a direction, or DOWN2) from a row of
    ``parity``."""
    a, b = AXIAL_STEPS[direction]
    row, col = translate(parity, 0, int(a), int(b))
    return row - parity, col
