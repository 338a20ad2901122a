"""Measures of a bed that only the lab uses: the heap (centre over edges, flank angles), the
convection (band displacements, sideways spread) and where risen intruders sit (near the walls).
From a :meth:`Simulation.snapshot` (numpy only); heights in rows above the floor."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from seg_env.codes import SMALL
from seg_env.metrics import (
    inner,
    intruder_ids,
    intruders_at_surface,
    surface_height,
    surface_owner,
)


def near_walls(snapshot: Mapping[str, Any]) -> float:
    """Share of the intruders that are at the surface (:func:`intruders_at_surface`) and near
    a wall: with at most one intruder's width of bed between the wall and the intruder's
    nearest cell (the gap, in inner columns, no more than the intruder's own width), so the
    first and the second intruder from a wall count, whatever their size. A buried intruder by
    a wall does not count. NaN without intruders."""
    ids = intruder_ids(snapshot)
    if ids.size == 0:
        return float("nan")
    pid = inner(snapshot["particle_id"])
    width = pid.shape[1]
    top = intruders_at_surface(snapshot)
    near = np.zeros(ids.size, bool)
    for i, p in enumerate(ids):
        cols = np.nonzero((pid == p).any(axis=0))[0]
        if cols.size:
            gap = min(int(cols.min()), width - 1 - int(cols.max()))
            near[i] = gap <= cols.size
    return float(np.mean(top & near))


def physical_x(centre: np.ndarray) -> np.ndarray:
    """Physical x of grid ``(row, col)`` centres, in cell widths (odd rows sit half a cell to
    the right); shape ``(N,)`` float64."""
    centre = np.asarray(centre)
    return centre[:, 1] + 0.5 * (centre[:, 0] & 1)


def lateral_spread(x: np.ndarray, inner: np.ndarray, settle: int) -> tuple[float, float]:
    """Sideways motion of tracers tapped ``T`` times, from their x positions ``x`` (shape
    ``(T + 1, N)``, cell widths) and a mask ``inner`` of the ones to count: the mean squared
    step per tap, and the mean squared displacement from tap ``settle`` to the last, per tap
    (a diffusion rate, free of the rattling that one tap's step includes)."""
    x = np.asarray(x, float)
    inner = np.asarray(inner, bool)
    taps = x.shape[0] - 1
    if not 0 <= settle < taps:
        raise ValueError(f"settle: got {settle!r}, expected 0 <= settle < {taps} taps")
    if not inner.any():
        return math.nan, math.nan
    steps = np.diff(x[:, inner], axis=0)
    drift = x[-1, inner] - x[settle, inner]
    return float(np.mean(steps**2)), float(np.mean(drift**2)) / (taps - settle)


def particle_cells(snapshot: Mapping[str, Any]) -> np.ndarray:
    """Cells of every particle (its mass), from the snapshot's grid; shape ``(N,)`` int64."""
    pid = np.asarray(snapshot["particle_id"])
    return np.bincount(pid[pid >= 0].ravel(), minlength=len(snapshot["particle_species"]))


def band_displacement(
    before: Mapping[str, Any],
    after: Mapping[str, Any],
    bands: Sequence[tuple[int, int]],
    by_mass: bool = True,
    species: int | None = None,
) -> np.ndarray:
    """Mean vertical displacement, in rows, from ``before`` to ``after`` (two snapshots of
    one run) of the particles whose centre started in each band of inner columns.

    ``bands`` holds ``(first, stop)`` ranges of inner columns (0 is the column by the left
    wall). ``by_mass`` weights each particle by its cells, so the band's value is the
    displacement of its centre of mass: an intruder rising through small grains, which sink
    around it, moves no mass. A convection roll does: up in the middle, down by the walls.
    NaN for a band that started empty. ``species``: count only the particles of that species.
    Shape ``(len(bands),)`` float64.
    """
    c0 = np.asarray(before["particle_centre"])
    c1 = np.asarray(after["particle_centre"])
    if c0.shape != c1.shape:
        raise ValueError(f"after: got {c1.shape[0]} particles, expected {c0.shape[0]} (before)")
    placed = (c0[:, 0] >= 0) & (c1[:, 0] >= 0)
    if species is not None:  # only the particles of one species
        placed &= np.asarray(before["particle_species"]) == species
    col = c0[:, 1] - 1
    weight = particle_cells(before).astype(np.float64) if by_mass else np.ones(len(c0))
    dz = (c1[:, 0] - c0[:, 0]).astype(np.float64)
    out = np.full(len(bands), np.nan)
    for i, (first, stop) in enumerate(bands):
        if stop <= first:
            raise ValueError(f"bands[{i}]: got {(first, stop)}, expected first < stop")
        inside = placed & (col >= first) & (col < stop)
        if inside.any():
            out[i] = float(np.sum(weight[inside] * dz[inside]) / np.sum(weight[inside]))
    return out


def small_topped_columns(snapshot: Mapping[str, Any]) -> np.ndarray:
    """Per inner column: is its top cell a small particle's? Shape ``(width,)`` bool."""
    owner = surface_owner(snapshot)
    species = np.asarray(snapshot["particle_species"])
    return (owner >= 0) & (species[np.maximum(owner, 0)] == SMALL)


def centre_over_edges(snapshot: Mapping[str, Any]) -> float:
    """Mean free-surface height of the middle third of the columns minus the outer thirds',
    over the columns topped by a small particle (a risen intruder's bump is not a heap); NaN
    when intruders top every column of a part."""
    surface = surface_height(snapshot).astype(float)
    small = small_topped_columns(snapshot)
    third = surface.size // 3
    middle = np.zeros(surface.size, bool)
    middle[third : surface.size - third] = True
    if not (middle & small).any() or not (~middle & small).any():
        return float("nan")
    return float(surface[middle & small].mean() - surface[~middle & small].mean())


ROW_HEIGHT = np.sqrt(3.0) / 2.0
"""Physical height of one lattice row, in column widths (neighbour spacing 1)."""


def _highest_plateau(z: np.ndarray) -> tuple[int, int]:
    """First and last column of the highest plateau of ``z``: the longest run of adjacent
    columns at the maximum; among equally long runs, the one whose middle is nearest the
    middle of the surface, then the leftmost."""
    top = np.concatenate(([False], z == z.max(), [False])).astype(np.int8)
    edges = np.diff(top)
    starts = np.flatnonzero(edges == 1)
    lasts = np.flatnonzero(edges == -1) - 1
    centre = (z.size - 1) / 2.0
    best = min(
        range(starts.size),
        key=lambda i: (-(lasts[i] - starts[i]), abs((starts[i] + lasts[i]) / 2.0 - centre), i),
    )
    return int(starts[best]), int(lasts[best])


def _flank_angle(x: np.ndarray, z: np.ndarray, lo: float, hi: float) -> float:
    """Angle in degrees of the least-squares line through the points of ``(x, z)`` (``z`` in
    rows) with ``lo <= z <= hi``; NaN with fewer than 2 such points."""
    keep = (z >= lo) & (z <= hi)
    if np.count_nonzero(keep) < 2:
        return float("nan")
    x = x[keep].astype(np.float64)
    y = z[keep] * ROW_HEIGHT
    dx = x - x.mean()
    slope = float(np.sum(dx * (y - y.mean())) / np.sum(dx * dx))
    return float(np.degrees(np.arctan(slope)))


def flank_angles_of_surface(
    surface: Sequence[float] | np.ndarray,
    low: float = 0.2,
    high: float = 0.8,
    fit: Sequence[bool] | np.ndarray | None = None,
) -> tuple[float, float]:
    """Angles, in degrees from horizontal, of the left and the right flank of a surface.

    ``surface`` holds one height per column, in rows (any float; only differences matter), as
    :func:`surface_height` gives for a CA snapshot. Column ``i`` is at physical ``x = i`` column
    widths and a height ``z`` rows at ``y = z * sqrt(3) / 2`` (the lattice's row spacing), so a
    rise of one row per half column is 60 degrees. The half-column shift of odd rows is left
    out: every column is at its integer ``x`` whatever the parity of its top row.

    - *Lowest surface*: the minimum height over all columns; heights are taken above it,
      ``dz = z - min(z)``, and the *peak height* is ``P = max(dz)``.
    - *Peak*: the highest plateau, the longest run of adjacent columns at height ``P`` (a single
      column when the top is sharp). Among equally long runs, the one whose middle is nearest
      the middle of the surface wins, then the leftmost. The peak is the middle of that run.
    - *Left flank*: the columns from the lowest point left of the plateau (the one nearest the
      plateau when several share that height) up to the plateau's first column, both included.
      The *right flank* is the mirror image: from the plateau's last column to the lowest point
      right of it (the nearest one). So the plateau's inner columns, and the floor outside the
      lowest points, belong to no flank.
    - *Band*: the flank columns with ``low * P <= dz <= high * P`` (both bounds included, to
      1e-9 of ``P`` so rounding does not drop a point lying on a bound).
    - *Angle*: ``atan`` of the slope of the least-squares line ``y = a + b x`` through the band's
      points, in degrees. The right flank's sign is flipped, so both angles are positive for a
      heap (each flank rising toward the peak) and negative for a flank that falls toward it.

    ``fit`` (one bool per column, optional) limits the band to the columns it marks, for
    instance those topped by small grains, so that a risen intruder's bump is not fitted; the
    peak and the flanks' ends are found on the whole surface.

    A flank with fewer than 2 points in its band is NaN: a flat bed (``P == 0``) gives
    ``(nan, nan)``, and a peak against a wall gives NaN on the wall's side.

    Raises ``ValueError`` unless ``0 <= low < high <= 1`` and ``surface`` is a non-empty 1-D
    array of finite heights.
    """
    expected = "expected numbers with 0 <= low < high <= 1"
    try:
        lo_f, hi_f = float(low), float(high)
    except (TypeError, ValueError):
        raise ValueError(f"low, high: got low={low!r}, high={high!r}, {expected}") from None
    if not 0.0 <= lo_f < hi_f <= 1.0:
        raise ValueError(f"low, high: got low={low!r}, high={high!r}, {expected}")
    z = np.asarray(surface, dtype=np.float64)
    if z.ndim != 1 or z.size == 0:
        raise ValueError(f"surface: got shape {z.shape}, expected a non-empty 1-D array of heights")
    if not np.all(np.isfinite(z)):
        raise ValueError(f"surface: got {z.tolist()!r}, expected finite heights in rows")
    z = z - z.min()
    peak = float(z.max())
    if peak == 0.0:
        return float("nan"), float("nan")
    first, last = _highest_plateau(z)
    lo = lo_f * peak - 1e-9 * peak
    hi = hi_f * peak + 1e-9 * peak
    cols = np.arange(z.size)
    keep = np.ones(z.size, bool) if fit is None else np.asarray(fit, bool)
    if keep.shape != z.shape:
        raise ValueError(f"fit: got shape {keep.shape}, expected {z.shape} (one per column)")
    zf = np.where(keep, z, np.nan)  # NaN never lies in a band
    left_side = z[: first + 1]
    start = int(np.flatnonzero(left_side == left_side.min())[-1])
    right_side = z[last:]
    stop = last + int(np.flatnonzero(right_side == right_side.min())[0])
    left = _flank_angle(cols[start : first + 1], zf[start : first + 1], lo, hi)
    right = -_flank_angle(cols[last : stop + 1], zf[last : stop + 1], lo, hi)
    return left, right


def flank_angles(
    snapshot: Mapping[str, Any], low: float = 0.2, high: float = 0.8, small_topped: bool = False
) -> tuple[float, float]:
    """Angles, in degrees from horizontal, of the left and the right flank of the bed's free
    surface: :func:`flank_angles_of_surface` of :func:`surface_height` (empty columns count as
    height 0). Positive for a heap; NaN for a flank with fewer than 2 points between ``low``
    and ``high`` of the peak's height above the lowest surface (a flat bed gives two NaN).
    ``small_topped``: fit only the columns whose top cell is a small grain's."""
    fit = None
    if small_topped:
        fit = small_topped_columns(snapshot)
    return flank_angles_of_surface(surface_height(snapshot), low, high, fit)


def two_groups(z: np.ndarray) -> bool:
    """Fig 12's split, from intruder centre heights ``z`` as fractions of the bed height.

    Two groups: a bottom group (at least 5 % of the intruders with centres in the lowest fifth
    of the bed), most intruders (at least half) in the upper half, and a gap between them: the
    band from 0.2 to 0.5 holds, per unit of height, under half the density of the bottom group.
    A poured, unshaken bed (intruders spread evenly in height) fails it.
    """
    bottom = float(np.mean(z < 0.2))
    gap = float(np.mean((z >= 0.2) & (z < 0.5)))
    upper = float(np.mean(z >= 0.5))
    return bottom >= 0.05 and upper >= 0.5 and gap / 0.3 < 0.5 * bottom / 0.2


#: The windowed roll: consecutive windows of ``ROLL_WINDOW`` cycles from cycle ``ROLL_FROM``.
ROLL_FROM = 50
ROLL_WINDOW = 10
#: Columns by each wall whose small grains make the walls' side of the roll.
ROLL_WALL_COLUMNS = 5  # as the controls' wall band (seg_env.lab.controls.WALL_COLUMNS)


def windowed_flow(snapshots: Sequence[Mapping[str, Any]],
                  wall_columns: int = ROLL_WALL_COLUMNS) -> tuple[float, float]:  # fmt: skip
    """The roll and the central upflow of a run, from its snapshots at the ends of consecutive
    windows (cycles ``ROLL_FROM``, ``ROLL_FROM + ROLL_WINDOW``, ...): per window, the small
    grains that start it in the middle third of the columns and those that start it within
    ``wall_columns`` of either wall, each group's mean vertical displacement over the window;
    summed over the windows, the middle minus the walls (the windowed roll, rows: up the
    middle and down the walls is positive) and the middle alone (the central upflow, rows).

    A roll that turns over inside one long window carries a grain up the middle and down a
    wall again, and the long window's displacement reads nothing or the wrong sign; each short
    window sees the grains where they are in it. NaN without two snapshots."""
    if len(snapshots) < 2:
        return math.nan, math.nan
    width = np.asarray(snapshots[0]["species"]).shape[1] - 2
    third = width // 3
    bands = [(third, width - third), (0, wall_columns), (width - wall_columns, width)]
    roll = upflow = 0.0
    for before, after in zip(snapshots[:-1], snapshots[1:], strict=True):
        middle, left, right = band_displacement(before, after, bands, by_mass=False,
                                                species=SMALL)  # fmt: skip
        walls = np.nanmean([left, right]) if np.isfinite([left, right]).any() else math.nan
        roll += float(middle - walls)
        upflow += float(middle)
    return roll, upflow
