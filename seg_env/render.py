"""Pictures of a lattice: an RGB frame (numpy only), a text frame, and PNG / GIF writers.

Each cell is drawn as the hexagon of pixels nearest to it (the Voronoi cell of the triangular
lattice), the floor at the bottom. Walls are dark grey, voids white, small particles sand;
every intruder has its own colour (cycling through a palette of 12), so each can be followed.
Cell borders are drawn a little darker, particle borders darker still.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from seg_env.codes import SMALL, SPECIES_VOID, SPECIES_WALL, VOID, WALL

SQRT3_HALF = np.sqrt(3.0) / 2.0
WALL_RGB = (70, 70, 70)
VOID_RGB = (250, 250, 250)
SMALL_RGB = (222, 190, 120)
INTRUDER_RGB = np.array(
    [
        (200, 30, 45),
        (30, 90, 200),
        (20, 150, 70),
        (150, 60, 180),
        (240, 120, 0),
        (0, 160, 170),
        (120, 70, 30),
        (220, 60, 150),
        (90, 110, 20),
        (60, 40, 120),
        (180, 140, 0),
        (100, 100, 100),
    ],
    np.uint8,
)
CELL_EDGE = 0.88  # brightness factor on a border between two cells of one kind
PARTICLE_EDGE = 0.6  # brightness factor on a border between two particles


@lru_cache(maxsize=16)
def pixel_map(height: int, width: int, scale: int) -> tuple[np.ndarray, np.ndarray]:
    """For a grid of ``height`` x ``width`` cells drawn ``scale`` pixels per cell: the flat cell
    index under every pixel (image rows top-down) and a mask of pixels on a cell border."""
    ph = int(np.ceil(((height - 1) * SQRT3_HALF + 1.0) * scale))
    pw = int(np.ceil((width + 0.5) * scale))
    y = ((ph - 1 - np.arange(ph)) + 0.5) / scale - 0.5  # lattice units, floor at the bottom
    x = (np.arange(pw) + 0.5) / scale - 0.5
    yy, xx = np.meshgrid(y, x, indexing="ij")
    r0 = np.rint(yy / SQRT3_HALF).astype(np.int64)
    best = np.full(yy.shape, np.inf)
    index = np.zeros(yy.shape, np.int64)
    for dr in (-1, 0, 1):
        r = np.clip(r0 + dr, 0, height - 1)
        c = np.clip(np.rint(xx - 0.5 * (r & 1)), 0, width - 1).astype(np.int64)
        d = (xx - c - 0.5 * (r & 1)) ** 2 + (yy - r * SQRT3_HALF) ** 2
        closer = d < best
        best = np.where(closer, d, best)
        index = np.where(closer, r * width + c, index)
    edge = np.zeros(index.shape, bool)
    edge[:, 1:] |= index[:, 1:] != index[:, :-1]
    edge[1:, :] |= index[1:, :] != index[:-1, :]
    return index, edge


def cell_colours(snapshot: Mapping[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """RGB per cell ``(H, W, 3)`` uint8 and a per-cell particle label (walls -2, void -1)."""
    species = np.asarray(snapshot["species"])
    pid = np.asarray(snapshot["particle_id"])
    rgb = np.empty(species.shape + (3,), np.uint8)
    rgb[...] = VOID_RGB
    rgb[species == SPECIES_WALL] = WALL_RGB
    rgb[species == SMALL] = SMALL_RGB
    intruders = np.flatnonzero(np.asarray(snapshot["particle_species"]) != SMALL)
    rank = np.full(len(snapshot["particle_species"]), -1)
    rank[intruders] = np.arange(intruders.size)
    big = species > SMALL
    rgb[big] = INTRUDER_RGB[rank[pid[big]] % len(INTRUDER_RGB)]
    label = np.where(species == SPECIES_WALL, WALL, pid)
    return rgb, label


def frame(snapshot: Mapping[str, Any], scale: int = 6, rows: int | None = None) -> np.ndarray:
    """The lattice as an RGB image, ``uint8`` of shape ``(height_px, width_px, 3)``.

    ``scale`` is the pixel width of a cell; ``rows`` keeps only the lowest grid rows (crop).
    """
    species = np.asarray(snapshot["species"])
    if rows is not None:
        snapshot = {
            **snapshot,
            "species": species[:rows],
            "particle_id": np.asarray(snapshot["particle_id"])[:rows],
        }
        species = snapshot["species"]
    h, w = species.shape
    index, edge = pixel_map(h, w, scale)
    rgb, label = cell_colours(snapshot)
    image = rgb.reshape(-1, 3)[index]
    lab = label.ravel()[index]
    particle_edge = np.zeros(lab.shape, bool)
    particle_edge[:, 1:] |= lab[:, 1:] != lab[:, :-1]
    particle_edge[1:, :] |= lab[1:, :] != lab[:-1, :]
    factor = np.where(particle_edge & (lab != VOID), PARTICLE_EDGE, np.where(edge, CELL_EDGE, 1.0))
    factor = np.where(lab == VOID, 1.0, factor)  # no borders inside the void
    return (image * factor[..., None]).astype(np.uint8)


def text(snapshot: Mapping[str, Any], rows: int | None = None) -> str:
    """The lattice as text, top row first: '#' wall, '.' void, 'o' small, letters intruders
    (A, B, ... by intruder rank); odd rows are indented by one space (the half-cell offset)."""
    species = np.asarray(snapshot["species"])
    pid = np.asarray(snapshot["particle_id"])
    intruders = np.flatnonzero(np.asarray(snapshot["particle_species"]) != SMALL)
    rank = {int(p): k for k, p in enumerate(intruders)}
    letters = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
    top = species.shape[0] if rows is None else rows
    lines = []
    for r in range(top - 1, -1, -1):
        chars = []
        for c in range(species.shape[1]):
            s = species[r, c]
            if s == SPECIES_WALL:
                chars.append("#")
            elif s == SPECIES_VOID:
                chars.append(".")
            elif s == SMALL:
                chars.append("o")
            else:
                chars.append(letters[rank[int(pid[r, c])] % len(letters)])
        lines.append((" " if r & 1 else "") + " ".join(chars))
    return "\n".join(lines)


def write_png(path: str | Path, image: np.ndarray) -> None:
    """Write an RGB ``uint8`` image as PNG."""
    import imageio.v3 as iio

    iio.imwrite(path, image)


def write_gif(path: str | Path, images: Sequence[np.ndarray], fps: float = 10.0) -> None:
    """Write RGB ``uint8`` frames of one size as a looping GIF."""
    import imageio.v3 as iio

    iio.imwrite(path, np.stack(images), duration=1000.0 / fps, loop=0)
