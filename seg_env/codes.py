"""Every code the engine stores or exchanges, defined once: cell states, directions, moves,
velocity states, species ids and the kernels' option codes.

The engine (numba kernels and the pure-Python reference), the lattice geometry, the measures
and the renderers import these names; no other module writes the numbers.
"""

from __future__ import annotations

import math

# Cell states of the ``owner`` grid (a particle's cell holds its id, >= 0).
VOID = -1
WALL = -2

# The six lattice directions, counter-clockwise from East (angle 60 * k degrees).
E, NE, NW, W, SW, SE = 0, 1, 2, 3, 4, 5
N_DIRECTIONS = 6
# Velocity states beyond the six directions (``vdir``).
REST = 6  # at rest
FALL = 7  # falling straight down (see the rigid and synchronous falls)
DIRECTION_NAMES = ("E", "NE", "NW", "W", "SW", "SE", "REST", "FALL")
# A rest decision that starts a surface-flow roll of ``n`` cells returns E or W plus
# ``ROLL_CELLS * n`` (the particle then moves with speed ``n``); never stored.
ROLL_CELLS = 8
# Move index of the shape tables beyond the six directions: two rows straight down, the only
# vertical lattice vector of a fall (axial (1, -2)). Never a velocity state.
DOWN2 = 6
N_MOVES = 7
# Straight down (270 degrees) in turns of 60 degrees: between SW (4) and SE (5).
DOWN_TURNS = 4.5

# Sides of a multi-cell particle's lower contacts (shape tables, ``side``).
LEFT, CENTRE, RIGHT = -1, 0, 1

# Species ids of the snapshots (``species`` grid) and of the scenarios; further species get
# ids 4, 5, ... in the order they appear. The shape tables index species id - 1.
SPECIES_WALL = -1  # a wall cell in a snapshot's ``species`` grid
SPECIES_VOID = 0  # an empty cell in a snapshot's ``species`` grid
SMALL, MEDIUM, LARGE = 1, 2, 3
BUILTIN_SPECIES = {"small": (SMALL, 0), "medium": (MEDIUM, 7), "large": (LARGE, 13)}

# ``dynamics.fall`` as the kernels see it.
FALL_SYNCHRONOUS, FALL_RIGID, FALL_LOWEST_FIRST, FALL_SYNCHRONOUS_DROP, FALL_UNZIP = 0, 1, 2, 3, 4

SQRT3_HALF = math.sqrt(3.0) / 2.0
THIRD_PI = math.pi / 3.0
